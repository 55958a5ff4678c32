"""The backbone's bending moment law, smoothed so the rod statics stays well posed.

For E(β) (secant modulus, :mod:`estimators.modulus`) the segment's bending moment per
I/L0 is m(β) = E(|β|) β (Pa·rad). The printed laws jump (eq 46: 4.8e10 → 3.75e10 Pa at
β = 0.2 rad), so m falls with β there: a non-monotone moment–curvature relation with
several equilibria and no convergent Newton iteration. The rod uses

    m_h(β) = (1/2h) ∫_{β−h}^{β+h} m(b) db          (odd in β; = m where m is linear)

replaced where it falls by its running maximum max_{b≤β} m_h(b) (a plateau at constant
moment: eq 46's moment E(β)β peaks at β = 1.35 rad and only exceeds that peak again at the
jump at 1.7 rad; its jump at 0.2 rad is followed by a plateau up to 0.26 rad), so that the
rod's bending stiffness never falls below the secondary backbones' own. m_h is
tabulated on a grid of step Δ and interpolated linearly, with its exact integral
U_h(β) = ∫_0^β m_h (piecewise quadratic) and slope m_h' (piecewise constant), so that
U_h' = m_h and m_h' hold to rounding.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SmoothedMoment"]


class SmoothedMoment:
    """m_h, U_h, m_h' of a :class:`~estimators.modulus.ModulusLaw` (module doc).

    Built once per law and smoothing (~630 000 fine points for the default grid) and read
    only afterwards: rods of the same law share one (``DiscreteRod(moment_table=...)``).

    Args:
        law: E(β) law. half_width: h, rad (> 0). step: Δ, rad, grid step. beta_max: rad,
            grid end (beyond it m_h continues linearly with its last slope).
    """

    def __init__(self, law, *, half_width: float = 0.01, step: float = 2e-4, beta_max: float = 2 * np.pi) -> None:
        self.law, self.half_width, self.beta_max = law, half_width, beta_max
        grid = np.arange(0.0, beta_max + step, step)
        above, below = _smoothing_integrals(law, -half_width - step, beta_max + half_width + 2 * step, step / 20,
                                            grid + half_width, grid - half_width)
        mh = (above - below) / (2 * half_width)
        mh[0] = 0.0                                                   # odd
        mh = np.maximum.accumulate(mh)                                # m_h ↑: running maximum
        self.grid, self.m = grid, mh
        self.slope = np.diff(mh) / step
        self.u = np.concatenate([[0.0], np.cumsum(0.5 * (mh[1:] + mh[:-1]) * step)])
        self.step = step

    def matches(self, law, *, half_width: float, step: float = 2e-4, beta_max: float = 2 * np.pi) -> bool:
        """Whether this is the table that ``SmoothedMoment(law, half_width=..., ...)`` builds."""
        return (self.law, self.half_width, self.step, self.beta_max) == (law, half_width, step, beta_max)

    def __call__(self, beta: np.ndarray):
        """(U_h (Pa·rad²), m_h (Pa·rad), m_h' (Pa)) at β >= 0 (..., rad)."""
        beta = np.asarray(beta, dtype=float)
        k = np.minimum((beta / self.step).astype(int), len(self.slope) - 1)
        x = beta - self.grid[k]
        s = self.slope[k]
        m = self.m[k] + s * x
        return self.u[k] + self.m[k] * x + 0.5 * s * x * x, m, s


_BLOCK = 8192   # fine points per block: the work arrays stay small (no 5 MB arrays, whose first
#                 touch in huge pages cost up to 0.1 s per build inside a job)


def _fine_block(start: float, delta: float, lo: int, hi: int) -> np.ndarray:
    """np.arange(start, stop, delta)[lo:hi] without the whole grid: numpy fills x_0 = start,
    x_1 = start + delta and x_i = start + i ((start + delta) − start) beyond."""
    out = np.arange(lo, hi, dtype=float)
    out *= (start + delta) - start
    out += start
    if lo <= 1 < hi:
        out[1 - lo] = start + delta
    if lo == 0 < hi:
        out[0] = start
    return out


def _smoothing_integrals(law, start: float, stop: float, delta: float, *queries: np.ndarray) -> list[np.ndarray]:
    """I(x) = np.interp(x, b, cum) at each ascending query array (Q,), b = np.arange(start,
    stop, delta) the fine grid, cum_i = Σ_{l<=i} ½ (m_l + m_{l−1}) (b_l − b_{l−1}) (cum_0 = 0,
    m = E(|b|) b) its running trapezoid sum: block by block, in the same sequence of
    additions as one cumsum over the whole grid (each block's sum continues from the last
    value of the block before), each query interpolated in the block holding its bracket
    b_j <= x < b_{j+1} (np.interp's formula reads only that pair)."""
    n = math.ceil((stop - start) / delta)                             # np.arange's length
    out = [np.empty(q.shape[0]) for q in queries]
    work = np.empty(_BLOCK + 1)
    gap = np.empty(_BLOCK)
    carry = 0.0
    for lo in range(0, n - 1, _BLOCK):
        hi = min(lo + _BLOCK, n - 1)                                  # intervals lo..hi−1
        b = _fine_block(start, delta, lo, hi + 1)
        m = law.moment_factor_sorted(b)
        w, d = work[:hi - lo + 1], gap[:hi - lo]
        np.add(m[1:], m[:-1], out=w[1:])
        w[1:] *= 0.5
        np.subtract(b[1:], b[:-1], out=d)
        w[1:] *= d                                                    # ½ (m_l + m_{l−1}) Δb_l
        w[0] = carry
        cum = np.cumsum(w)
        carry = cum[-1]
        for q, res in zip(queries, out):
            first = 0 if lo == 0 else np.searchsorted(q, b[0])
            last = q.shape[0] if hi == n - 1 else np.searchsorted(q, b[-1])
            res[first:last] = np.interp(q[first:last], b, cum)
    return out
