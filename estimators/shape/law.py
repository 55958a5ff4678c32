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

    Args:
        law: E(β) law. half_width: h, rad (> 0). step: Δ, rad, grid step. beta_max: rad,
            grid end (beyond it m_h continues linearly with its last slope).
    """

    def __init__(self, law, *, half_width: float = 0.01, step: float = 2e-4, beta_max: float = 2 * np.pi) -> None:
        fine = np.arange(-half_width - step, beta_max + half_width + 2 * step, step / 20)
        m = np.asarray(law(fine), dtype=float) * fine                 # m(b) = E(|b|) b, odd
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (m[1:] + m[:-1]) * np.diff(fine))])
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

    def __call__(self, beta: np.ndarray):
        """(U_h (Pa·rad²), m_h (Pa·rad), m_h' (Pa)) at β >= 0 (..., rad)."""
        beta = np.asarray(beta, dtype=float)
        k = np.minimum((beta / self.step).astype(int), len(self.slope) - 1)
        x = beta - self.grid[k]
        s = self.slope[k]
        m = self.m[k] + s * x
        return self.u[k] + self.m[k] * x + 0.5 * s * x * x, m, s
