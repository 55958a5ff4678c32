"""Compiled observer kernels (numba, cached on disk): one sample of IFS, EIFS or EFOGM.

:func:`observer_sample` is the whole per-sample update (eq 33 or the EFOGM residual,
then eq 31); :func:`observer_batch` is a compiled loop over it, so a batch equals the
update loop exactly. Inputs are the q and tensions the observers build
(:class:`~estimators.lc_modes.LcSelector`), the model's packed record
(:attr:`estimators.analytic_model.AnalyticModel.record`) and an observer's packed settings
(layout below). The vectorised model methods and :func:`estimators.projection.project_wrench`
are the reference these kernels are tested against (tests/test_observer_kernels.py).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._kernels import (L0, MU, WEIGHT1, WS_KKT, WS_RHS, actuation, cable_trig, friction, jacobian,
                       momentum_and_rate, stiffness)

IFS, EIFS, EFOGM = 0, 1, 2
OK, TIME_NOT_INCREASING, SINGULAR = 0, 1, 2
#: settings: kind, Kp 1/s, f_c Hz, friction (0/1), δ, ρ, closed form applies (0/1; diagonal
#: Se, estimators._projection_closed), Se (36, row-major), Se·Wse (6), Wse (6)
KIND, GAIN, CUTOFF, FRICTION, DELTA, RHO, CLOSED, SE, SW, WSE = 0, 1, 2, 3, 4, 5, 6, 7, 43, 49
SETTINGS_SIZE = 55
_EPS = 1e-10  # as estimators._projection_closed._EPS
#: state: started, t_prev s, q_prev (3), q̇ (3) | EFOGM: p_prev (3), u_prev (3), r (3)
STARTED, T_PREV, Q_PREV, QD, P_PREV, U_PREV, R = 0, 1, 2, 5, 8, 11, 14
VELOCITY_STATE_SIZE, STATE_SIZE = 8, 17
ROW_FLOOR = 1e-13  # as estimators.projection.ROW_FLOOR
WS_SIZE = 112  # as estimators._kernels.WS_SIZE


@njit(cache=True, error_model="numpy")
def velocity_step(state, t, q, cutoff_hz):
    """Causal q̇ (estimators.velocity) into state[QD:QD + 3]: v = Δq/Δt (γ wrapped to
    (−π, π]), q̇_k = a q̇_{k−1} + (1 − a) v, a = e^{−2π f_c Δt}; q̇_0 = 0. State unchanged on error."""
    if state[STARTED] != 0.0:
        dt = t - state[T_PREV]
        if not dt > 0:
            return TIME_NOT_INCREASING
        a = math.exp(-2 * math.pi * cutoff_hz * dt)
        for i in range(3):
            d = q[i] - state[Q_PREV + i]
            if i == 1:
                d = (d + math.pi) % (2 * math.pi) - math.pi
            state[QD + i] = a * state[QD + i] + (1 - a) * (d / dt)
    state[STARTED], state[T_PREV] = 1.0, t
    for i in range(3):
        state[Q_PREV + i] = q[i]
    return OK


@njit(cache=True, error_model="numpy")
def velocity_series(time, q, cutoff_hz, state, out):
    """velocity_step over rows; → (code, index of the failing row or −1)."""
    for n in range(time.size):
        code = velocity_step(state, time[n], q[n], cutoff_hz)
        if code != OK:
            return code, n
        for i in range(3):
            out[n, i] = state[QD + i]
    return OK, -1


@njit(cache=True, error_model="numpy")
def static_tau(par, q, f, trig):
    """Eq 33 (sign per discrepancy 2): τ̂e = K(q) − D(q) F; → (τ̂e, D row-major)."""
    k = stiffness(par, q[0], q[2], trig)
    d = actuation(par, q[0], q[2], trig)
    return (k[0] - (d[0] * f[0] + d[1] * f[1] + d[2] * f[2]), k[1] - (d[3] * f[0] + d[4] * f[1] + d[5] * f[2]),
            k[2] - (d[6] * f[0] + d[7] * f[1] + d[8] * f[2])), d


@njit(cache=True, error_model="numpy")
def efogm_step(par, cfg, state, t, q, f, trig, ws, out):
    """r_k = a r_{k−1} + (1 − a)[(p_k − p_{k−1})/Δt − (u_k + u_{k−1})/2], a = e^{−Kp Δt},
    p = M q̇ (eq 34), u = Cᵀq̇ − K − Q_f + D F (discrepancy 5); r_0 = 0. out (3,) = r."""
    started = state[STARTED] != 0.0
    t_prev = state[T_PREV]
    code = velocity_step(state, t, q, cfg[CUTOFF])
    if code != OK:
        return code
    qd = (state[QD], state[QD + 1], state[QD + 2])
    p, rate = momentum_and_rate(par, q, qd, trig, ws)
    tau_s, dmat = static_tau(par, q, f, trig)
    u0, u1, u2 = rate[0] - tau_s[0], rate[1] - tau_s[1], rate[2] - tau_s[2]
    if cfg[FRICTION] != 0.0 and par[MU] != 0.0:
        f_tot = (f[0] + par[WEIGHT1], f[1] + par[WEIGHT1 + 1], f[2] + par[WEIGHT1 + 2])
        qf = friction(par, q[0], qd, f_tot, dmat)
        u0, u1, u2 = u0 - qf[0], u1 - qf[1], u2 - qf[2]
    u = (u0, u1, u2)
    if started:
        dt = t - t_prev
        a = math.exp(-cfg[GAIN] * dt)
        for i in range(3):
            state[R + i] = a * state[R + i] + (1 - a) * ((p[i] - state[P_PREV + i]) / dt
                                                         - 0.5 * (u[i] + state[U_PREV + i]))
    for i in range(3):
        state[P_PREV + i], state[U_PREV + i] = p[i], u[i]
        out[i] = state[R + i]
    return OK


@njit(cache=True, error_model="numpy")
def _solve(a, b, n):
    """a x = b (a: n × n row-major in a flat array, b: n) by Gaussian elimination with
    partial pivoting, in place (x in b); False if a pivot is exactly 0."""
    for k in range(n):
        piv = k
        for i in range(k + 1, n):
            if abs(a[i * n + k]) > abs(a[piv * n + k]):
                piv = i
        if a[piv * n + k] == 0.0:
            return False
        if piv != k:
            for j in range(n):
                a[k * n + j], a[piv * n + j] = a[piv * n + j], a[k * n + j]
            b[k], b[piv] = b[piv], b[k]
        inv = a[k * n + k]
        for i in range(k + 1, n):
            lik = a[i * n + k] / inv
            if lik != 0.0:
                for j in range(k + 1, n):
                    a[i * n + j] -= lik * a[k * n + j]
                b[i] -= lik * b[k]
    for k in range(n - 1, -1, -1):
        acc = b[k]
        for j in range(k + 1, n):
            acc -= a[k * n + j] * b[j]
        b[k] = acc / a[k * n + k]
    return True


@njit(cache=True, error_model="numpy")
def project(cfg, jac, m, tau, ws, out):
    """Eq 31 by its KKT system (estimators.projection): min ½(F − Wse)ᵀSe(F − Wse) s.t.
    J F = τ̂e, J = first m columns of J_ep (18-tuple, row-major) transposed, rows scaled by
    their norms (a row below ROW_FLOOR × the largest is dropped); unregularised first,
    then with δ, ρ."""
    s0 = s1 = s2 = 0.0
    for k in range(6):
        s0 += jac[3 * k] * jac[3 * k]
        s1 += jac[3 * k + 1] * jac[3 * k + 1]
        s2 += jac[3 * k + 2] * jac[3 * k + 2]
    norms = (math.sqrt(s0), math.sqrt(s1), math.sqrt(s2) if m == 3 else 0.0)
    big = max(norms[0], norms[1], norms[2])
    scale = (1.0 / norms[0] if norms[0] > ROW_FLOOR * big else 0.0,
             1.0 / norms[1] if norms[1] > ROW_FLOOR * big else 0.0,
             1.0 / norms[2] if norms[2] > ROW_FLOOR * big else 0.0)
    n = 6 + m
    kkt, x = ws[WS_KKT:WS_KKT + n * n], ws[WS_RHS:WS_RHS + n]
    for attempt in range(2):
        d, r = (0.0, 0.0) if attempt == 0 else (cfg[DELTA], cfg[RHO])
        for i in range(6):
            for j in range(6):
                kkt[i * n + j] = cfg[SE + 6 * i + j]
            kkt[i * n + i] += d
            x[i] = cfg[SW + i]
        for i in range(m):
            for k in range(6):
                v = jac[3 * k + i] * scale[i]
                kkt[(6 + i) * n + k] = v
                kkt[k * n + 6 + i] = v
            for j in range(m):
                kkt[(6 + i) * n + 6 + j] = -r if i == j else 0.0
            x[6 + i] = tau[i] * scale[i]
        if _solve(kkt, x, n):
            good, big_x = True, 0.0
            for i in range(n):
                good = good and math.isfinite(x[i])
                big_x = max(big_x, abs(x[i]))
            if good and (attempt == 1 or big_x < 1e12):
                for i in range(6):
                    out[i] = x[i]
                return OK
    return SINGULAR


@njit(cache=True, error_model="numpy")
def _dot3(w, i, j):
    return w[i] * w[j] + w[i + 1] * w[j + 1] + w[i + 2] * w[j + 2]


@njit(cache=True, error_model="numpy")
def _cross3(w, i, j, out):
    w[out] = w[i + 1] * w[j + 2] - w[i + 2] * w[j + 1]
    w[out + 1] = w[i + 2] * w[j] - w[i] * w[j + 2]
    w[out + 2] = w[i] * w[j + 1] - w[i + 1] * w[j]


# closed-form scratch in ws (the KKT area, unused until the closed form fails):
# js (3 × 6, row-scaled J_epᵀ), r, c_0, c_1, c_2 (free columns of js), u, t, free, weighted
_JS, _R, _C, _U, _T, _FREE, _WEIGHTED = WS_KKT, WS_KKT + 18, WS_KKT + 21, WS_KKT + 30, WS_KKT + 33, \
    WS_KKT + 36, WS_KKT + 42


@njit(cache=True, error_model="numpy")
def project_closed(cfg, jac, m, tau, ws, out):
    """Eq 31 in closed form for a diagonal Se (:mod:`estimators._projection_closed`, one sample):
    |free| = m: J_U x_U = r by Cramer's rule; |free| = 2, m = 3: x_P = S_P⁻¹ a (uᵀr)/(aᵀS_P⁻¹a),
    u = c₁ × c₂, a = J_Pᵀ u, then x_U from the 2×2 normal equations. False where ill-posed
    (then the KKT route decides). r = τ̂e − J Wse; vectors of length m padded with zeros."""
    s0 = s1 = s2 = 0.0
    for k in range(6):
        s0 += jac[3 * k] * jac[3 * k]
        s1 += jac[3 * k + 1] * jac[3 * k + 1]
        s2 += jac[3 * k + 2] * jac[3 * k + 2]
    n0, n1, n2 = math.sqrt(s0), math.sqrt(s1), math.sqrt(s2) if m == 3 else 1.0
    big = max(n0, n1, n2 if m == 3 else 0.0)
    if not (n0 > ROW_FLOOR * big and n1 > ROW_FLOOR * big and n2 > ROW_FLOOR * big):
        return False  # a row the KKT route drops (β ≈ 0)
    for i in range(3):
        ni = n0 if i == 0 else (n1 if i == 1 else n2)
        acc = tau[i] / ni if i < m else 0.0
        for k in range(6):
            v = jac[3 * k + i] / ni if i < m else 0.0
            ws[_JS + 6 * i + k] = v
            acc -= v * cfg[WSE + k]
        ws[_R + i] = acc
    nf = nw = 0
    for k in range(6):
        if cfg[SE + 7 * k] == 0.0:
            ws[_FREE + nf] = k
            nf += 1
        else:
            ws[_WEIGHTED + nw] = k
            nw += 1
    for f in range(3):
        for i in range(3):
            ws[_C + 3 * f + i] = ws[_JS + 6 * i + int(ws[_FREE + f])] if f < nf else 0.0
    for k in range(6):
        out[k] = cfg[WSE + k]
    c0, c1, c2 = _C, _C + 3, _C + 6
    if nf == m and m == 3:
        _cross3(ws, c1, c2, _U)
        det = _dot3(ws, c0, _U)
        if not abs(det) > _EPS * math.sqrt(_dot3(ws, c0, c0)) * math.sqrt(_dot3(ws, _U, _U)):
            return False
        out[int(ws[_FREE])] += _dot3(ws, _R, _U) / det
        _cross3(ws, _R, c2, _T)
        out[int(ws[_FREE + 1])] += _dot3(ws, c0, _T) / det
        _cross3(ws, c1, _R, _T)
        out[int(ws[_FREE + 2])] += _dot3(ws, c0, _T) / det
        return True
    if nf == m:
        det = ws[c0] * ws[c1 + 1] - ws[c0 + 1] * ws[c1]
        if not abs(det) > _EPS * math.sqrt(_dot3(ws, c0, c0)) * math.sqrt(_dot3(ws, c1, c1)):
            return False
        out[int(ws[_FREE])] += (ws[_R] * ws[c1 + 1] - ws[_R + 1] * ws[c1]) / det
        out[int(ws[_FREE + 1])] += (ws[c0] * ws[_R + 1] - ws[c0 + 1] * ws[_R]) / det
        return True
    _cross3(ws, c0, c1, _U)  # ⟂ range(J_U)
    uu, g11, g12, g22 = _dot3(ws, _U, _U), _dot3(ws, c0, c0), _dot3(ws, c0, c1), _dot3(ws, c1, c1)
    denom = smax = 0.0
    for q in range(nw):
        k = int(ws[_WEIGHTED + q])
        a = ws[_JS + k] * ws[_U] + ws[_JS + 6 + k] * ws[_U + 1] + ws[_JS + 12 + k] * ws[_U + 2]
        denom += 1.0 / cfg[SE + 7 * k] * a * a
        smax = max(smax, 1.0 / cfg[SE + 7 * k])
    if not (uu > _EPS * g11 * g22 and denom > _EPS * uu * smax):
        return False
    ur = _dot3(ws, _U, _R)
    for i in range(3):
        ws[_T + i] = ws[_R + i]  # res = r − J_P x_P
    for q in range(nw):
        k = int(ws[_WEIGHTED + q])
        a = ws[_JS + k] * ws[_U] + ws[_JS + 6 + k] * ws[_U + 1] + ws[_JS + 12 + k] * ws[_U + 2]
        xk = 1.0 / cfg[SE + 7 * k] * a * (ur / denom)
        out[k] += xk
        for i in range(3):
            ws[_T + i] -= ws[_JS + 6 * i + k] * xk
    b1, b2 = _dot3(ws, c0, _T), _dot3(ws, c1, _T)
    det = g11 * g22 - g12 * g12
    out[int(ws[_FREE])] += (g22 * b1 - g12 * b2) / det
    out[int(ws[_FREE + 1])] += (g11 * b2 - g12 * b1) / det
    return True


@njit(cache=True, error_model="numpy")
def observer_sample(par, cfg, state, t, q, f, ws, tau_out, wrench_out):
    """One update: τ̂e into tau_out (3,), F̂e into wrench_out (6,); ws: workspace
    (:data:`WS_SIZE`); → status code."""
    kind = int(cfg[KIND])
    trig = cable_trig(q[1])
    if kind == EFOGM:
        code = efogm_step(par, cfg, state, t, q, f, trig, ws, tau_out)
        if code != OK:
            return code
    else:
        tau = static_tau(par, q, f, trig)[0]
        tau_out[0], tau_out[1], tau_out[2] = tau
    jac = jacobian(q[0], trig, q[2])
    m = 2 if kind == IFS else 3  # IFS: Fx, Fy only
    if cfg[CLOSED] != 0.0 and project_closed(cfg, jac, m, tau_out, ws, wrench_out):
        return OK
    return project(cfg, jac, m, tau_out, ws, wrench_out)


@njit(cache=True, error_model="numpy")
def observer_batch(par, cfg, state, time, q, f, tau_out, wrench_out):
    """observer_sample over the rows of time (N,), q (N, 3), f (N, 3); → (code, failing row or −1)."""
    ws = np.empty(WS_SIZE)
    for n in range(time.size):
        code = observer_sample(par, cfg, state, time[n], q[n], f[n], ws, tau_out[n], wrench_out[n])
        if code != OK:
            return code, n
    return OK, -1


@njit(cache=True, error_model="numpy")
def axial_equilibrium(par, bg, f, iterations, out):
    """Lc (N,) with K_L(β, γ, Lc) = (D(q) F)_L for rows of bg (N, 2), f (N, 3): Newton's method
    from L0 with the slope from a step h = 1e-9 L0 (estimators.lc_modes.axial_equilibrium_lc)."""
    h = 1e-9 * par[L0]
    for n in range(bg.shape[0]):
        b, trig, lc = bg[n, 0], cable_trig(bg[n, 1]), par[L0]
        for _ in range(iterations):
            d0, d1 = actuation(par, b, lc, trig), actuation(par, b, lc + h, trig)
            r0 = stiffness(par, b, lc, trig)[2] - (d0[6] * f[n, 0] + d0[7] * f[n, 1] + d0[8] * f[n, 2])
            r1 = stiffness(par, b, lc + h, trig)[2] - (d1[6] * f[n, 0] + d1[7] * f[n, 1] + d1[8] * f[n, 2])
            lc = lc - r0 * h / (r1 - r0)  # Newton step, slope ≈ E·A/L0
        out[n] = lc

