"""The analytic simulation's inputs as callables of time: a constant or a callable tension (3,) N /
wrench (6,) [N, N·m] input, for one time (scipy's ``solve_ivp``) or for all RK4 stage times at once."""

from __future__ import annotations

import numpy as np

__all__ = ["forcing", "stacked", "single"]


def forcing(value, last, name, vectorized, check):
    """A callable of t (of times (S,) if vectorized) for a constant (validated by check,
    shape (last,)) or callable input (returned as it is); None stays None."""
    if value is None or callable(value):
        return value
    const = check(value)
    if const.shape != (last,):
        raise ValueError(f"{name} must have shape ({last},) or be a callable, got {const.shape}")
    if vectorized:
        return lambda t: np.broadcast_to(const, (np.size(t), last))
    return lambda _t: const


def stacked(f_of, w_of, vectorized):
    """Forcing callables of times (S,) for RK4: per-time callables are called per time."""
    if vectorized:
        return f_of, w_of

    def stack(fn):
        return None if fn is None else (lambda times: np.array([np.asarray(fn(t), dtype=float) for t in times]))
    return stack(f_of), stack(w_of)


def single(f_of, w_of, vectorized):
    """Forcing callables of one t for solve_ivp."""
    if not vectorized:
        return f_of, w_of

    def one(fn):
        return None if fn is None else (lambda t: np.asarray(fn(np.array([t])), dtype=float)[0])
    return one(f_of), one(w_of)
