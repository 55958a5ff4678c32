"""Mass matrix M(q) and its derivatives ∂M/∂q_k of the constant-curvature segment.

Derived from the kinetic energy (docs/model.md, "Kinetic energy"), q = [β, γ, Lc]. Material
point σ ∈ [0, 1] of the backbone sits at r(σ) = Lc [g1 e_b + g2 e_z], e_b = (cγ, sγ, 0),
n = (−sγ, cγ, 0), g1 = σF1(σβ), g2 = σF2(σβ), F1 = (1 − cos x)/x, F2 = sin x/x, so

  ṙ = (L̇c g1 + Lc ∂βg1 β̇) e_b + (L̇c g2 + Lc ∂βg2 β̇) e_z + Lc g1 γ̇ n.

Terms (mass m_p of the backbone and m_s of each cable are material, conserved under
compression; all integrals over σ are closed forms of β, evaluated by _trigforms):
  eq 16 centre lines (backbone + 3 cable centre lines, m_c = m_p + 3m_s):
      M_ββ = m_c Lc² A, M_βL = m_c Lc C0'/2, M_LL = m_c C0, M_γγ = m_c Lc² G,
      A = ∫σ⁴(F1'² + F2'²) = K1/3, C0 = ∫σ²(F1² + F2²) = 2(β − sβ)/β³, G = ∫σ²F1² = K2/4.
  eq 16 cable offsets d R(σ) u_j (summed over the three cables, cross terms cancel):
      M_ββ += m_s d²/2, M_γγ += (3/2) m_s d² H, H = ∫(1 − cos σβ)(3 − cos σβ).
  eq 20 cross-section rotation, ω(σ) = σβ̇ n + γ̇(e_z − t), radius of gyration² D²/16
      (and J/A − I/A = D²/16 about the axis): M_ββ += k/3, M_γγ += k (P + Q) = k H,
      k = m_p D_p²/16 + 3 m_s D_s²/16, P = ∫|e_z − t|² = ∫2(1 − cos σβ),
      Q = ∫((e_z − t)·t)² = ∫(1 − cos σβ)², and (1 − c)(3 − c) = 2(1 − c) + (1 − c)².
  eq 21 cable drive + hanging weights: M += Σ_j w_j D_j D_jᵀ, D_j = ∂ΔL_j/∂q, w_j = m_s + m_j
      (D_j of the chosen routing, arc or chord; the chord's depends on Lc).
  discs (optional), thin discs at σ_i = i/n: ½ m_d |ṙ(σ_i)|² + ½ ωᵀ I_d ω.
"""

from __future__ import annotations

import math
from fractions import Fraction as Fr

import numpy as np

from ._routing import Routing
from ._trigforms import FormBank, TrigForm

__all__ = ["InertiaModel", "assemble"]

_A = TrigForm([(Fr(1, 3), -2, "1", 0), (2, -4, "1", 0), (2, -4, "c", 1), (-4, -5, "s", 1)])
_C0 = TrigForm([(2, -2, "1", 0), (-2, -3, "s", 1)])
_G = TrigForm([(Fr(3, 2), -2, "1", 0), (-2, -3, "s", 1), (Fr(1, 4), -3, "s", 2)])
_H = TrigForm([(Fr(7, 2), 0, "1", 0), (-4, -1, "s", 1), (Fr(1, 4), -1, "s", 2)])
_SEGMENT = FormBank({
    "A": _A, "dA": _A.derivative(),
    "C0": _C0, "dC0": _C0.derivative(), "ddC0": _C0.derivative().derivative(),
    "G": _G, "dG": _G.derivative(),
    "H": _H, "dH": _H.derivative(),
})
_F1 = TrigForm([(1, -1, "1", 0), (-1, -1, "c", 1)])
_F2 = TrigForm([(1, -1, "s", 1)])
_POINT = FormBank({
    "F1": _F1, "F2": _F2, "dF1": _F1.derivative(), "dF2": _F2.derivative(),
    "ddF1": _F1.derivative().derivative(), "ddF2": _F2.derivative().derivative(),
})
_IA, _IDA, _IC0, _IDC0, _IDDC0, _IG, _IDG, _IH, _IDH = range(9)


def _cos_sin(x):
    if isinstance(x, float):
        return math.cos(x), math.sin(x)
    return np.cos(x), np.sin(x)


def assemble(e, shape):
    """e: 6 entries (bb, gg, LL, bg, bL, gL) → symmetric (..., 3, 3)."""
    bb, gg, ll, bg, bl, gl = e
    if not shape:
        return np.array([bb, bg, bl, bg, gg, gl, bl, gl, ll], dtype=float).reshape(3, 3)
    out = np.empty((3, 3) + shape)  # contiguous writes; returned as a (..., 3, 3) view
    for (i, j), v in zip(((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)), e):
        out[i, j] = v
        out[j, i] = v
    return np.moveaxis(out, (0, 1), (-2, -1))


class InertiaModel:
    """M(q) and ∂M/∂q for given masses (all kg, m).

    Args:
        backbone_mass, backbone_diameter: m_p, D_p.
        cable_mass, cable_diameter: m_s (each of the three), D_s; cable_mass = 0 drops the
            cables' translation, rotation and drive energy.
        pitch_radius: d. drive_masses: (3,) w_j = m_s + hanging mass on cable j.
        disc_mass, disc_radius, disc_thickness, n_sections: thin discs at σ = i/n, i = 1..n
            (disc_mass = 0: none).
        routing: :class:`~estimators._routing.Routing` of the drive term D_j (default: arc, eq 7).
    """

    def __init__(self, *, backbone_mass, backbone_diameter, cable_mass, cable_diameter,
                 pitch_radius, drive_masses, disc_mass=0.0, disc_radius=0.0, disc_thickness=0.0,
                 n_sections=1, routing: Routing | None = None):
        self.mc = backbone_mass + 3 * cable_mass
        self.k_rot = backbone_mass * backbone_diameter**2 / 16 + 3 * cable_mass * cable_diameter**2 / 16
        self.m_offset = cable_mass * pitch_radius**2
        self.d = pitch_radius
        self.routing = routing if routing is not None else Routing(
            "arc", length=1.0, pitch_radius=pitch_radius, n_sections=n_sections)
        w = np.asarray(drive_masses, dtype=float)
        self.w = tuple(w.tolist())
        phi = 2 * np.pi * np.arange(3) / 3
        # Σ_j w_j e^{−ikφ_j}: Σ w cos α_j = Re(e^{iγ} Z1), Σ w cos 2α_j = Re(e^{2iγ} Z2), ...
        self.w0 = float(w.sum())
        z1, z2 = complex(np.sum(w * np.exp(-1j * phi))), complex(np.sum(w * np.exp(-2j * phi)))
        tiny = 1e-15 * max(self.w0, 1e-300)
        self.z1 = complex(*(0.0 if abs(c) < tiny else c for c in (z1.real, z1.imag)))
        self.z2 = complex(*(0.0 if abs(c) < tiny else c for c in (z2.real, z2.imag)))
        self.md = float(disc_mass)
        if self.md > 0:
            self.sig = np.arange(1, n_sections + 1) / n_sections
            self.i_perp = disc_mass * (3 * disc_radius**2 + disc_thickness**2) / 12
            self.i_ax = disc_mass * disc_radius**2 / 2

    def _drive_sums(self, gamma):
        """Σ_j w_j {c, s, c², s², cs} of α_j = γ − φ_j."""
        c1, s1 = _cos_sin(gamma)
        c2, s2 = (c1 - s1) * (c1 + s1), 2 * s1 * c1
        z1, z2 = self.z1, self.z2
        wc, ws = c1 * z1.real - s1 * z1.imag, s1 * z1.real + c1 * z1.imag
        w2c, w2s = c2 * z2.real - s2 * z2.imag, s2 * z2.real + c2 * z2.imag
        return wc, ws, 0.5 * (self.w0 + w2c), 0.5 * (self.w0 - w2c), 0.5 * w2s

    def _discs(self, beta, lc):
        """Disc sums: values and ∂β, ∂Lc of the six entries (bb, gg, LL, bg, bL, gL)."""
        if isinstance(beta, float):
            return self._discs_scalar(beta, lc)
        s = self.sig
        x = np.multiply.outer(beta, s)
        f1, f2, df1, df2, ddf1, ddf2 = _POINT(x)
        g1, g2, g1b, g2b, g1bb, g2bb = s * f1, s * f2, s**2 * df1, s**2 * df2, s**3 * ddf1, s**3 * ddf2
        v, dv = x * f1, s * x * f2  # v = 1 − cos σβ, ∂v/∂β = σ sin σβ
        md, ip, dia = self.md, self.i_perp, self.i_ax - self.i_perp
        lc2 = lc * lc

        def tot(a):
            return np.sum(a, axis=-1)
        jj, jg, gg1 = tot(g1b**2 + g2b**2), tot(g1 * g1b + g2 * g2b), tot(g1**2 + g2**2)
        q1, rot = tot(g1**2), tot(2 * ip * v + dia * v * v)
        val = (md * lc2 * jj + ip * tot(s**2), md * lc2 * q1 + rot, md * gg1, 0.0, md * lc * jg, 0.0)
        d_jj = tot(2 * (g1b * g1bb + g2b * g2bb))
        d_jg = tot(g1b**2 + g2b**2 + g1 * g1bb + g2 * g2bb)
        dbeta = (md * lc2 * d_jj, md * lc2 * tot(2 * g1 * g1b) + tot(2 * ip * dv + 2 * dia * v * dv),
                 2 * md * jg, 0.0, md * lc * d_jg, 0.0)
        dlc = (2 * md * lc * jj, 2 * md * lc * q1, 0.0, 0.0, md * jg, 0.0)
        return val, dbeta, dlc

    def _discs_scalar(self, beta: float, lc: float):
        """Same sums as :meth:`_discs` for one float β, in Python floats."""
        md, ip, dia = self.md, self.i_perp, self.i_ax - self.i_perp
        jj = jg = gg1 = q1 = rot = s2 = d_jj = d_jg = d_q1 = d_rot = 0.0
        for s in self.sig.tolist():
            x = beta * s
            f1, f2, df1, df2, ddf1, ddf2 = _POINT(x).tolist()
            g1, g2, g1b, g2b = s * f1, s * f2, s * s * df1, s * s * df2
            g1bb, g2bb = s**3 * ddf1, s**3 * ddf2
            v, dv = x * f1, s * x * f2  # v = 1 − cos σβ, ∂v/∂β = σ sin σβ
            jj += g1b * g1b + g2b * g2b
            jg += g1 * g1b + g2 * g2b
            gg1 += g1 * g1 + g2 * g2
            q1 += g1 * g1
            rot += 2 * ip * v + dia * v * v
            s2 += s * s
            d_jj += 2 * (g1b * g1bb + g2b * g2bb)
            d_jg += g1b * g1b + g2b * g2b + g1 * g1bb + g2 * g2bb
            d_q1 += 2 * g1 * g1b
            d_rot += 2 * ip * dv + 2 * dia * v * dv
        lc2 = lc * lc
        val = (md * lc2 * jj + ip * s2, md * lc2 * q1 + rot, md * gg1, 0.0, md * lc * jg, 0.0)
        dbeta = (md * lc2 * d_jj, md * lc2 * d_q1 + d_rot, 2 * md * jg, 0.0, md * lc * d_jg, 0.0)
        dlc = (2 * md * lc * jj, 2 * md * lc * q1, 0.0, 0.0, md * jg, 0.0)
        return val, dbeta, dlc

    def body(self, beta, lc, derivatives: bool = False):
        """γ-independent part (backbone, cables' shape motion, discs): entries
        (bb, gg, LL, bg, bL, gL) and optionally their ∂β, ∂Lc. M_γγ ∝ β², M_βγ = M_γL = 0."""
        v = _SEGMENT(beta)
        if isinstance(beta, float):
            v = v.tolist()  # Python floats: faster scalar arithmetic
        mc, k = self.mc, self.k_rot
        lc2, kh = lc * lc, 1.5 * self.m_offset + k
        zero = 0.0 * beta
        m = [mc * lc2 * v[_IA] + k / 3 + self.m_offset / 2, mc * lc2 * v[_IG] + kh * v[_IH],
             mc * v[_IC0], zero, 0.5 * mc * lc * v[_IDC0], zero]
        if not derivatives:
            if self.md > 0:
                m = [a + b for a, b in zip(m, self._discs(beta, lc)[0])]
            return m, None
        db = [mc * lc2 * v[_IDA], mc * lc2 * v[_IDG] + kh * v[_IDH], mc * v[_IDC0], zero,
              0.5 * mc * lc * v[_IDDC0], zero]
        dl = [2 * mc * lc * v[_IA], 2 * mc * lc * v[_IG], zero, zero, 0.5 * mc * v[_IDC0], zero]
        if self.md > 0:
            val, dbeta, dlc = self._discs(beta, lc)
            m = [a + b for a, b in zip(m, val)]
            db = [a + b for a, b in zip(db, dbeta)]
            dl = [a + b for a, b in zip(dl, dlc)]
        return m, (db, dl)

    def drive(self, beta, gamma, lc, derivatives: bool = False):
        """Σ_j w_j D_j D_jᵀ entries and optionally their ∂β, ∂γ, ∂Lc (None: arc, all zero).

        D_j = (a cα_j + p, e sα_j, h) (see :mod:`estimators._routing`), with the weighted
        sums Σ w {c, s, c², s², cs} of α_j; the arc has p = 0 and no Lc dependence.
        """
        wc, ws, wcc, wss, wcs = self._drive_sums(gamma)
        zero, w0 = 0.0 * beta, self.w0
        if not self.routing.chord:
            d = self.d
            b2 = beta * beta
            m = [d * d * wcc, d * d * b2 * wss, w0 + zero, -d * d * beta * wcs, -d * wc, d * beta * ws]
            if not derivatives:
                return m, None
            db = [zero, 2 * d * d * beta * wss, zero, -d * d * wcs + zero, zero, d * ws + zero]
            dg = [-2 * d * d * wcs, 2 * d * d * b2 * wcs, zero, -d * d * beta * (wcc - wss), d * ws,
                  d * beta * wc]
            return m, (db, dg, None)  # no Lc dependence
        (a, p, e, h), der = self.routing.coefficients(beta, lc, derivatives)
        m = [a * a * wcc + 2 * a * p * wc + p * p * w0, e * e * wss, h * h * w0 + zero,
             a * e * wcs + p * e * ws, a * h * wc + p * h * w0, e * h * ws]
        if not derivatives:
            return m, None
        ab, pb, eb, hb, pl = der
        db = [2 * a * ab * wcc + 2 * (ab * p + a * pb) * wc + 2 * p * pb * w0, 2 * e * eb * wss,
              2 * h * hb * w0 + zero, (ab * e + a * eb) * wcs + (pb * e + p * eb) * ws,
              (ab * h + a * hb) * wc + (pb * h + p * hb) * w0, (eb * h + e * hb) * ws]
        dg = [-2 * a * a * wcs - 2 * a * p * ws, 2 * e * e * wcs, zero, a * e * (wcc - wss) + p * e * wc,
              -a * h * ws, e * h * wc]
        dl = [2 * a * pl * wc + 2 * p * pl * w0, zero, zero, pl * e * ws, pl * h * w0, zero]
        return m, (db, dg, dl)

    def entries(self, beta, gamma, lc, derivatives: bool = False):
        """M entries (bb, gg, LL, bg, bL, gL) and, optionally, their ∂β, ∂γ, ∂Lc."""
        mb, db = self.body(beta, lc, derivatives)
        md, dd = self.drive(beta, gamma, lc, derivatives)
        m = [a + b for a, b in zip(mb, md)]
        if not derivatives:
            return m, None
        dl = db[1] if dd[2] is None else [a + b for a, b in zip(db[1], dd[2])]
        return m, ([a + b for a, b in zip(db[0], dd[0])], dd[1], dl)

    @staticmethod
    def _quadratic(e, bd, gd, ld):
        """½ q̇ᵀ E q̇ for symmetric entries e = (bb, gg, LL, bg, bL, gL)."""
        bb, gg, ll, bg, bl, gl = e
        return 0.5 * (bb * bd * bd + gg * gd * gd + ll * ld * ld) + bg * bd * gd + bl * bd * ld + gl * gd * ld

    def rate_terms(self, beta, gamma, lc, bd, gd, ld):
        """Cᵀq̇ = ½ q̇ᵀ (∂M/∂q_k) q̇ for k = β, γ, Lc (three entries, no 3×3×3 assembly)."""
        _, (db, dg, dl) = self.entries(beta, gamma, lc, derivatives=True)
        return [self._quadratic(e, bd, gd, ld) for e in (db, dg, dl)]

    def momentum_and_rate(self, beta, gamma, lc, bd, gd, ld):
        """(p, Cᵀq̇) from one evaluation of the entries: p = M q̇ (eq 34) and
        ½ q̇ᵀ (∂M/∂q_k) q̇ for k = β, γ, Lc; each three entries (floats or (...,))."""
        m, (db, dg, dl) = self.entries(beta, gamma, lc, derivatives=True)
        bb, gg, ll, bg, bl, gl = m
        p = [bb * bd + bg * gd + bl * ld, bg * bd + gg * gd + gl * ld, bl * bd + gl * gd + ll * ld]
        return p, [self._quadratic(e, bd, gd, ld) for e in (db, dg, dl)]

    def mass_matrix(self, beta, gamma, lc):
        shape = np.shape(beta)
        m, _ = self.entries(beta, gamma, lc)
        return assemble(m, shape)

    def mass_and_derivative(self, beta, gamma, lc):
        """M (..., 3, 3) and dM (..., 3, 3, 3) with dM[..., k, i, j] = ∂M_ij/∂q_k."""
        shape = np.shape(beta)
        m, (db, dg, dl) = self.entries(beta, gamma, lc, derivatives=True)
        dm = np.stack([assemble(e, shape) for e in (db, dg, dl)], axis=-3)
        return assemble(m, shape), dm
