"""Forward dynamics of eq 29 and its time integration, regular down to β → 0.

M q̈ = D F_tot + J_epᵀ Fe − C q̇ − K − Q_f, with C q̇ = Ṁ q̇ − Cᵀ q̇ (Ṁ = C + Cᵀ) and
Cᵀ q̇ = ½ q̇ᵀ ∂M/∂q q̇. The γ-row and -column of M vanish like β (M_γγ ~ β²), so the system
is solved in the scaled form (S M S) z = S rhs, S = diag(1, 1/β, 1), z = (β̈, β γ̈, L̈c), whose
matrix stays well conditioned as β → 0. At β = 0 exactly γ is no coordinate: γ̈ = 0 is
returned (β̈ and L̈c are exact; motion through the straight pose within a plane is regular,
with β changing sign).

One compiled kernel (:func:`forward_one`) serves a single state, batches (a compiled loop)
and both integrators: scipy's ``solve_ivp`` calling it as right-hand side, and a compiled
fixed-step classical Runge–Kutta (RK4) loop whose cost is set by the step alone.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from ._kernels import (DAMP, L0, MU, W1, WS_SIZE, actuation, body, cable_trig, coefficients, drive, friction as
                       friction_one, jacobian, modulus_piece, stiffness)

__all__ = ["friction", "forward_one", "forward_batch", "forward", "forcing", "stacked", "single", "integrate", "integrate_rk4"]

_BETA_EFF = 1e-100
REFINE = 256  # substeps of an RK4 step that crosses a break of the modulus law
_FULL = ((0, 3, 4), (3, 1, 5), (4, 5, 2))  # (bb, gg, LL, bg, bL, gL) → symmetric 3×3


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
    b, g, lc = q[0], q[1], q[2]
    bd, gd, ld = qd[0], qd[1], qd[2]
    tiny = abs(b) < _BETA_EFF
    be = _BETA_EFF if tiny else b
    mb, dmb, dml = body(par, be, lc, ws)
    trig = cable_trig(g)
    md = drive(par, be, trig, lc)[0]
    cqd = np.zeros(3)
    qb = ql = 0.0  # ½ q̇ᵀ ∂M/∂q_k q̇ (Cᵀ q̇) of the body part, k = β, Lc
    for i in range(3):  # Ṁ q̇ with Ṁ = ∂βM β̇ + ∂LM L̇c of the body part
        for j in range(3):
            e = _FULL[i][j]
            cqd[i] += (dmb[e] * bd + dml[e] * ld) * qd[j]
            qb += qd[i] * dmb[e] * qd[j]
            ql += qd[i] * dml[e] * qd[j]
    cqd[0] -= 0.5 * qb
    cqd[2] -= 0.5 * ql
    a, p, e, h, ab, pb, _, _, pl = coefficients(par, be, lc)
    dmat = actuation(par, be, lc, trig)  # D[i, j] = dmat[3 i + j]: column j is D_j = ∂ΔL_j/∂q
    for j in range(3):
        wj = par[W1 + j]
        if wj != 0.0:  # w_j q̇ᵀ(∂D_j/∂q)q̇ D_j: the drive's Coriolis term (Routing.velocity_terms)
            ca, sa = trig[j], trig[3 + j]
            acc = wj * ((ab * ca + pb) * bd * bd - 2 * a * sa * bd * gd + e * ca * gd * gd + 2 * pl * bd * ld)
            for i in range(3):
                cqd[i] += acc * dmat[3 * i + j]
    kq = stiffness(par, be, lc, trig)
    rhs = np.empty(3)
    for i in range(3):  # eq 29: D F_tot − C q̇ − K
        rhs[i] = dmat[3 * i] * f_tot[0] + dmat[3 * i + 1] * f_tot[1] + dmat[3 * i + 2] * f_tot[2] - cqd[i] - kq[i]
    if has_wrench:  # + J_epᵀ Fe
        jac = jacobian(be, trig, lc)
        for i in range(3):
            acc = 0.0
            for k in range(6):
                acc += wrench[k] * jac[3 * k + i]
            rhs[i] += acc
    if par[DAMP] != 0.0:  # − ∂R/∂q̇, R = ½ c_β (β̇² + β² γ̇²): bending-rate dissipation (docs/model.md)
        rhs[0] -= par[DAMP] * bd
        rhs[1] -= par[DAMP] * be * be * gd
    if par[MU] != 0.0:  # − Q_f
        qf = friction_one(par, be, qd, f_tot, dmat)
        for i in range(3):
            rhs[i] -= qf[i]
    s = 1.0 / be  # (S M S) z = S rhs, Cramer's rule
    m = (mb[0] + md[0], mb[1] + md[1], mb[2] + md[2], mb[3] + md[3], mb[4] + md[4], mb[5] + md[5])
    a00, a01, a02 = m[0], m[3] * s, m[4]
    a10, a11, a12 = m[3] * s, m[1] * s * s, m[5] * s
    a20, a21, a22 = m[4], m[5] * s, m[2]
    r0, r1, r2 = rhs[0], rhs[1] * s, rhs[2]
    c0 = a11 * a22 - a12 * a21
    c1 = a12 * a20 - a10 * a22
    c2 = a10 * a21 - a11 * a20
    det = a00 * c0 + a01 * c1 + a02 * c2
    out[0] = (r0 * c0 + a01 * (r2 * a12 - r1 * a22) + a02 * (r1 * a21 - r2 * a11)) / det
    z1 = (a00 * (r1 * a22 - r2 * a12) + r0 * c1 + a02 * (r2 * a10 - r1 * a20)) / det
    out[1] = 0.0 if tiny else z1 * s
    out[2] = (a00 * (r2 * a11 - r1 * a21) + a01 * (r1 * a20 - r2 * a10) + r0 * c2) / det


@njit(cache=True, error_model="numpy")
def forward_batch(par, q, qd, f_tot, wrench, has_wrench):
    """q̈ (N, 3) for N states (rows of q, qd, f_tot (N, 3) and wrench (N, 6))."""
    out = np.empty(q.shape)
    ws = np.empty(WS_SIZE)
    for n in range(q.shape[0]):
        forward_one(par, q[n], qd[n], f_tot[n], wrench[n], has_wrench, ws, out[n])
    return out


@njit(cache=True, error_model="numpy")
def _state_rate(par, y, f_tot, wrench, has_wrench, ws, out):
    """ẏ of y = [β, γ, Lc − L0, β̇, γ̇, L̇c] into out (6,)."""
    q = np.array([y[0], y[1], y[2] + par[L0]])
    out[:3] = y[3:]
    forward_one(par, q, y[3:], f_tot, wrench, has_wrench, ws, out[3:])


@njit(cache=True, error_model="numpy")
def _rate(par, y, f_tot, wrench, has_wrench):
    out = np.empty(6)
    _state_rate(par, y, f_tot, wrench, has_wrench, np.empty(WS_SIZE), out)
    return out


@njit(cache=True, error_model="numpy")
def _rk4_step(par, y, h, f0, fm, f1, w0, wm, w1, has_wrench, ws, k, yt):
    """One classical RK4 step of y (6,) in place; forcing at start, midpoint, end."""
    _state_rate(par, y, f0, w0, has_wrench, ws, k[0])
    for i in range(6):
        yt[i] = y[i] + 0.5 * h * k[0, i]
    _state_rate(par, yt, fm, wm, has_wrench, ws, k[1])
    for i in range(6):
        yt[i] = y[i] + 0.5 * h * k[1, i]
    _state_rate(par, yt, fm, wm, has_wrench, ws, k[2])
    for i in range(6):
        yt[i] = y[i] + h * k[2, i]
    _state_rate(par, yt, f1, w1, has_wrench, ws, k[3])
    for i in range(6):
        y[i] += (h / 6.0) * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])


@njit(cache=True, error_model="numpy")
def _quadratic_forcing(x0, xm, x1, tau, out):
    """The quadratic through x0 (τ = 0), xm (τ = ½), x1 (τ = 1) at τ."""
    for i in range(x0.size):
        out[i] = x0[i] + tau * (-3 * x0[i] + 4 * xm[i] - x1[i]) + tau * tau * (2 * x0[i] - 4 * xm[i] + 2 * x1[i])


@njit(cache=True, error_model="numpy")
def _rk4(par, y0, t_eval, substeps, f_stage, w_stage, has_wrench, refine):
    """Classical RK4 over each t_eval interval in ``substeps`` equal steps; forcing at the
    stage times (start, mid) of every step, in order, then t_eval[-1]. A step whose |β|
    ends in another piece of the modulus law (E(β) jumps there) is redone in ``refine``
    substeps, the forcing interpolated quadratically within it. → (y (N, 6), nfev)."""
    y = y0.copy()
    out = np.empty((t_eval.size, 6))
    out[0] = y
    k, yt, ys, ws = np.empty((4, 6)), np.empty(6), np.empty(6), np.empty(WS_SIZE)
    fa, fb, fc, wa, wb, wc = np.empty(3), np.empty(3), np.empty(3), np.empty(6), np.empty(6), np.empty(6)
    idx, nfev = 0, 0
    for n in range(t_eval.size - 1):
        h = (t_eval[n + 1] - t_eval[n]) / substeps[n]
        for _ in range(substeps[n]):
            ys[:] = y
            piece = modulus_piece(par, abs(y[0]))
            _rk4_step(par, y, h, f_stage[idx], f_stage[idx + 1], f_stage[idx + 2], w_stage[idx],
                      w_stage[idx + 1], w_stage[idx + 2], has_wrench, ws, k, yt)
            nfev += 4
            if modulus_piece(par, abs(y[0])) != piece:
                y[:] = ys
                hf = h / refine
                for r in range(refine):
                    tau0, taum, tau1 = r / refine, (r + 0.5) / refine, (r + 1.0) / refine
                    _quadratic_forcing(f_stage[idx], f_stage[idx + 1], f_stage[idx + 2], tau0, fa)
                    _quadratic_forcing(f_stage[idx], f_stage[idx + 1], f_stage[idx + 2], taum, fb)
                    _quadratic_forcing(f_stage[idx], f_stage[idx + 1], f_stage[idx + 2], tau1, fc)
                    _quadratic_forcing(w_stage[idx], w_stage[idx + 1], w_stage[idx + 2], tau0, wa)
                    _quadratic_forcing(w_stage[idx], w_stage[idx + 1], w_stage[idx + 2], taum, wb)
                    _quadratic_forcing(w_stage[idx], w_stage[idx + 1], w_stage[idx + 2], tau1, wc)
                    _rk4_step(par, y, hf, fa, fb, fc, wa, wb, wc, has_wrench, ws, k, yt)
                nfev += 4 * refine
            idx += 2
        out[n + 1] = y
    return out, nfev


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


def forcing(value, last, name, vectorized, check):
    """A callable of t (of times (S,) if vectorized) for a constant (validated by check,
    shape (last,)) or callable input (returned as it is); None stays None."""
    if value is None or callable(value):
        return value
    const = check(value)
    if const.shape != (last,):
        raise ValueError(f"{name} must have shape ({last},) or be a callable, got {const.shape}")
    if vectorized:
        return lambda t: np.broadcast_to(const, (np.size(t), last))
    return lambda _t: const


def stacked(f_of, w_of, vectorized):
    """Forcing callables of times (S,) for RK4: per-time callables are called per time."""
    if vectorized:
        return f_of, w_of

    def stack(fn):
        return None if fn is None else (lambda times: np.array([np.asarray(fn(t), dtype=float) for t in times]))
    return stack(f_of), stack(w_of)


def single(f_of, w_of, vectorized):
    """Forcing callables of one t for solve_ivp."""
    if not vectorized:
        return f_of, w_of

    def one(fn):
        return None if fn is None else (lambda t: np.asarray(fn(np.array([t])), dtype=float)[0])
    return one(f_of), one(w_of)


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


def _rk4_run(model, y, t_eval, substeps, start, stop, f_stage_of, w_stage_of) -> int:
    """RK4 over the intervals [start, stop) of t_eval from the state y[start] (6,); fills
    y[start + 1 : stop + 1] in place. Returns the number of right-hand-side evaluations."""
    starts = [t_eval[k] + (np.arange(2 * m) / (2 * m)) * (t_eval[k + 1] - t_eval[k])
              for k, m in zip(range(start, stop), substeps[start:stop])]
    times = np.concatenate(starts + [t_eval[stop:stop + 1]])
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
