"""Boundary checks shared by models/, twin/, estimators/ and scenarios/.

Every check raises ``ValueError`` naming the field, its value and the allowed range, e.g.
``timestep = 0.5 is out of range: allowed [1e-05, 0.002]``, and returns the value in its
canonical type (float, int, bool, ndarray). numpy only.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["out_of_range", "number", "integer", "boolean", "choice", "vector", "array"]

_REAL = (int, float, np.integer, np.floating)


def out_of_range(name: str, value, allowed: str) -> ValueError:
    """The one wording of a range error: ``{name} = {value!r} is out of range: allowed {allowed}``."""
    return ValueError(f"{name} = {value!r} is out of range: allowed {allowed}")


def _interval(lo: float, hi: float, lo_open: bool, hi_open: bool) -> str:
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def _inside(v: float, lo: float, hi: float, lo_open: bool, hi_open: bool) -> bool:
    return (lo < v if lo_open else lo <= v) and (v < hi if hi_open else v <= hi)


def number(name: str, value, lo: float = -math.inf, hi: float = math.inf, *,
           lo_open: bool = False, hi_open: bool = False) -> float:
    """A finite real number (not bool) in [lo, hi] (ends open on request), as float."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, _REAL):
        raise ValueError(f"{name} = {value!r} must be a number")
    v = float(value)
    if not (math.isfinite(v) and _inside(v, lo, hi, lo_open, hi_open)):
        raise out_of_range(name, value, _interval(lo, hi, lo_open, hi_open))
    return v


def integer(name: str, value, lo: int | None = None, hi: int | None = None) -> int:
    """An integer (not bool) in [lo, hi] (None: unbounded on that side), as int."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} = {value!r} must be an integer")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        low = "-inf" if lo is None else str(lo)
        high = "inf" if hi is None else str(hi)
        raise out_of_range(name, value, f"an integer in [{low}, {high}]")
    return v


def boolean(name: str, value) -> bool:
    """True or False (numpy bools too), as bool."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} = {value!r} must be True or False")
    return bool(value)


def choice(name: str, value, allowed) -> str:
    """One of ``allowed`` (strings)."""
    allowed = tuple(allowed)
    if not isinstance(value, str) or value not in allowed:
        raise out_of_range(name, value, f"one of {allowed}")
    return value


def array(name: str, value, shape: tuple[int, ...], *, copy: bool = True) -> np.ndarray:
    """A finite float array of exactly ``shape`` (a copy; ``copy=False``: the float64 array
    itself when it already is one, e.g. to adopt a large buffer)."""
    try:
        arr = (np.array if copy else np.asarray)(value, dtype=float) if not isinstance(value, str) else None
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != tuple(shape):
        got = "a string" if isinstance(value, str) else ("not numeric" if arr is None else f"shape {arr.shape}")
        raise ValueError(f"{name} must have shape {tuple(shape)}, got {got}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} contains NaN or inf: {arr}")
    return arr


def vector(name: str, value, n: int, lo: float = -math.inf, hi: float = math.inf) -> np.ndarray:
    """A float vector of shape (n,), every entry finite and in [lo, hi] (entry named ``name[i]``)."""
    arr = array(name, value, (n,))
    if arr.min(initial=math.inf) < lo or arr.max(initial=-math.inf) > hi:
        for i, v in enumerate(arr.tolist()):
            if not lo <= v <= hi:
                raise out_of_range(f"{name}[{i}]", v, _interval(lo, hi, False, False))
    return arr
