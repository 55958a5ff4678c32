"""Young's-modulus laws E(β) of the NiTi backbone: constant and the paper's eq 44, 45, 46.

Reading (docs/model.md, "Modulus laws"): E(β) is a *secant* modulus of the bent backbone,
i.e. the bending moment is

    M_p(β) = E(|β|) I_p β / L0                         (eq 15 with E → E(β))

which is how the paper uses its corrections (it substitutes E(β) into K(q) and compares
β–F1 curves, whose slope is 1/secant stiffness). The potential then is the work of that
moment, V_p(β) = I_p/L0 · W(β) with W(β) = ∫_0^|β| E(b) b db, so ∇V = K holds exactly
even where E(β) jumps (the printed laws are discontinuous; see ``breakpoints``).

The piecewise-linear laws are stored as pieces E = c0 + c1 β on [β_k, β_{k+1}); W is
their exact antiderivative. A user callable E(β) is integrated by 48-point
Gauss–Legendre per call (exact for polynomial E of degree ≤ 94; approximate if the
callable itself jumps).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["ModulusLaw", "PiecewiseLinearModulus", "CallableModulus", "MODULUS_LAWS", "modulus_law"]

MODULUS_LAWS = ("constant", "eq44", "eq45", "eq46")


class ModulusLaw:
    """E(β) [Pa] with its work integral W(β) = ∫_0^|β| E(b) b db [Pa·rad²]; β (...,) rad.

    Subclasses carry a ``name``.
    """

    def __call__(self, beta) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def work(self, beta) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def moment_factor(self, beta) -> np.ndarray:
        """E(|β|) β = dW/dβ, Pa·rad (multiply by I/L0 for the moment in N·m)."""
        beta = np.asarray(beta, dtype=float)
        return self(beta) * beta

    def moment_factor_sorted(self, beta) -> np.ndarray:
        """:meth:`moment_factor` of β (N,) ascending (a fine grid); the same numbers."""
        return self.moment_factor(beta)

    def scalar(self, beta: float) -> tuple[float, float]:
        """(E(|β|), W(β)) for one float β (fast path)."""
        return float(self(beta)), float(self.work(beta))


@dataclass(frozen=True)
class PiecewiseLinearModulus(ModulusLaw):
    """E(β) = c0_k + c1_k |β| for breaks[k] ≤ |β| < breaks[k+1] (breaks[0] = 0, last piece to ∞).

    Attributes:
        name: law name.
        breaks: (K,) increasing, rad, breaks[0] = 0.
        c0: (K,) Pa. c1: (K,) Pa/rad.
    """

    name: str
    breaks: tuple[float, ...]
    c0: tuple[float, ...]
    c1: tuple[float, ...]

    def __post_init__(self) -> None:
        b = np.asarray(self.breaks, dtype=float)
        if b.ndim != 1 or b[0] != 0.0 or np.any(np.diff(b) <= 0) or len(self.c0) != len(b) \
                or len(self.c1) != len(b):
            raise ValueError(f"modulus law {self.name!r}: breaks must start at 0, increase, and "
                             f"match c0/c1 in length; got {self.breaks}")
        # W at each break: W_k = Σ_{i<k} [c0 b²/2 + c1 b³/3] over piece i
        w = [0.0]
        for k in range(len(b) - 1):
            lo, hi = b[k], b[k + 1]
            w.append(w[-1] + self.c0[k] * (hi**2 - lo**2) / 2 + self.c1[k] * (hi**3 - lo**3) / 3)
        object.__setattr__(self, "_b", b)
        object.__setattr__(self, "_w", np.asarray(w))
        object.__setattr__(self, "_c0", np.asarray(self.c0, dtype=float))
        object.__setattr__(self, "_c1", np.asarray(self.c1, dtype=float))
        if np.any(self(np.linspace(0, 2 * math.pi, 2001)) <= 0):
            raise ValueError(f"modulus law {self.name!r} is not positive on [0, 2π]")

    @property
    def breakpoints(self) -> np.ndarray:
        """Interior breaks, rad (where E may jump)."""
        return self._b[1:].copy()

    def _piece(self, beta):
        a = np.abs(np.asarray(beta, dtype=float))
        return a, np.searchsorted(self._b, a, side="right") - 1

    def __call__(self, beta):
        a, k = self._piece(beta)
        return self._c0[k] + self._c1[k] * a

    def moment_factor_sorted(self, beta) -> np.ndarray:
        """(c0_k + c1_k |β|) β for β (N,) ascending, bit for bit :meth:`moment_factor`: the
        pieces are slices of β, found by searching the few breaks in β (β >= b_k from
        searchsorted(β, b_k) on; |β| >= b_k for β < 0 up to searchsorted(β, −b_k, "right"))."""
        beta = np.asarray(beta, dtype=float)
        out = np.empty_like(beta)
        neg = int(np.searchsorted(beta, 0.0))                          # β[:neg] < 0
        pos_at = np.searchsorted(beta[neg:], self._b) + neg            # piece k from pos_at[k]
        neg_to = np.searchsorted(beta[:neg], -self._b, side="right")   # piece k below neg_to[k]
        n_pieces = len(self._b)
        for k in range(n_pieces):
            for lo, hi, sign in ((neg_to[k + 1] if k + 1 < n_pieces else 0, neg_to[k], -1.0),
                                 (pos_at[k], pos_at[k + 1] if k + 1 < n_pieces else beta.size, 1.0)):
                if hi <= lo:
                    continue
                b, o = beta[lo:hi], out[lo:hi]
                np.multiply(b, sign, out=o)                            # |β|
                o *= self._c1[k]
                o += self._c0[k]                                       # E = c0 + c1 |β|
                o *= b
        return out

    def scalar(self, beta: float) -> tuple[float, float]:
        a = abs(beta)
        k = bisect.bisect_right(self.breaks, a) - 1
        lo, c0, c1 = self.breaks[k], self.c0[k], self.c1[k]
        w = float(self._w[k]) + c0 * (a * a - lo * lo) / 2 + c1 * (a**3 - lo**3) / 3
        return c0 + c1 * a, w

    def work(self, beta):
        a, k = self._piece(beta)
        lo = self._b[k]
        return self._w[k] + self._c0[k] * (a * a - lo * lo) / 2 + self._c1[k] * (a**3 - lo**3) / 3


_GL_X, _GL_W = np.polynomial.legendre.leggauss(48)


@dataclass(frozen=True)
class CallableModulus(ModulusLaw):
    """Wraps a user function E(β) → Pa (vectorised over β, even in β, > 0)."""

    fn: Callable
    name: str = "callable"

    def __call__(self, beta):
        a = np.abs(np.asarray(beta, dtype=float))
        e = np.asarray(self.fn(a), dtype=float)
        if e.shape != a.shape:
            e = np.broadcast_to(e, a.shape)
        if not np.all(np.isfinite(e)) or np.any(e <= 0):
            raise ValueError(f"modulus callable returned a non-positive or non-finite E at beta = {a}")
        return e

    def work(self, beta):
        a = np.abs(np.asarray(beta, dtype=float))
        b = 0.5 * a[..., None] * (_GL_X + 1)  # nodes on [0, |β|]
        return 0.5 * a * np.sum(_GL_W * self(b) * b, axis=-1)


def modulus_law(law="constant", *, youngs_modulus: float, martensite_modulus: float) -> ModulusLaw:
    """The law by name ("constant", "eq44", "eq45", "eq46"), a callable E(β), or a ModulusLaw.

    Args:
        youngs_modulus: Ea, austenite, Pa. martensite_modulus: Em, Pa.

    Pieces (β in rad, E in Pa; as printed in the paper, §4.1):
        eq44 (3 discs, no external force): Ea (β<0.1); −2.0e10(β−0.1)+Ea (0.1≤β<0.9); Em.
        eq45 (3 discs, external force):    Ea (β<0.1); −Ea(β−0.1)+Ea (0.1≤β<0.4);
                                           −1.75e10(β−0.6)+Em (0.4≤β<0.6); Em.
        eq46 (7 discs, external force):    Ea (β<0.2); −1.5e10(β−0.6)+Em (0.2≤β<1.7); Em.
    """
    if isinstance(law, ModulusLaw):
        return law
    if callable(law):
        return CallableModulus(law)
    ea, em = float(youngs_modulus), float(martensite_modulus)
    if law == "constant":
        return PiecewiseLinearModulus("constant", (0.0,), (ea,), (0.0,))
    if law == "eq44":
        return PiecewiseLinearModulus("eq44", (0.0, 0.1, 0.9), (ea, ea + 2.0e10 * 0.1, em), (0.0, -2.0e10, 0.0))
    if law == "eq45":
        return PiecewiseLinearModulus("eq45", (0.0, 0.1, 0.4, 0.6),
                                      (ea, ea + ea * 0.1, em + 1.75e10 * 0.6, em), (0.0, -ea, -1.75e10, 0.0))
    if law == "eq46":
        return PiecewiseLinearModulus("eq46", (0.0, 0.2, 1.7), (ea, em + 1.5e10 * 0.6, em), (0.0, -1.5e10, 0.0))
    raise ValueError(f"modulus = {law!r} is not a known law; allowed: {', '.join(MODULUS_LAWS)}, "
                     "a callable E(beta) -> Pa, or a ModulusLaw")
