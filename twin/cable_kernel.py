"""Compiled per-step cable solve: hole-by-hole capstan friction and slack ropes (see twin/friction.py).

Unknowns per active cable j (rows): the rope release φ_j ≤ 0 on L_0 (weight hung), the line
friction on L_0 (optional), and the hole frictions f_jk = T_{k−1} − T_k on the partial
tendons L_k (cable from hole k to its anchor), k = 0..n−1. Generalized force Σ x_r·J_rᵀ;
cable speeds after the step l̇ = l̇_free + A·x with A = h·J·H⁻¹·Jᵀ, H = M + h·D.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import mjc
from .cable_rows import gauge, solve_rows
from .lane_solve import LANES, solve_lanes

__all__ = ["cable_solve", "gauge_after_step"]


@numba.njit(cache=True, _nrt=False)
def _unit(xpos, a, b):
    """u = (p_b − p_a)/|p_b − p_a| of sites a, b of xpos (nsite, 3) m, as three scalars."""
    u0, u1, u2 = xpos[b, 0] - xpos[a, 0], xpos[b, 1] - xpos[a, 1], xpos[b, 2] - xpos[a, 2]
    s = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    return u0 / s, u1 / s, u2 / s


@numba.njit(cache=True, _nrt=False)
def _tendon_jacobians(xpos, route, nanc, cdof, com, n_jac, jac, wraps, acc):
    """Partial-tendon Jacobians jac[j, k] = ∂L_k/∂q (nv,) for k < n_jac and hole wrap angles.

    L_k = Σ_{i≥k} |s_i|, s_i = p_{i+1} − p_i between route sites. A dof moving both ends of
    s_i moves it rigidly, so only the dofs between the two sites count (the chain moves site
    (j, k) by its first nanc[j, k] dofs): ∂|s_i|/∂q_d = u·(cdof_lin,d + cdof_rot,d × (p_{i+1} − com)).
    acc (nv,): scratch. No allocation (compiled without reference counting).
    """
    nv = cdof.shape[0]
    n = route.shape[1] - 1
    for j in range(3):
        for i in range(nv):
            acc[i] = 0.0
        for k in range(n - 1, -1, -1):
            u0, u1, u2 = _unit(xpos, route[j, k], route[j, k + 1])
            s = route[j, k + 1]
            r0, r1, r2 = xpos[s, 0] - com[0], xpos[s, 1] - com[1], xpos[s, 2] - com[2]
            for i in range(nanc[j, k], nanc[j, k + 1]):
                w0, w1, w2 = cdof[i, 0], cdof[i, 1], cdof[i, 2]
                acc[i] += (u0 * (cdof[i, 3] + w1 * r2 - w2 * r1) + u1 * (cdof[i, 4] + w2 * r0 - w0 * r2)
                           + u2 * (cdof[i, 5] + w0 * r1 - w1 * r0))
            if k < n_jac:
                for i in range(nv):
                    jac[j, k, i] = acc[i]
        prev0, prev1, prev2 = 0.0, 0.0, 1.0              # the rope enters the base hole from below
        for k in range(n):                               # η_k: turn of the cable at hole k
            u0, u1, u2 = _unit(xpos, route[j, k], route[j, k + 1])
            c = prev0 * u0 + prev1 * u1 + prev2 * u2
            wraps[j, k] = math.acos(min(1.0, max(-1.0, c)))
            prev0, prev1, prev2 = u0, u1, u2


@numba.njit(cache=True)
def cable_solve(f_factor, f_solve, m, d, xpos, route, nanc, cdof, com, mval, diag, damping, h, qvel, qfrc_smooth,
                pull, mass, g, mu, line_wrap, x, qfrc, profile, rates, wraps, sweeps, tol, dv, want_dv, vnew,
                integrate, factor):
    """Solve the cable rows of one step; returns the sweeps used.

    In: mj_factorM and mj_solveM addresses (twin/mjc.py), model and data addresses, site positions xpos
    (nsite, 3) m, route (3, n+1) site ids, nanc (3, n+1) dofs moving each site, cdof (nv, 6),
    com (3,) m, data.M and the index of its diagonal, damping (nv,), h s, qvel (nv,), qfrc_smooth (nv,), pull (3,) N actuator, mass (3,) kg hung, g m/s²,
    μ, line_wrap rad. x (3, n+2) rows [rope, line, hole 0..n−1], warm start, updated.
    Out: qfrc (nv,) N or N·m, profile (3, n+1) N [gauge, segment 0..n−1], rates (3, n) l̇_k
    after the step m/s, wraps (3, n) rad; if ``want_dv``, dv (nv,) = h·H⁻¹·qfrc, m/s or rad/s;
    if ``integrate``, vnew (nv,) = q̇ + h·H⁻¹(qfrc_smooth + qfrc), the implicitfast velocity
    update (H = M + h·D: dof damping is the model's only velocity derivative).
    factor: (data.qLD, data.qLDiagInv, model.M_rownnz, M_rowadr, M_colind), views of the factor that
    ``mj_factorM`` writes: H⁻¹[qfrc_smooth, Jᵀ] by :func:`twin.lane_solve.solve_lanes` (``mj_solveM``'s
    numbers, the columns in vector lanes).
    data.qLD is left holding the factor of H (the implicit step factors its own H; without
    constraints nothing else reads qLD before the next mj_step1).
    """
    nv, n = qvel.shape[0], route.shape[1] - 1
    n_jac = n if mu > 0.0 else 1
    jac = np.empty((3, n_jac, nv))                       # every row written by _tendon_jacobians
    _tendon_jacobians(xpos, route, nanc, cdof, com, n_jac, jac, wraps, np.empty(nv))
    act = np.zeros(3, dtype=np.bool_)
    for j in range(3):
        act[j] = pull[j] > 0.0 or mass[j] > 0.0
    cols = 0
    for j in range(3):
        if act[j]:
            cols += n_jac
    qfrc[:] = 0.0
    profile[:] = 0.0
    rates[:] = 0.0
    if cols == 0:
        x[:] = 0.0
        if integrate:                                    # nothing to solve: MuJoCo's own step
            vnew[0] = np.nan
        return 0
    for i in range(nv):                                  # qLD ← factor of H = M + h·D
        mval[diag[i]] += h * damping[i]
    mjc.call_md(f_factor, m, d)
    for i in range(nv):
        mval[diag[i]] -= h * damping[i]
    nb = (cols + LANES) // LANES                         # column c: block c // LANES, lane c % LANES
    lanes = np.empty((nb, nv, LANES))
    for lane in range(cols + 1 - (nb - 1) * LANES, LANES):   # the last block's unused lanes: 0
        for i in range(nv):
            lanes[nb - 1, i, lane] = 0.0
    for i in range(nv):
        lanes[0, i, 0] = qfrc_smooth[i]
    cj = np.empty(cols, dtype=np.int64)                  # cable and hole of each column
    ck = np.empty(cols, dtype=np.int64)
    c = 0
    for j in range(3):
        if act[j]:
            for k in range(n_jac):
                b, lane = divmod(c + 1, LANES)
                for i in range(nv):
                    lanes[b, i, lane] = jac[j, k, i]
                cj[c], ck[c] = j, k
                c += 1
    solve_lanes(lanes, factor[0], factor[1], factor[2], factor[3], factor[4])          # H⁻¹ [qfrc_smooth, Jᵀ]
    sol = np.empty((cols + 1, nv))
    for c in range(cols + 1):
        b, lane = divmod(c, LANES)
        for i in range(nv):
            sol[c, i] = lanes[b, i, lane]
    amat = np.empty((cols, cols))
    vel = np.empty(cols)                                 # l̇ of each column with the current x
    v0 = np.empty(cols)
    for a in range(cols):
        ja = jac[cj[a], ck[a]]
        v0[a] = np.dot(ja, qvel)
        vel[a] = v0[a] + h * np.dot(ja, sol[0])
        for b in range(a + 1):
            amat[a, b] = amat[b, a] = h * np.dot(ja, sol[b + 1])
    col0 = np.full(3, -1, dtype=np.int64)
    for a in range(cols):
        if ck[a] == 0:
            col0[cj[a]] = a
    used = solve_rows(act, n, wraps, mu, line_wrap, pull, mass, g, h, amat, vel, v0, col0, x, sweeps, tol)
    for j in range(3):                                   # tension profile: gauge, then each segment
        if not act[j]:
            x[j] = 0.0
            continue
        t = max(gauge(pull[j], mass[j], g, h, vel[col0[j]], v0[col0[j]], x[j, 0]), 0.0)
        profile[j, 0] = t
        t -= x[j, 1]
        for k in range(n):
            t -= x[j, 2 + k]
            profile[j, 1 + k] = t
    for a in range(cols):
        j, k = cj[a], ck[a]
        xa = x[j, 2 + k] + (x[j, 0] + x[j, 1] if k == 0 else 0.0)
        for i in range(nv):
            qfrc[i] += xa * jac[j, k, i]
        if mu > 0.0:
            rates[j, k] = vel[a]
    if integrate:                                        # q̇' = q̇ + h H⁻¹ (qfrc_smooth + Σ X_c J_cᵀ)
        for i in range(nv):
            vnew[i] = qvel[i] + h * sol[0, i]
        for a in range(cols):
            j, k = cj[a], ck[a]
            xa = x[j, 2 + k] + (x[j, 0] + x[j, 1] if k == 0 else 0.0)
            for i in range(nv):
                vnew[i] += h * xa * sol[a + 1, i]
    if want_dv:                                          # dv = h H⁻¹ qfrc
        mjc.call_solve(f_solve, m, d, dv.ctypes.data, qfrc.ctypes.data, 1)
        for i in range(nv):
            dv[i] *= h
    return used


@numba.njit(cache=True, _nrt=False)
def gauge_after_step(ten_j, qvel0, qvel1, pull, mass, g, h, out):
    """Rope tensions (3,) N pull + m(g + l̈), l̈ = J·(q̇1 − q̇0)/h; returns min over the cables."""
    lo = np.inf
    for j in range(3):
        dv = 0.0
        for i in range(qvel0.shape[0]):
            dv += ten_j[j, i] * (qvel1[i] - qvel0[i])
        out[j] = pull[j] + mass[j] * (g + dv / h)
        lo = min(lo, out[j])
    return lo
