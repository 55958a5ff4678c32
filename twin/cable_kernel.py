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

from .cable_rows import gauge, solve_rows

__all__ = ["cable_solve", "gauge_after_step"]


@numba.njit(cache=True)
def _cholesky(h):
    """In place: lower-triangular L with L·Lᵀ = h (upper part left as is)."""
    n = h.shape[0]
    for j in range(n):
        s = h[j, j]
        for k in range(j):
            s -= h[j, k] * h[j, k]
        d = math.sqrt(s)
        h[j, j] = d
        for i in range(j + 1, n):
            s = h[i, j]
            for k in range(j):
                s -= h[i, k] * h[j, k]
            h[i, j] = s / d


@numba.njit(cache=True)
def _forward(lo, b, out):
    """out = L⁻¹ b (L lower triangular)."""
    for i in range(b.shape[0]):
        s = b[i]
        for k in range(i):
            s -= lo[i, k] * out[k]
        out[i] = s / lo[i, i]


@numba.njit(cache=True)
def _tendon_jacobians(xpos, route, anc, cdof, com, n_jac, jac, wraps):
    """Partial-tendon Jacobians jac[j, k] = ∂L_k/∂q (nv,) for k < n_jac and hole wrap angles.

    L_k = Σ_{i≥k} |p_{i+1} − p_i| over the route sites of cable j (site Jacobians from cdof:
    ∂p/∂q_i = cdof_lin,i + cdof_rot,i × (p − com) for the dofs ``anc`` moving the site).
    """
    nv = cdof.shape[0]
    n = route.shape[1] - 1
    jp = np.zeros((n + 1, 3, nv))
    for j in range(3):
        for k in range(n + 1):
            p = xpos[route[j, k]]
            for i in range(nv):
                if anc[j, k, i]:
                    r0, r1, r2 = p[0] - com[0], p[1] - com[1], p[2] - com[2]
                    w0, w1, w2 = cdof[i, 0], cdof[i, 1], cdof[i, 2]
                    jp[k, 0, i] = cdof[i, 3] + w1 * r2 - w2 * r1
                    jp[k, 1, i] = cdof[i, 4] + w2 * r0 - w0 * r2
                    jp[k, 2, i] = cdof[i, 5] + w0 * r1 - w1 * r0
                else:
                    jp[k, 0, i] = jp[k, 1, i] = jp[k, 2, i] = 0.0
        prev = np.array([0.0, 0.0, 1.0])                 # the rope enters the base hole from below
        acc = np.zeros(nv)
        for k in range(n - 1, -1, -1):
            a, b = xpos[route[j, k]], xpos[route[j, k + 1]]
            u = b - a
            u /= math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
            for i in range(nv):                          # ∂|s_k|/∂q = uᵀ(∂p_{k+1} − ∂p_k)
                acc[i] += (u[0] * (jp[k + 1, 0, i] - jp[k, 0, i]) + u[1] * (jp[k + 1, 1, i] - jp[k, 1, i])
                           + u[2] * (jp[k + 1, 2, i] - jp[k, 2, i]))
            if k < n_jac:
                jac[j, k] = acc
        for k in range(n):                               # η_k: turn of the cable at hole k
            a, b = xpos[route[j, k]], xpos[route[j, k + 1]]
            u = b - a
            u /= math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
            c = prev[0] * u[0] + prev[1] * u[1] + prev[2] * u[2]
            wraps[j, k] = math.acos(min(1.0, max(-1.0, c)))
            prev = u


@numba.njit(cache=True)
def cable_solve(xpos, route, anc, cdof, com, mval, rowadr, rownnz, colind, damping, h, qvel, qfrc_smooth,
                pull, mass, g, mu, line_wrap, x, qfrc, profile, rates, wraps, sweeps, tol):
    """Solve the cable rows of one step; returns the sweeps used.

    In: site positions xpos (nsite, 3) m, route (3, n+1) site ids, anc (3, n+1, nv) dof moves
    site, cdof (nv, 6), com (3,) m, M in MuJoCo's CSR (mval, rowadr, rownnz, colind), damping
    (nv,), h s, qvel (nv,), qfrc_smooth (nv,), pull (3,) N actuator, mass (3,) kg hung, g m/s²,
    μ, line_wrap rad. x (3, n+2) rows [rope, line, hole 0..n−1], warm start, updated.
    Out: qfrc (nv,) N or N·m, profile (3, n+1) N [gauge, segment 0..n−1], rates (3, n) l̇_k
    after the step m/s, wraps (3, n) rad.
    """
    nv, n = qvel.shape[0], route.shape[1] - 1
    n_jac = n if mu > 0.0 else 1
    jac = np.zeros((3, n_jac, nv))
    _tendon_jacobians(xpos, route, anc, cdof, com, n_jac, jac, wraps)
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
        return 0
    hm = np.zeros((nv, nv))                              # H = M + h·D (lower part)
    for i in range(nv):
        for a in range(rownnz[i]):
            hm[i, colind[rowadr[i] + a]] = mval[rowadr[i] + a]
        hm[i, i] += h * damping[i]
    _cholesky(hm)
    ys = np.empty(nv)
    _forward(hm, qfrc_smooth, ys)
    ycol = np.empty((cols, nv))
    cj = np.empty(cols, dtype=np.int64)                  # cable and hole of each column
    ck = np.empty(cols, dtype=np.int64)
    c = 0
    for j in range(3):
        if act[j]:
            for k in range(n_jac):
                _forward(hm, jac[j, k], ycol[c])
                cj[c], ck[c] = j, k
                c += 1
    amat = np.empty((cols, cols))
    vel = np.empty(cols)                                 # l̇ of each column with the current x
    v0 = np.empty(cols)
    for a in range(cols):
        v0[a] = np.dot(jac[cj[a], ck[a]], qvel)
        vel[a] = v0[a] + h * np.dot(ycol[a], ys)
        for b in range(a + 1):
            amat[a, b] = amat[b, a] = h * np.dot(ycol[a], ycol[b])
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
    return used


@numba.njit(cache=True)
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
