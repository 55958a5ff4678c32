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
        fine = np.arange(-half_width - step, beta_max + half_width + 2 * step, step / 20)
        cum = _trapezoid_cumulative(law, fine)                        # ∫ m from fine[0]
        grid = np.arange(0.0, beta_max + step, step)

        def integral(b):
            return np.interp(b, fine, cum)

        mh = (integral(grid + half_width) - integral(grid - half_width)) / (2 * half_width)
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


_BLOCK = 8192   # fine points per block: the work arrays stay small (cache-resident, no fresh pages)


def _trapezoid_cumulative(law, fine: np.ndarray) -> np.ndarray:
    """cum_i = Σ_{l<=i} ½ (m_l + m_{l−1}) (b_l − b_{l−1}), cum_0 = 0, m = E(|b|) b on the
    ascending fine grid b (N,): the running trapezoid sum, block by block in the same
    sequence of additions as one cumsum over the whole grid (each block's sum continues
    from the last value of the block before)."""
    n = fine.shape[0]
    cum = np.empty(n)
    cum[0] = 0.0
    work = np.empty(_BLOCK + 1)
    gap = np.empty(_BLOCK)
    for lo in range(0, n - 1, _BLOCK):
        hi = min(lo + _BLOCK, n - 1)                                  # intervals lo..hi−1
        b = fine[lo:hi + 1]
        m = law.moment_factor_sorted(b)
        w, d = work[:hi - lo + 1], gap[:hi - lo]
        np.add(m[1:], m[:-1], out=w[1:])
        w[1:] *= 0.5
        np.subtract(b[1:], b[:-1], out=d)
        w[1:] *= d                                                    # ½ (m_l + m_{l−1}) Δb_l
        w[0] = cum[lo]
        np.cumsum(w, out=cum[lo:hi + 1])
    return cum
