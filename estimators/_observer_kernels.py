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

from ._kernels import MU, WEIGHT1, actuation, friction, jacobian, momentum_and_rate, stiffness

IFS, EIFS, EFOGM = 0, 1, 2
OK, TIME_NOT_INCREASING, SINGULAR = 0, 1, 2
#: settings: kind, Kp 1/s, f_c Hz, friction (0/1), δ, ρ, Se (36, row-major), Se·Wse (6)
KIND, GAIN, CUTOFF, FRICTION, DELTA, RHO, SE, SW = 0, 1, 2, 3, 4, 5, 6, 42
SETTINGS_SIZE = 48
#: state: started, t_prev s, q_prev (3), q̇ (3) | EFOGM: p_prev (3), u_prev (3), r (3)
STARTED, T_PREV, Q_PREV, QD, P_PREV, U_PREV, R = 0, 1, 2, 5, 8, 11, 14
VELOCITY_STATE_SIZE, STATE_SIZE = 8, 17
ROW_FLOOR = 1e-13  # as estimators.projection.ROW_FLOOR


@njit(cache=True)
def velocity_step(state, t, q, cutoff_hz, qd_out):
    """Causal q̇ (estimators.velocity): v = Δq/Δt (γ wrapped to (−π, π]),
    q̇_k = a q̇_{k−1} + (1 − a) v, a = e^{−2π f_c Δt}; q̇_0 = 0. State unchanged on error."""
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
        qd_out[i] = state[QD + i]
    return OK


@njit(cache=True)
def velocity_series(time, q, cutoff_hz, state, out):
    """velocity_step over rows; → (code, index of the failing row or −1)."""
    for n in range(time.size):
        code = velocity_step(state, time[n], q[n], cutoff_hz, out[n])
        if code != OK:
            return code, n
    return OK, -1


@njit(cache=True)
def static_tau(par, q, f, dmat, out):
    """Eq 33 (sign per discrepancy 2): τ̂e = K(q) − D(q) F; dmat (3, 3) receives D(q)."""
    stiffness(par, q[0], q[1], q[2], out)
    actuation(par, q[0], q[1], q[2], dmat)
    for i in range(3):
        out[i] -= dmat[i, 0] * f[0] + dmat[i, 1] * f[1] + dmat[i, 2] * f[2]


@njit(cache=True)
def efogm_step(par, cfg, state, t, q, f, out):
    """r_k = a r_{k−1} + (1 − a)[(p_k − p_{k−1})/Δt − (u_k + u_{k−1})/2], a = e^{−Kp Δt},
    p = M q̇ (eq 34), u = Cᵀq̇ − K − Q_f + D F (discrepancy 5); r_0 = 0. out (3,) = r."""
    started = state[STARTED] != 0.0
    t_prev = state[T_PREV]
    qd, p, u, dmat = np.empty(3), np.empty(3), np.empty(3), np.empty((3, 3))
    code = velocity_step(state, t, q, cfg[CUTOFF], qd)
    if code != OK:
        return code
    momentum_and_rate(par, q, qd, p, u)
    tau_s = np.empty(3)
    static_tau(par, q, f, dmat, tau_s)
    for i in range(3):
        u[i] -= tau_s[i]
    if cfg[FRICTION] != 0.0 and par[MU] != 0.0:
        f_tot, qf = np.empty(3), np.empty(3)
        for j in range(3):
            f_tot[j] = f[j] + par[WEIGHT1 + j]
        friction(par, q[0], qd, f_tot, dmat, qf)
        for i in range(3):
            u[i] -= qf[i]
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


@njit(cache=True)
def _solve(a, b):
    """a x = b by Gaussian elimination with partial pivoting (a, b overwritten); ok flag."""
    n = b.size
    for k in range(n):
        piv = k
        for i in range(k + 1, n):
            if abs(a[i, k]) > abs(a[piv, k]):
                piv = i
        if a[piv, k] == 0.0:
            return False
        if piv != k:
            for j in range(n):
                a[k, j], a[piv, j] = a[piv, j], a[k, j]
            b[k], b[piv] = b[piv], b[k]
        for i in range(k + 1, n):
            lik = a[i, k] / a[k, k]
            if lik != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= lik * a[k, j]
                b[i] -= lik * b[k]
    for k in range(n - 1, -1, -1):
        acc = b[k]
        for j in range(k + 1, n):
            acc -= a[k, j] * b[j]
        b[k] = acc / a[k, k]
    return True


@njit(cache=True)
def project(cfg, jac, m, tau, out):
    """Eq 31 by its KKT system (estimators.projection): min ½(F − Wse)ᵀSe(F − Wse) s.t.
    J F = τ̂e, J = first m columns of J_ep transposed, rows scaled by their norms (a row
    below ROW_FLOOR × the largest is dropped); unregularised first, then with δ, ρ."""
    scale = np.empty(m)
    for i in range(m):
        acc = 0.0
        for k in range(6):
            acc += jac[k, i] * jac[k, i]
        scale[i] = math.sqrt(acc)
    big = scale.max()
    for i in range(m):
        scale[i] = 1.0 / scale[i] if scale[i] > ROW_FLOOR * big else 0.0
    n = 6 + m
    for attempt in range(2):
        d, r = (0.0, 0.0) if attempt == 0 else (cfg[DELTA], cfg[RHO])
        kkt, x = np.zeros((n, n)), np.empty(n)
        for i in range(6):
            for j in range(6):
                kkt[i, j] = cfg[SE + 6 * i + j]
            kkt[i, i] += d
            x[i] = cfg[SW + i]
        for i in range(m):
            for k in range(6):
                kkt[6 + i, k] = kkt[k, 6 + i] = jac[k, i] * scale[i]
            kkt[6 + i, 6 + i] = -r
            x[6 + i] = tau[i] * scale[i]
        if _solve(kkt, x) and np.all(np.isfinite(x)) and (attempt == 1 or np.abs(x).max() < 1e12):
            out[:] = x[:6]
            return OK
    return SINGULAR


@njit(cache=True)
def observer_sample(par, cfg, state, t, q, f, tau_out, wrench_out):
    """One update: τ̂e into tau_out (3,), F̂e into wrench_out (6,); → status code."""
    kind = int(cfg[KIND])
    if kind == EFOGM:
        code = efogm_step(par, cfg, state, t, q, f, tau_out)
        if code != OK:
            return code
    else:
        static_tau(par, q, f, np.empty((3, 3)), tau_out)
    jac = np.empty((6, 3))
    jacobian(q[0], q[1], q[2], jac)
    return project(cfg, jac, 2 if kind == IFS else 3, tau_out, wrench_out)  # IFS: Fx, Fy only


@njit(cache=True)
def observer_batch(par, cfg, state, time, q, f, tau_out, wrench_out):
    """observer_sample over the rows of time (N,), q (N, 3), f (N, 3); → (code, failing row or −1)."""
    for n in range(time.size):
        code = observer_sample(par, cfg, state, time[n], q[n], f[n], tau_out[n], wrench_out[n])
        if code != OK:
            return code, n
    return OK, -1
