"""Forward dynamics of eq 29 and its time integration, regular down to β → 0.

M q̈ = D F_tot + J_epᵀ Fe − C q̇ − K − Q_f, with C q̇ = Ṁ q̇ − Cᵀ q̇ (Ṁ = C + Cᵀ) and
Cᵀ q̇ = ½ q̇ᵀ ∂M/∂q q̇. The γ-row and -column of M vanish like β (M_γγ ~ β²), so the system
is solved in the scaled form (S M S) z = S rhs, S = diag(1, 1/β, 1), z = (β̈, β γ̈, L̈c), whose
matrix stays well conditioned as β → 0. At β = 0 exactly γ is no coordinate: γ̈ = 0 is
returned (β̈ and L̈c are exact; motion through the straight pose within a plane is regular,
with β changing sign).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from . import kinematics as kin
from ._inertia import assemble

__all__ = ["friction", "friction_scalar", "forward", "forward_scalar", "integrate"]

_BETA_EFF = 1e-100


def friction(model, q, qd, f_tot, dmat):
    """Q_f (..., 3) = Σ_j F_tot,j (e^{μη} − 1) tanh(ΔL̇_j / v_s) D_j, η = |β| (1 − 1/(2n))."""
    eta = np.abs(np.asarray(q)[..., 0]) * (1 - 0.5 / model.params.n_sections)
    f = np.asarray(f_tot) * np.expm1(model.friction_coefficient * eta)[..., None]
    slide = np.einsum("...ij,...i->...j", dmat, qd)  # ΔL̇_j = D_jᵀ q̇
    return np.einsum("...ij,...j->...i", dmat, f * np.tanh(slide / model.friction_velocity))


def friction_scalar(model, q, qd, f_tot, d=None) -> list[float]:
    """:func:`friction` for one pose: q, qd, f_tot (3,) sequences of floats → Q_f, 3 floats.
    d: D of the pose as :meth:`~estimators._routing.Routing.rows` (computed if None)."""
    b, g, lc = q
    bd, gd, ld = qd
    if d is None:
        d = model._routing.rows(b, g, lc)
    scale = math.expm1(model.friction_coefficient * (abs(b) * (1 - 0.5 / model.params.n_sections)))
    vs = model.friction_velocity
    w = [f_tot[j] * scale * math.tanh((d[j] * bd + d[3 + j] * gd + d[6 + j] * ld) / vs) for j in range(3)]
    return [d[3 * i] * w[0] + d[3 * i + 1] * w[1] + d[3 * i + 2] * w[2] for i in range(3)]


def _drive_coriolis(w, routing, b, lc, ca, sa, bd, gd, ld):
    """Σ_j w_j ΔL̈_j,vel D_j, ΔL̈_j,vel = q̇ᵀ (∂D_j/∂q) q̇ (eq 21 term), D_j = (a cα + p, e sα, h).

    d/dt ∂T/∂q̇ − ∂T/∂q of T = ½ Σ w_j ΔL̇_j² is Σ_j w_j ΔL̈_j D_j; written this way its γ-row
    carries the explicit factor β (e = −dβ or −d·2n sin(β/2n)), so dividing by β is exact.
    """
    (a, p, e, h), _ = routing.coefficients(b, lc)
    wa = np.asarray(w) * routing.velocity_terms(b, lc, ca, sa, bd, gd, ld)
    return np.stack([a * np.sum(wa * ca, axis=-1) + p * np.sum(wa, axis=-1), e * np.sum(wa * sa, axis=-1),
                     h * np.sum(wa, axis=-1)], axis=-1)


def forward(model, q, qd, f_tot, wrench):
    """q̈ (..., 3) for batches (numpy)."""
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    b, g, lc = q[..., 0], q[..., 1], q[..., 2]
    tiny = np.abs(b) < _BETA_EFF
    be = np.where(tiny, _BETA_EFF, b)
    qe = q.copy()
    qe[..., 0] = be
    inertia = model._inertia
    mb, (db, dl) = inertia.body(be, lc, derivatives=True)
    md, _ = inertia.drive(be, g, lc)
    shape = be.shape
    m = assemble([x + y for x, y in zip(mb, md)], shape)
    dmb, dml = assemble(db, shape), assemble(dl, shape)
    bd, ld = qd[..., 0], qd[..., 2]
    mdot = dmb * bd[..., None, None] + dml * ld[..., None, None]
    ct = np.stack([0.5 * np.einsum("...i,...ij,...j->...", qd, dmb, qd), 0 * bd,
                   0.5 * np.einsum("...i,...ij,...j->...", qd, dml, qd)], axis=-1)
    a = kin.cable_angles(g)
    ca, sa = np.cos(a), np.sin(a)
    cqd = np.einsum("...ij,...j->...i", mdot, qd) - ct \
        + _drive_coriolis(inertia.w, model._routing, be, lc, ca, sa, bd, qd[..., 1], ld)
    dmat = model._routing.matrix(qe)
    rhs = np.einsum("...ij,...j->...i", dmat, f_tot) - cqd - model._stiffness(qe)
    if wrench is not None:
        rhs = rhs + np.einsum("...ki,...k->...i", kin.jacobian(qe), wrench)
    if model.friction_coefficient:
        rhs = rhs - friction(model, qe, qd, f_tot, dmat)
    s = np.ones(q.shape)
    s[..., 1] = 1.0 / be
    z = np.linalg.solve(m * s[..., :, None] * s[..., None, :], (rhs * s)[..., None])[..., 0]
    z[..., 1] = np.where(tiny, 0.0, z[..., 1] * s[..., 1])
    return z


def _full(e):
    bb, gg, ll, bg, bl, gl = e
    return ((bb, bg, bl), (bg, gg, gl), (bl, gl, ll))


def _solve3(a, r):
    """Cramer's rule for a 3×3 system (a nested tuples, r list)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    c0 = a11 * a22 - a12 * a21
    c1 = a12 * a20 - a10 * a22
    c2 = a10 * a21 - a11 * a20
    det = a00 * c0 + a01 * c1 + a02 * c2
    x0 = (r[0] * c0 + a01 * (r[2] * a12 - r[1] * a22) + a02 * (r[1] * a21 - r[2] * a11)) / det
    x1 = (a00 * (r[1] * a22 - r[2] * a12) + r[0] * c1 + a02 * (r[2] * a10 - r[1] * a20)) / det
    x2 = (a00 * (r[2] * a11 - r[1] * a21) + a01 * (r[1] * a20 - r[2] * a10) + r[0] * c2) / det
    return [x0, x1, x2]


def forward_scalar(model, q, qd, f_tot, wrench):
    """q̈ (3,) for one state, in Python floats (same equations as :func:`forward`)."""
    b, g, lc = (float(v) for v in q)
    bd, gd, ld = qv = [float(v) for v in qd]
    f = [float(v) for v in f_tot]
    tiny = abs(b) < _BETA_EFF
    be = _BETA_EFF if tiny else b
    inertia, routing = model._inertia, model._routing
    mb, (db, dl) = inertia.body(be, lc, derivatives=True)
    md, _ = inertia.drive(be, g, lc)
    mm = _full([x + y for x, y in zip(mb, md)])
    dmb, dml = _full(db), _full(dl)
    cqd = [sum((dmb[i][j] * bd + dml[i][j] * ld) * qv[j] for j in range(3)) for i in range(3)]
    cqd[0] -= 0.5 * sum(qv[i] * dmb[i][j] * qv[j] for i in range(3) for j in range(3))
    cqd[2] -= 0.5 * sum(qv[i] * dml[i][j] * qv[j] for i in range(3) for j in range(3))
    ca = [math.cos(g - phi) for phi in kin.CABLE_PHASES.tolist()]
    sa = [math.sin(g - phi) for phi in kin.CABLE_PHASES.tolist()]
    (a, p, e, h), (ab, pb, _, _, pl) = routing.coefficients(be, lc, derivatives=True)
    dcol = [(a * ca[j] + p, e * sa[j], h) for j in range(3)]  # D_j = ∂ΔL_j/∂q
    for j, wj in enumerate(inertia.w):
        if wj:  # w_j q̇ᵀ(∂D_j/∂q)q̇, see Routing.velocity_terms
            acc = wj * ((ab * ca[j] + pb) * bd * bd - 2 * a * sa[j] * bd * gd + e * ca[j] * gd * gd
                        + 2 * pl * bd * ld)
            cqd = [c + acc * x for c, x in zip(cqd, dcol[j])]
    kq = model._stiffness(np.array([be, g, lc])).tolist()
    rhs = [sum(dcol[j][i] * f[j] for j in range(3)) - cqd[i] - kq[i] for i in range(3)]
    if wrench is not None:
        jac = kin._jacobian_scalar(be, g, lc)
        rhs = [r + v for r, v in zip(rhs, (np.asarray(wrench, dtype=float) @ jac).tolist())]
    mu = model.friction_coefficient
    if mu:
        scale = math.expm1(mu * abs(be) * (1 - 0.5 / model.params.n_sections))
        for j in range(3):
            slide = sum(dcol[j][i] * qv[i] for i in range(3))
            fj = f[j] * scale * math.tanh(slide / model.friction_velocity)
            rhs = [rhs[i] - fj * dcol[j][i] for i in range(3)]
    s = 1.0 / be
    ms = ((mm[0][0], mm[0][1] * s, mm[0][2]), (mm[1][0] * s, mm[1][1] * s * s, mm[1][2] * s),
          (mm[2][0], mm[2][1] * s, mm[2][2]))
    z = _solve3(ms, [rhs[0], rhs[1] * s, rhs[2]])
    return np.array([z[0], 0.0 if tiny else z[1] * s, z[2]])


def integrate(model, t_eval, q0, qd0, f_of, w_of, *, rtol, atol, method):
    """solve_ivp on y = [β, γ, Lc − L0, β̇, γ̇, L̇c] (Lc shifted so rtol acts on its variation)."""
    l0 = model.params.length

    def rhs(t, y):
        q = np.array([y[0], y[1], y[2] + l0])
        w = None if w_of is None else w_of(t)
        acc = forward_scalar(model, q, y[3:], model.total_tensions(f_of(t)), w)
        return np.concatenate([y[3:], acc])

    y0 = np.concatenate([q0, qd0])
    y0[2] -= l0
    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), y0, method=method, t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"simulate: solve_ivp failed: {sol.message}")
    y = sol.y.T.copy()
    y[:, 2] += l0
    return sol.t, y[:, :3], y[:, 3:], int(sol.nfev)
