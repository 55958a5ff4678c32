"""Cable routing inside the segment: the offset arc (eq 4/7) or straight chords between discs (eq 5).

Both write the actuation Jacobian of cable j (D[i, j] = ∂ΔL_j/∂q_i) as

    D_j = (a cos α_j + p,  e sin α_j,  h)

    arc (eq 7):   a = d,        p = 0,        e = −d β,        h = −1
    chord (eq 5): a = d cos x,  p = −S1 Lc,   e = −d·2n sin x, h = −S,      x = β/(2n),

from ΔL_j = L0 − S (Lc − d β cos α_j), S = sinc x, S1 = dS/dβ (S ≡ 1 for the arc). The
γ-row e carries the factor β (2n sin x = β S), so dividing it by β is exact at β = 0. The
Hessians ∂D_j/∂q, needed for the drive's Coriolis term and the gauge reading, follow from
the coefficients' derivatives a_β = d·dc/dβ, p_β = −S2 Lc, e_β = −d c, h_β = p_L = −S1.
"""

from __future__ import annotations

import math

import numpy as np

from . import kinematics as kin

__all__ = ["ROUTINGS", "Routing"]

ROUTINGS = ("arc", "chord")
_PHASES = tuple(kin.CABLE_PHASES.tolist())


class Routing:
    """ΔL, D and their derivatives for one routing.

    Args:
        kind: "arc" (eq 4/7, the paper's model) or "chord" (eq 5, n straight segments).
        length: L0, m. pitch_radius: d, m. n_sections: n (used by "chord").
    """

    def __init__(self, kind: str = "arc", *, length: float, pitch_radius: float, n_sections: int):
        if kind not in ROUTINGS:
            raise ValueError(f"routing = {kind!r} is not allowed: choose one of {ROUTINGS}")
        self.kind, self.chord = kind, kind == "chord"
        self.l0, self.d = float(length), float(pitch_radius)
        self.n = int(n_sections) if self.chord else None

    # ---- shape factors and coefficients -------------------------------------------------
    def factors(self, beta):
        """(S, S1, S2, c, c1, sn) of :func:`kinematics.chord_factors`; arc: (1, 0, 0, 1, 0, β)."""
        if self.chord:
            return kin.chord_factors(beta, self.n)
        return 1.0, 0.0, 0.0, 1.0, 0.0, beta

    def coefficients(self, beta, lc, derivatives: bool = False):
        """(a, p, e, h) of D_j and, optionally, (a_β, p_β, e_β, h_β, p_L); float or (...,)."""
        s, s1, s2, c, c1, sn = self.factors(beta)
        d = self.d
        coef = (d * c, -s1 * lc, -d * sn, -s)
        if not derivatives:
            return coef, None
        return coef, (d * c1, -s2 * lc, -d * c, -s1, -s1)

    # ---- lengths and D --------------------------------------------------------------------
    def lengths(self, q):
        """Routed cable lengths L_j (..., 3) m (eq 4 or eq 5)."""
        return kin.cable_lengths(q, self.d, n_sections=self.n)

    def displacements(self, q):
        """ΔL_j = L0 − L_j (..., 3) m (eq 7 or its chord form)."""
        return kin.actuation_displacements(q, self.l0, self.d, n_sections=self.n)

    def matrix(self, q):
        """D (..., 3, 3); one q (3,) in Python floats (the estimators' fast path)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (3,):
            return kin.actuation_matrix(q, self.d, n_sections=self.n)
        return np.array(self.rows(*q.tolist())).reshape(3, 3)

    def rows(self, b: float, g: float, lc: float) -> list[float]:
        """D of one pose as 9 Python floats, row-major: D[i][j] = rows[3 i + j]."""
        (a, p, e, h), _ = self.coefficients(b, lc)
        c = [math.cos(g - phi) for phi in _PHASES]
        s = [math.sin(g - phi) for phi in _PHASES]
        return [a * c[0] + p, a * c[1] + p, a * c[2] + p, e * s[0], e * s[1], e * s[2], h, h, h]

    def velocity_terms(self, b, lc, ca, sa, bd, gd, ld):
        """q̇ᵀ (∂D_j/∂q) q̇, (..., 3) m/s²: the part of ΔL̈_j not proportional to q̈.

        = (a_β cα + p_β) β̇² − 2 a sα β̇ γ̇ + e cα γ̇² + 2 p_L β̇ L̇c
        (arc: −2 d sα β̇ γ̇ − d β cα γ̇²). b, lc, bd, gd, ld (...,); ca, sa (..., 3) of α_j.
        """
        (a, _, e, _), (ab, pb, _, _, pl) = self.coefficients(b, lc, derivatives=True)
        ex = (lambda v: v) if isinstance(b, float) else (lambda v: np.asarray(v)[..., None])
        bd, gd, ld = ex(bd), ex(gd), ex(ld)
        return (ex(ab) * ca + ex(pb)) * bd * bd - 2 * ex(a) * sa * bd * gd + ex(e) * ca * gd * gd \
            + 2 * ex(pl) * bd * ld

    def tensions(self, rt, q):
        """F (..., 3) with D̃ F = r̃, D̃ = D with its γ-row divided by β (regular at β = 0).

        D̃ = B V, V = [cos α_j; sin α_j; 1] (V Vᵀ = diag(3/2, 3/2, 3)), B = [[a, 0, p], [0, e/β, 0],
        [0, 0, h]]: y = B⁻¹ r̃, F_j = (2/3)(cos α_j y_0 + sin α_j y_1) + y_2/3 (eq 30 written out;
        arc: F_j = 2 cα r̃_β/(3d) − 2 sα r̃_γ/(3d) − r̃_L/3).
        """
        b, lc = (float(q[0]), float(q[2])) if q.shape == (3,) else (q[..., 0], q[..., 2])
        s, s1, _, c, _, _ = self.factors(b)
        y2 = rt[..., 2] / -s                                   # h = −S
        y1 = rt[..., 1] / (-self.d * s)                        # e/β = −d S
        y0 = (rt[..., 0] + s1 * lc * y2) / (self.d * c)        # (r̃_β − p y2)/a
        a = kin.cable_angles(q[..., 1])
        return (2 * (np.cos(a) * y0[..., None] + np.sin(a) * y1[..., None]) + y2[..., None]) / 3
