"""Compiled observer kernels (numba, cached on disk): one sample of IFS, EIFS or EFOGM.

:func:`observer_sample` is the whole per-sample update (eq 33 or the EFOGM residual,
then eq 31); :func:`observer_batch` is a compiled loop over it, so a batch equals the
update loop exactly. Inputs are the q and tensions the observers build
(:class:`~estimators.lc_modes.LcSelector`), the model's packed record
(:attr:`estimators.analytic_model.AnalyticModel.record`) and an observer's packed settings
(layout below). The vectorised model methods and :func:`estimators.projection.project_wrench`
are the reference these kernels are tested against (tests/test_observer_kernels.py).

The per-sample pieces (:func:`velocity_step`, :func:`static_tau`, :func:`efogm_step`,
:func:`project_closed`, :func:`observer_sample`) are ``inline="always"`` (pasted in numba's
IR), so :func:`observer_batch` is one compiled loop without calls on the closed-form path;
LLVM alone kept the larger helpers as calls, 1.2–1.5× the time per sample. Eq 31's closed
form works on locals (no workspace traffic); the KKT fallback keeps its workspace.

The loops (:func:`observer_batch`, :func:`velocity_series`, :func:`axial_equilibrium`) and the
KKT route are compiled without numba's reference counting (``_nrt=False``): they allocate
nothing (the caller passes the workspace), and every row view and every inlined array argument
would otherwise cost an atomic incref/decref pair, which measured 35–45 % of EFOGM's time per
sample. The arithmetic is unchanged (bit-identical results).
"""

from __future__ import annotations

import math

from numba import njit

from ._kernels import (L0, MU, WEIGHT1, WS_KKT, WS_RHS, actuation, cable_trig, friction_deadband, jacobian,
                       momentum_and_rate, stiffness)

IFS, EIFS, EFOGM = 0, 1, 2
OK, TIME_NOT_INCREASING, SINGULAR = 0, 1, 2
#: settings: kind, Kp 1/s, f_c Hz, friction (0/1), δ, ρ, closed form applies (0/1; diagonal
#: Se, estimators._projection_closed), Se (36, row-major), Se·Wse (6), Wse (6), EFOGM friction:
#: sliding-trend cut-off Hz (0: q̇ itself), deadband m/s | closed form: free components (3, ascending,
#: padded with 0), their count, 1/s_k of the weighted diagonal entries (6; 0 where free)
KIND, GAIN, CUTOFF, FRICTION, DELTA, RHO, CLOSED, SE, SW, WSE = 0, 1, 2, 3, 4, 5, 6, 7, 43, 49
FRICTION_CUTOFF, DEADBAND, FREE, NFREE, SINV = 55, 56, 57, 60, 61
SETTINGS_SIZE = 67
_EPS = 1e-10  # as estimators._projection_closed._EPS
#: state: started, t_prev s, q_prev (3), q̇ (3), q̇ filter's last two (exponent, e^exponent) | EFOGM:
#: p_prev (3), u_prev (3), r (3), q̇ trend (3), the last two (exponent, e^exponent) of the residual and of the trend
STARTED, T_PREV, Q_PREV, QD, DECAY_QD, P_PREV, U_PREV, R, QS, DECAY_R, DECAY_QS = 0, 1, 2, 5, 8, 12, 15, 18, 21, 24, 28
VELOCITY_STATE_SIZE, STATE_SIZE = 12, 32
ROW_FLOOR = 1e-13  # as estimators.projection.ROW_FLOOR
WS_SIZE = 112  # as estimators._kernels.WS_SIZE


@njit(cache=True, error_model="numpy", inline="always")
def _decay(state, slot, x):
    """e^x, reusing the value of one of the last two distinct exponents (state[slot:slot + 4] =
    newest x, e^x, older x, e^x); the value is e^x either way. A steady rate gives Δt = t_k − t_{k−1}
    alternating between neighbouring floats (t = k/120: two values in 99.97 % of the samples)."""
    if x == state[slot] and state[slot + 1] != 0.0:
        return state[slot + 1]
    if x == state[slot + 2] and state[slot + 3] != 0.0:
        return state[slot + 3]
    a = math.exp(x)
    state[slot + 2], state[slot + 3] = state[slot], state[slot + 1]
    state[slot], state[slot + 1] = x, a
    return a


@njit(cache=True, error_model="numpy", inline="always")
def velocity_step(state, t, q, cutoff_hz):
    """Causal q̇ (estimators.velocity) into state[QD:QD + 3]: v = Δq/Δt (γ wrapped to
    (−π, π]), q̇_k = a q̇_{k−1} + (1 − a) v, a = e^{−2π f_c Δt}; q̇_0 = 0. State unchanged on error."""
    if state[STARTED] != 0.0:
        dt = t - state[T_PREV]
        if not dt > 0:
            return TIME_NOT_INCREASING
        a = _decay(state, DECAY_QD, -2 * math.pi * cutoff_hz * dt)
        for i in range(3):
            d = q[i] - state[Q_PREV + i]
            if i == 1:  # (d + π) mod 2π − π; x mod 2π = x exactly for 0 ≤ x < 2π
                x = d + math.pi
                d = (x if 0.0 <= x < 2 * math.pi else x % (2 * math.pi)) - math.pi
            state[QD + i] = a * state[QD + i] + (1 - a) * (d / dt)
    state[STARTED], state[T_PREV] = 1.0, t
    for i in range(3):
        state[Q_PREV + i] = q[i]
    return OK


@njit(cache=True, error_model="numpy", _nrt=False)
def velocity_series(time, q, cutoff_hz, state, out):
    """velocity_step over rows; → (code, index of the failing row or −1)."""
    for n in range(time.size):
        code = velocity_step(state, time[n], q[n], cutoff_hz)
        if code != OK:
            return code, n
        for i in range(3):
            out[n, i] = state[QD + i]
    return OK, -1


@njit(cache=True, error_model="numpy", inline="always")
def static_tau(par, q, f, trig):
    """Eq 33 (sign per discrepancy 2): τ̂e = K(q) − D(q) F; → (τ̂e, D row-major)."""
    k = stiffness(par, q[0], q[2], trig)
    d = actuation(par, q[0], q[2], trig)
    return (k[0] - (d[0] * f[0] + d[1] * f[1] + d[2] * f[2]), k[1] - (d[3] * f[0] + d[4] * f[1] + d[5] * f[2]),
            k[2] - (d[6] * f[0] + d[7] * f[1] + d[8] * f[2])), d


@njit(cache=True, error_model="numpy", inline="always")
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
        # sliding from the slow trend of q̇: q̇s_k = b q̇s_{k−1} + (1 − b) q̇_k, b = e^{−2π f_s Δt}
        if cfg[FRICTION_CUTOFF] > 0.0 and started:
            b = _decay(state, DECAY_QS, -2 * math.pi * cfg[FRICTION_CUTOFF] * (t - t_prev))
            for i in range(3):
                state[QS + i] = b * state[QS + i] + (1 - b) * qd[i]
        else:
            for i in range(3):
                state[QS + i] = qd[i]
        f_tot = (f[0] + par[WEIGHT1], f[1] + par[WEIGHT1 + 1], f[2] + par[WEIGHT1 + 2])
        qf = friction_deadband(par, q[0], (state[QS], state[QS + 1], state[QS + 2]), f_tot, dmat, cfg[DEADBAND])
        u0, u1, u2 = u0 - qf[0], u1 - qf[1], u2 - qf[2]
    u = (u0, u1, u2)
    if started:
        dt = t - t_prev
        a = _decay(state, DECAY_R, -cfg[GAIN] * dt)
        for i in range(3):
            state[R + i] = a * state[R + i] + (1 - a) * ((p[i] - state[P_PREV + i]) / dt
                                                         - 0.5 * (u[i] + state[U_PREV + i]))
    for i in range(3):
        state[P_PREV + i], state[U_PREV + i] = p[i], u[i]
        out[i] = state[R + i]
    return OK


@njit(cache=True, error_model="numpy", _nrt=False)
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


@njit(cache=True, error_model="numpy", _nrt=False)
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


@njit(cache=True, error_model="numpy", inline="always")
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, error_model="numpy", inline="always")
def _cross(a, b):
    return a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]


@njit(cache=True, error_model="numpy", inline="always")
def _scaled_row(jac, i, norm, tau_i, w):
    """Row i of J_epᵀ over its norm and r_i = τ̂e_i/norm − (row · Wse), summed in k order."""
    row = (jac[i] / norm, jac[3 + i] / norm, jac[6 + i] / norm, jac[9 + i] / norm, jac[12 + i] / norm,
           jac[15 + i] / norm)
    r = tau_i / norm
    for k in range(6):
        r -= row[k] * w[k]
    return row, r


@njit(cache=True, error_model="numpy", inline="always")
def project_closed(cfg, jac, m, tau, out):
    """Eq 31 in closed form for a diagonal Se (:mod:`estimators._projection_closed`, one sample):
    |free| = m: J_U x_U = r by Cramer's rule; |free| = 2, m = 3: x_P = S_P⁻¹ a (uᵀr)/(aᵀS_P⁻¹a),
    u = c₁ × c₂, a = J_Pᵀ u, then x_U from the 2×2 normal equations. False where ill-posed
    (then the KKT route decides). r = τ̂e − J Wse; rows beyond m are zero. Free columns and
    S_P⁻¹ come precomputed in cfg (FREE, NFREE, SINV); no workspace."""
    s0 = s1 = s2 = 0.0
    for k in range(6):
        s0 += jac[3 * k] * jac[3 * k]
        s1 += jac[3 * k + 1] * jac[3 * k + 1]
        s2 += jac[3 * k + 2] * jac[3 * k + 2]
    n0, n1, n2 = math.sqrt(s0), math.sqrt(s1), math.sqrt(s2) if m == 3 else 1.0
    big = max(n0, n1, n2 if m == 3 else 0.0)
    if not (n0 > ROW_FLOOR * big and n1 > ROW_FLOOR * big and n2 > ROW_FLOOR * big):
        return False  # a row the KKT route drops (β ≈ 0)
    w = (cfg[WSE], cfg[WSE + 1], cfg[WSE + 2], cfg[WSE + 3], cfg[WSE + 4], cfg[WSE + 5])
    row0, r0 = _scaled_row(jac, 0, n0, tau[0], w)
    row1, r1 = _scaled_row(jac, 1, n1, tau[1], w)
    if m == 3:
        row2, r2 = _scaled_row(jac, 2, n2, tau[2], w)
    else:
        row2, r2 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 0.0
    r = (r0, r1, r2)
    nf, f0, f1, f2 = int(cfg[NFREE]), int(cfg[FREE]), int(cfg[FREE + 1]), int(cfg[FREE + 2])
    c0 = (row0[f0], row1[f0], row2[f0])
    c1 = (row0[f1], row1[f1], row2[f1]) if nf > 1 else (0.0, 0.0, 0.0)
    c2 = (row0[f2], row1[f2], row2[f2]) if nf > 2 else (0.0, 0.0, 0.0)
    for k in range(6):
        out[k] = w[k]
    if nf == m and m == 3:
        u = _cross(c1, c2)
        det = _dot(c0, u)
        if not abs(det) > _EPS * math.sqrt(_dot(c0, c0)) * math.sqrt(_dot(u, u)):
            return False
        out[f0] += _dot(r, u) / det
        out[f1] += _dot(c0, _cross(r, c2)) / det
        out[f2] += _dot(c0, _cross(c1, r)) / det
        return True
    if nf == m:
        det = c0[0] * c1[1] - c0[1] * c1[0]
        if not abs(det) > _EPS * math.sqrt(_dot(c0, c0)) * math.sqrt(_dot(c1, c1)):
            return False
        out[f0] += (r[0] * c1[1] - r[1] * c1[0]) / det
        out[f1] += (c0[0] * r[1] - c0[1] * r[0]) / det
        return True
    u = _cross(c0, c1)  # ⟂ range(J_U)
    uu, g11, g12, g22 = _dot(u, u), _dot(c0, c0), _dot(c0, c1), _dot(c1, c1)
    denom = smax = 0.0
    for k in range(6):
        sk = cfg[SINV + k]  # 1/s_k for a weighted component, 0 for a free one
        if sk != 0.0:
            a = row0[k] * u[0] + row1[k] * u[1] + row2[k] * u[2]
            denom += sk * a * a
            smax = max(smax, sk)
    if not (uu > _EPS * g11 * g22 and denom > _EPS * uu * smax):
        return False
    ur = _dot(u, r)
    t0, t1, t2 = r  # res = r − J_P x_P
    for k in range(6):
        sk = cfg[SINV + k]
        if sk != 0.0:
            a = row0[k] * u[0] + row1[k] * u[1] + row2[k] * u[2]
            xk = sk * a * (ur / denom)
            out[k] += xk
            t0, t1, t2 = t0 - row0[k] * xk, t1 - row1[k] * xk, t2 - row2[k] * xk
    res = (t0, t1, t2)
    b1, b2 = _dot(c0, res), _dot(c1, res)
    det = g11 * g22 - g12 * g12
    out[f0] += (g22 * b1 - g12 * b2) / det
    out[f1] += (g11 * b2 - g12 * b1) / det
    return True


@njit(cache=True, error_model="numpy", inline="always")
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
    if cfg[CLOSED] != 0.0 and project_closed(cfg, jac, m, tau_out, wrench_out):
        return OK
    return project(cfg, jac, m, tau_out, ws, wrench_out)


@njit(cache=True, error_model="numpy", _nrt=False)
def observer_batch(par, cfg, state, time, q, f, ws, tau_out, wrench_out):
    """observer_sample over the rows of time (N,), q (N, 3), f (N, 3) into tau_out (N, 3), wrench_out
    (N, 6); ws: workspace (:data:`WS_SIZE`); → (code, failing row or −1)."""
    for n in range(time.size):
        code = observer_sample(par, cfg, state, time[n], q[n], f[n], ws, tau_out[n], wrench_out[n])
        if code != OK:
            return code, n
    return OK, -1


@njit(cache=True, error_model="numpy", _nrt=False)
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

