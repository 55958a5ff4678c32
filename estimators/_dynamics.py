"""Forward dynamics of eq 29 and its time integration, regular down to β → 0.

M q̈ = D F_tot + J_epᵀ Fe − C q̇ − K − Q_f, with C q̇ = Ṁ q̇ − Cᵀ q̇ (Ṁ = C + Cᵀ) and
Cᵀ q̇ = ½ q̇ᵀ ∂M/∂q q̇. The γ-row and -column of M vanish like β (M_γγ ~ β²), so the system
is solved in the scaled form (S M S) z = S rhs, S = diag(1, 1/β, 1), z = (β̈, β γ̈, L̈c), whose
matrix stays well conditioned as β → 0. At β = 0 exactly γ is no coordinate: γ̈ = 0 is
returned (β̈ and L̈c are exact; motion through the straight pose within a plane is regular,
with β changing sign).

One compiled kernel (:func:`forward_one`) serves a single state, batches (a compiled loop)
and both integrators: scipy's ``solve_ivp`` calling it as right-hand side, and a compiled
fixed-step classical Runge–Kutta (RK4) loop whose cost is set by the step alone. The RK4 loop
(:func:`_rk4_into`) and the right-hand side it calls allocate nothing and are compiled without
numba's reference counting (``_nrt=False``): the incref/decref pairs of the array arguments
(``par``, ``ws``, the forcing) at every call were ~25 % of a step. Same arithmetic, same numbers.
Within one RK4 run the cos/sin of γ − φ_j are memoised on their argument in the workspace
(:func:`estimators._kernels.cable_trig_memo`, reset at the start of every run): near γ = 0
the argument stays the same float while γ changes below its rounding.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from ._kernels import (DAMP, L0, MU, W1, WS_SIZE, body_inline, cable_trig, cable_trig_memo, coefficients, drive_mass,
                       friction as friction_one, modulus_piece, stiffness, trig_memo_reset, wrench_force)

__all__ = ["friction", "forward_one", "forward_batch", "forward", "integrate", "integrate_rk4"]

_BETA_EFF = 1e-100
REFINE = 256  # substeps of an RK4 step that crosses a break of the modulus law


def friction(model, q, qd, f_tot, dmat):
    """Q_f (..., 3) = Σ_j F_tot,j (e^{μη} − 1) tanh(ΔL̇_j / v_s) D_j, η = |β| (1 − 1/(2n)) (numpy)."""
    eta = np.abs(np.asarray(q)[..., 0]) * (1 - 0.5 / model.params.n_sections)
    f = np.asarray(f_tot) * np.expm1(model.friction_coefficient * eta)[..., None]
    slide = np.einsum("...ij,...i->...j", dmat, qd)  # ΔL̇_j = D_jᵀ q̇
    return np.einsum("...ij,...j->...i", dmat, f * np.tanh(slide / model.friction_velocity))


@njit(cache=True, error_model="numpy")
def forward_one(par, q, qd, f_tot, wrench, has_wrench, ws, out):
    """q̈ (3,) into out for one state: q, qd (3,), f_tot (3,) N, wrench (6,) used if has_wrench;
    ws: workspace (:data:`estimators._kernels.WS_SIZE`)."""
    out[0], out[1], out[2] = accel(par, q[0], q[1], q[2], qd[0], qd[1], qd[2], f_tot, wrench, has_wrench, ws)


@njit(cache=True, error_model="numpy", inline="always")
def _body_coriolis(dmb, dml, bd, gd, ld):
    """Ṁ q̇ − Cᵀ q̇ of the body part (3-tuple) from its entries dmb = ∂βM, dml = ∂LcM (bb, gg,
    LL, bg, bL, gL): row i of Ṁ q̇ = Σ_j (∂βM_ij β̇ + ∂LcM_ij L̇c) q̇_j and Cᵀ q̇ = ½ q̇ᵀ ∂M/∂q_k q̇
    (k = β, Lc), summed from +0.0 over j (and i, j row by row) in index order, the terms of the
    body's structural zeros left out (∂M_βγ = ∂M_γL = 0, ∂_Lc M_LL = 0: for a finite state each
    is ±0, which leaves a sum begun at +0.0 as it is)."""
    h0 = 0.0 + bd * dmb[0] * bd + bd * dmb[4] * ld + gd * dmb[1] * gd + ld * dmb[4] * bd + ld * dmb[2] * ld
    h2 = 0.0 + bd * dml[0] * bd + bd * dml[4] * ld + gd * dml[1] * gd + ld * dml[4] * bd
    c0 = 0.0 + (dmb[0] * bd + dml[0] * ld) * bd + (dmb[4] * bd + dml[4] * ld) * ld - 0.5 * h0
    c1 = 0.0 + (dmb[1] * bd + dml[1] * ld) * gd
    c2 = 0.0 + (dmb[4] * bd + dml[4] * ld) * bd + (dmb[2] * bd) * ld - 0.5 * h2
    return c0, c1, c2


@njit(cache=True, error_model="numpy", _nrt=False)
def accel(par, b, g, lc, bd, gd, ld, f_tot, wrench, has_wrench, ws):
    """q̈ (3-tuple) at q = (b, g, lc), q̇ = (bd, gd, ld); f_tot (3,) N, wrench (6,) used if
    has_wrench; ws: workspace (:data:`estimators._kernels.WS_SIZE`). No allocation."""
    return accel_trig(par, b, cable_trig(g), lc, bd, gd, ld, f_tot, wrench, has_wrench, ws)


@njit(cache=True, error_model="numpy", _nrt=False)
def accel_trig(par, b, trig, lc, bd, gd, ld, f_tot, wrench, has_wrench, ws):
    """:func:`accel` with trig = :func:`estimators._kernels.cable_trig` of γ given."""
    tiny = abs(b) < _BETA_EFF
    be = _BETA_EFF if tiny else b
    mb, dmb, dml = body_inline(par, be, lc, ws)  # first: its Horner chains overlap the library calls below
    a, p, e, h, ab, pb, _, _, pl = coefficients(par, be, lc)
    # D[i, j] = dmat[3 i + j]: column j is D_j = ∂ΔL_j/∂q (as actuation())
    dmat = (a * trig[0] + p, a * trig[1] + p, a * trig[2] + p, e * trig[3], e * trig[4], e * trig[5], h, h, h)
    qf = friction_one(par, be, (bd, gd, ld), f_tot, dmat) if par[MU] != 0.0 else (0.0, 0.0, 0.0)  # Q_f
    fe = wrench_force(be, trig, lc, wrench) if has_wrench else (0.0, 0.0, 0.0)  # J_epᵀ Fe
    kq = stiffness(par, be, lc, trig)
    c0, c1, c2 = _body_coriolis(dmb, dml, bd, gd, ld)
    md = drive_mass(par, trig, a, p, e, h)
    for j in range(3):
        wj = par[W1 + j]
        if wj != 0.0:  # w_j q̇ᵀ(∂D_j/∂q)q̇ D_j: the drive's Coriolis term (Routing.velocity_terms)
            ca, sa = trig[j], trig[3 + j]
            acc = wj * ((ab * ca + pb) * bd * bd - 2 * a * sa * bd * gd + e * ca * gd * gd + 2 * pl * bd * ld)
            c0, c1, c2 = c0 + acc * dmat[j], c1 + acc * dmat[3 + j], c2 + acc * dmat[6 + j]
    # eq 29: D F_tot − C q̇ − K
    r0 = dmat[0] * f_tot[0] + dmat[1] * f_tot[1] + dmat[2] * f_tot[2] - c0 - kq[0]
    r1 = dmat[3] * f_tot[0] + dmat[4] * f_tot[1] + dmat[5] * f_tot[2] - c1 - kq[1]
    r2 = dmat[6] * f_tot[0] + dmat[7] * f_tot[1] + dmat[8] * f_tot[2] - c2 - kq[2]
    if has_wrench:  # + J_epᵀ Fe
        r0, r1, r2 = r0 + fe[0], r1 + fe[1], r2 + fe[2]
    if par[DAMP] != 0.0:  # − ∂R/∂q̇, R = ½ c_β (β̇² + β² γ̇²): bending-rate dissipation (docs/model.md)
        r0 -= par[DAMP] * bd
        r1 -= par[DAMP] * be * be * gd
    if par[MU] != 0.0:  # − Q_f
        r0, r1, r2 = r0 - qf[0], r1 - qf[1], r2 - qf[2]
    s = 1.0 / be  # (S M S) z = S rhs, Cramer's rule
    m = (mb[0] + md[0], mb[1] + md[1], mb[2] + md[2], mb[3] + md[3], mb[4] + md[4], mb[5] + md[5])
    a00, a01, a02 = m[0], m[3] * s, m[4]
    a10, a11, a12 = m[3] * s, m[1] * s * s, m[5] * s
    a20, a21, a22 = m[4], m[5] * s, m[2]
    r1 = r1 * s
    c0 = a11 * a22 - a12 * a21
    c1 = a12 * a20 - a10 * a22
    c2 = a10 * a21 - a11 * a20
    det = a00 * c0 + a01 * c1 + a02 * c2
    z0 = (r0 * c0 + a01 * (r2 * a12 - r1 * a22) + a02 * (r1 * a21 - r2 * a11)) / det
    z1 = (a00 * (r1 * a22 - r2 * a12) + r0 * c1 + a02 * (r2 * a10 - r1 * a20)) / det
    z2 = (a00 * (r2 * a11 - r1 * a21) + a01 * (r1 * a20 - r2 * a10) + r0 * c2) / det
    return z0, 0.0 if tiny else z1 * s, z2


@njit(cache=True, error_model="numpy")
def forward_batch(par, q, qd, f_tot, wrench, has_wrench):
    """q̈ (N, 3) for N states (rows of q, qd, f_tot (N, 3) and wrench (N, 6))."""
    out = np.empty(q.shape)
    ws = np.empty(WS_SIZE)
    for n in range(q.shape[0]):
        forward_one(par, q[n], qd[n], f_tot[n], wrench[n], has_wrench, ws, out[n])
    return out


@njit(cache=True, error_model="numpy", _nrt=False)
def _state_rate(par, y, f_tot, wrench, has_wrench, ws):
    """ẏ (6-tuple) of y = [β, γ, Lc − L0, β̇, γ̇, L̇c] (indexable, 6); the trig memo of ws
    (:func:`estimators._kernels.cable_trig_memo`) reset by the caller."""
    qdd = accel_trig(par, y[0], cable_trig_memo(y[1], ws), y[2] + par[L0], y[3], y[4], y[5], f_tot, wrench, has_wrench,
                     ws)
    return y[3], y[4], y[5], qdd[0], qdd[1], qdd[2]


@njit(cache=True, error_model="numpy")
def _rate(par, y, f_tot, wrench, has_wrench):
    ws = np.empty(WS_SIZE)
    trig_memo_reset(ws)
    return np.array(_state_rate(par, y, f_tot, wrench, has_wrench, ws))


@njit(cache=True, error_model="numpy", _nrt=False)
def _axpy(y, c, k):
    """y + c k for 6-tuples."""
    return y[0] + c * k[0], y[1] + c * k[1], y[2] + c * k[2], y[3] + c * k[3], y[4] + c * k[4], y[5] + c * k[5]


@njit(cache=True, error_model="numpy", _nrt=False)
def _rk4_step(par, y, h, f0, fm, f1, w0, wm, w1, has_wrench, ws):
    """One classical RK4 step of y (6-tuple) → the new 6-tuple; forcing at start, midpoint, end."""
    k0 = _state_rate(par, y, f0, w0, has_wrench, ws)
    k1 = _state_rate(par, _axpy(y, 0.5 * h, k0), fm, wm, has_wrench, ws)
    k2 = _state_rate(par, _axpy(y, 0.5 * h, k1), fm, wm, has_wrench, ws)
    k3 = _state_rate(par, _axpy(y, h, k2), f1, w1, has_wrench, ws)
    c = h / 6.0
    return (_combine(y[0], c, k0[0], k1[0], k2[0], k3[0]), _combine(y[1], c, k0[1], k1[1], k2[1], k3[1]),
            _combine(y[2], c, k0[2], k1[2], k2[2], k3[2]), _combine(y[3], c, k0[3], k1[3], k2[3], k3[3]),
            _combine(y[4], c, k0[4], k1[4], k2[4], k3[4]), _combine(y[5], c, k0[5], k1[5], k2[5], k3[5]))


@njit(cache=True, error_model="numpy", _nrt=False)
def _combine(y, c, k0, k1, k2, k3):
    """y + h/6 (k0 + 2 k1 + 2 k2 + k3), c = h/6."""
    return y + c * (k0 + 2.0 * k1 + 2.0 * k2 + k3)


@njit(cache=True, error_model="numpy", _nrt=False)
def _rows3(x, i):
    """Rows i, i + 1, i + 2 of x (S, 3) as tuples (no array views)."""
    return (x[i, 0], x[i, 1], x[i, 2]), (x[i + 1, 0], x[i + 1, 1], x[i + 1, 2]), (x[i + 2, 0], x[i + 2, 1], x[i + 2, 2])


@njit(cache=True, error_model="numpy", _nrt=False)
def _rows6(x, i):
    """Rows i, i + 1, i + 2 of x (S, 6) as tuples."""
    return _row6(x, i), _row6(x, i + 1), _row6(x, i + 2)


@njit(cache=True, error_model="numpy", _nrt=False)
def _row6(x, i):
    return x[i, 0], x[i, 1], x[i, 2], x[i, 3], x[i, 4], x[i, 5]


@njit(cache=True, error_model="numpy", _nrt=False)
def _quadratic(x0, xm, x1, tau):
    """The quadratic through x0 (τ = 0), xm (τ = ½), x1 (τ = 1) at τ (scalars)."""
    return x0 + tau * (-3 * x0 + 4 * xm - x1) + tau * tau * (2 * x0 - 4 * xm + 2 * x1)


@njit(cache=True, error_model="numpy", _nrt=False)
def _quadratic3(x, tau):
    return _quadratic(x[0][0], x[1][0], x[2][0], tau), _quadratic(x[0][1], x[1][1], x[2][1], tau), \
        _quadratic(x[0][2], x[1][2], x[2][2], tau)


@njit(cache=True, error_model="numpy", _nrt=False)
def _quadratic6(x, tau):
    return _quadratic(x[0][0], x[1][0], x[2][0], tau), _quadratic(x[0][1], x[1][1], x[2][1], tau), \
        _quadratic(x[0][2], x[1][2], x[2][2], tau), _quadratic(x[0][3], x[1][3], x[2][3], tau), \
        _quadratic(x[0][4], x[1][4], x[2][4], tau), _quadratic(x[0][5], x[1][5], x[2][5], tau)


@njit(cache=True, error_model="numpy")
def _rk4(par, y0, t_eval, substeps, f_stage, w_stage, has_wrench, refine):
    """Classical RK4 over each t_eval interval in ``substeps`` equal steps; forcing at the
    stage times (start, mid) of every step, in order, then t_eval[-1]. A step whose |β|
    ends in another piece of the modulus law (E(β) jumps there) is redone in ``refine``
    substeps, the forcing interpolated quadratically within it. → (y (N, 6), nfev)."""
    out = np.empty((t_eval.size, 6))
    nfev = _rk4_into(par, y0, t_eval, substeps, f_stage, w_stage, has_wrench, refine, np.empty(WS_SIZE), out)
    return out, nfev


@njit(cache=True, error_model="numpy", _nrt=False)
def _rk4_into(par, y0, t_eval, substeps, f_stage, w_stage, has_wrench, refine, ws, out):
    """:func:`_rk4` into out (N, 6), workspace ws (WS_SIZE); → nfev. No allocation, no
    reference counting (``_nrt=False``)."""
    y = (y0[0], y0[1], y0[2], y0[3], y0[4], y0[5])
    for i in range(6):
        out[0, i] = y0[i]
    trig_memo_reset(ws)
    idx, nfev = 0, 0
    piece = modulus_piece(par, abs(y[0]))  # of the current y
    for n in range(t_eval.size - 1):
        h = (t_eval[n + 1] - t_eval[n]) / substeps[n]
        for _ in range(substeps[n]):
            fs, wst = _rows3(f_stage, idx), _rows6(w_stage, idx)  # at the step's start, midpoint, end
            ys = _rk4_step(par, y, h, fs[0], fs[1], fs[2], wst[0], wst[1], wst[2], has_wrench, ws)
            nfev += 4
            end = modulus_piece(par, abs(ys[0]))
            if end != piece:
                hf = h / refine
                for r in range(refine):
                    tau0, taum, tau1 = r / refine, (r + 0.5) / refine, (r + 1.0) / refine
                    y = _rk4_step(par, y, hf, _quadratic3(fs, tau0), _quadratic3(fs, taum), _quadratic3(fs, tau1),
                                  _quadratic6(wst, tau0), _quadratic6(wst, taum), _quadratic6(wst, tau1), has_wrench,
                                  ws)
                nfev += 4 * refine
                end = modulus_piece(par, abs(y[0]))
            else:
                y = ys
            piece = end
            idx += 2
        for i in range(6):
            out[n + 1, i] = y[i]
    return nfev


def forward(par, q, qd, f_tot, wrench):
    """q̈ (..., 3) for states q, qd (..., 3), f_tot (..., 3) N, wrench None or (..., 6) (broadcast)."""
    q = np.asarray(q, dtype=float)
    shape = np.broadcast_shapes(q.shape, np.shape(qd), np.shape(f_tot),
                                q.shape if wrench is None else np.shape(wrench)[:-1] + (3,))
    w = np.zeros(6) if wrench is None else np.asarray(wrench, dtype=float)

    def rows(x, last):
        return np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), shape[:-1] + (last,)).reshape(-1, last))

    qdd = forward_batch(par, rows(q, 3), rows(qd, 3), rows(f_tot, 3), rows(w, 6), wrench is not None)
    return qdd.reshape(shape)


def _initial_state(q0, qd0, l0):
    y0 = np.concatenate([q0, qd0]).astype(float)
    y0[2] -= l0
    return y0


def _start(q0, qd0, l0, start_state):
    """The integrator's initial y (6,): from q0, qd0, or a given state (checked)."""
    if start_state is None:
        return _initial_state(q0, qd0, l0)
    y = np.asarray(start_state, dtype=float)
    if y.shape != (6,) or not np.all(np.isfinite(y)):
        raise ValueError(f"start_state must be a finite (6,) state [β, γ, Lc − L0, β̇, γ̇, L̇c], got {y!r}")
    return y.copy()


def _split_state(y, l0):
    y = y.copy()
    y[:, 2] += l0
    return y[:, :3], y[:, 3:]


def integrate(model, t_eval, q0, qd0, f_of, w_of, *, rtol, atol, method, start_state=None):
    """solve_ivp on y = [β, γ, Lc − L0, β̇, γ̇, L̇c] (Lc shifted so rtol acts on its variation),
    the compiled kernel as right-hand side. f_of(t) → (3,) N, w_of None or w_of(t) → (6,).
    start_state: y (6,) to start from instead of q0, qd0. Returns (t, q, qd, nfev, y at t[-1])."""
    par, l0 = model.record.packed, model.params.length
    no_wrench = np.zeros(6)

    def rhs(t, y):
        w = no_wrench if w_of is None else np.asarray(w_of(t), dtype=float)
        return _rate(par, y, model.total_tensions(f_of(t)), w, w_of is not None)

    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), _start(q0, qd0, l0, start_state), method=method,
                    t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"simulate: solve_ivp failed: {sol.message}")
    q, qd = _split_state(sol.y.T, l0)
    return sol.t, q, qd, int(sol.nfev), sol.y[:, -1].copy()


def integrate_rk4(model, t_eval, q0, qd0, f_stage_of, w_stage_of, *, step, start_state=None):
    """Fixed-step RK4: every t_eval interval split into ⌈Δt/step⌉ equal steps (a step across
    a jump of E(β) redone in REFINE substeps).

    f_stage_of(times (S,)) → (S, 3) actuator tensions N and w_stage_of (None or the same
    → (S, 6)) give the forcing at all stage times at once. ``start_state``: the integrator's
    state y (6,) = [β, γ, Lc − L0, β̇, γ̇, L̇c] to start from instead of q0, qd0 (an earlier
    run's last one: continuing exactly). Returns (t, q, qd, nfev, y at t_eval[-1]).
    The intervals are integrated in runs of about STAGE_CHUNK stage times, the state carried
    over exactly (an interval's forcing depends on that interval alone), so memory does not
    grow with the span integrated.
    """
    l0 = model.params.length
    substeps = np.maximum(1, np.ceil(np.diff(t_eval) / step - 1e-9)).astype(np.int64)
    y = np.empty((t_eval.size, 6))
    y[0] = _start(q0, qd0, l0, start_state)
    stages = np.cumsum(2 * substeps)  # stage times up to the end of each interval
    nfev, start = 0, 0
    while start < substeps.size:  # the intervals [start, stop) of t_eval
        done = stages[start - 1] if start else 0
        stop = max(start + 1, int(np.searchsorted(stages, done + STAGE_CHUNK, "right")))
        nfev += _rk4_run(model, y, t_eval, substeps, start, stop, f_stage_of, w_stage_of)
        start = stop
    if not np.all(np.isfinite(y)):
        raise RuntimeError(f"simulate: RK4 diverged with step {step!r} s (reduce step)")
    end = y[-1].copy()
    y[:, 2] += l0  # q, qd as views of y (as _split_state, without a copy of the whole run)
    return t_eval.copy(), y[:, :3], y[:, 3:], int(nfev), end


STAGE_CHUNK = 1 << 16  # stage times per run of intervals: forcing buffers 2**16 x 9 float64 = 4.7 MB


@njit(cache=True, error_model="numpy")
def _stage_times(t_eval, substeps, start, stop):
    """The stage times of the intervals [start, stop) of t_eval, then t_eval[stop]: (S,) with
    t_k + (j / 2m) (t_{k+1} − t_k), j < 2m, m = substeps[k] (the starts and midpoints of its steps)."""
    m2 = 2 * substeps[start:stop]
    out = np.empty(int(m2.sum()) + 1)
    i = 0
    for k in range(start, stop):
        m, t0, dt = m2[k - start], t_eval[k], t_eval[k + 1] - t_eval[k]
        for j in range(m):
            out[i] = t0 + (j / m) * dt
            i += 1
    out[i] = t_eval[stop]
    return out


def _rk4_run(model, y, t_eval, substeps, start, stop, f_stage_of, w_stage_of) -> int:
    """RK4 over the intervals [start, stop) of t_eval from the state y[start] (6,); fills
    y[start + 1 : stop + 1] in place. Returns the number of right-hand-side evaluations."""
    times = _stage_times(t_eval, substeps, start, stop)
    f_stage = np.ascontiguousarray(model.total_tensions(f_stage_of(times)), dtype=float)
    w_stage = np.zeros((times.size, 6)) if w_stage_of is None else \
        np.ascontiguousarray(w_stage_of(times), dtype=float)
    if f_stage.shape != (times.size, 3) or w_stage.shape != (times.size, 6):
        raise ValueError(f"simulate: forcing at {times.size} stage times must have shapes "
                         f"({times.size}, 3) and ({times.size}, 6), got {f_stage.shape}, {w_stage.shape}")
    out, nfev = _rk4(model.record.packed, y[start], t_eval[start:stop + 1], substeps[start:stop], f_stage, w_stage,
                     w_stage_of is not None, REFINE)
    y[start + 1:stop + 1] = out[1:]
    return nfev
