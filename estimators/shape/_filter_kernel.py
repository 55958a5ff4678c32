"""SAFE's filter over a run of samples in one compiled call (numba), around _observer_kernel.py.

Per sample the steps of observer.py's module doc: predict P ← P + Qc Δt, the iterated update
(linearise; a converged solve first when the Newton step is too far; χ² gate), then finish
(Joseph covariance, friction state, shape pose change) and the estimate's CC-equivalent
q = [β, γ, Lc] and τ = J_epᵀ w (eq 28). The operations and their order are those of the
per-sample path in observer.py (``SAFE._update_reference``, the reference the kernel is
tested against), so both give the same numbers.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from models.numpy_sum import pairwise_sum

from .._kernels import jacobian_cs
from ._fma import matmul, matvec
from ._observer_kernel import NEWTON_TOO_FAR, finish, linearise, solve_static

OK = 0
NOT_CONVERGED = 2   # status of filter_run: the statics' converged solve failed at sample ``index``


@numba.njit(cache=True)
def cc_jacobian(b, g, lc):
    """Eq 2–3: J_ep (6, 3) at q = [β, γ, Lc] (the analytic model's kernel, estimators._kernels)."""
    return np.array(jacobian_cs(b, math.cos(g), math.sin(g), lc)).reshape(6, 3)


@numba.njit(cache=True)
def filter_run(times, tip_pos, tip_rot, gauge, predict_first, t_prev, q, x, cov, friction_state,
               basis, fixed, pn2, mu, tension_noise, sp2, so2, newton_limit, gate, max_iterations, presliding,
               length, n_sec, k, le, offsets, ka, kt, kcb, ip_le, step, m_tab, s_tab, u_tab,
               out_wrench, out_tau, out_q, out_cov):
    """SAFE over samples (N,): times (N,) s, tip_pos (N, 3) m, tip_rot (N, 3, 3), gauge (N, 3) N
    (clipped to >= 0); from the state (t_prev, q, x, cov, φ), predicting before the first
    sample only if ``predict_first``. Writes w (N, 6), τ (N, 3), q_cc (N, 3), B P Bᵀ (N, 6, 6)
    into the out arrays. Returns (status, index, q, x, cov, φ): OK, or NOT_CONVERGED with the
    state as it was before sample ``index`` (its outputs unwritten)."""
    kx = x.shape[0]
    n_axial = (q.shape[0] + 3) // 4                     # q[0::4]: the axial coordinates
    nodes, partial = np.empty((64, 3), dtype=np.int64), np.empty(64)   # pairwise_sum's workspace
    for i in range(times.shape[0]):
        t = times[i]
        p0 = cov + pn2 * (t - t_prev) * np.eye(kx) if (i > 0 or predict_first) else cov
        tensions = gauge[i] + friction_state
        q_prev, x0 = q, x.copy()
        xi, qi = x, q
        for it in range(max_iterations):
            wrench = fixed + basis @ xi
            check = True
            while True:   # far from equilibrium (a load step): converge first, then linearise there
                out = linearise(qi, tensions, gauge[i], wrench, friction_state, basis, xi, x0, p0, tip_pos[i],
                                tip_rot[i], mu, tension_noise, sp2, so2, newton_limit, check,
                                n_sec, k, le, offsets, ka, kt, kcb, ip_le, step, m_tab, s_tab, u_tab)
                if out[0] != NEWTON_TOO_FAR:
                    break
                qi, converged = solve_static(qi, tensions, wrench, 1e-10, 100, n_sec, k, le, offsets, ka, kt,
                                             kcb, ip_le, step, m_tab, s_tab, u_tab)
                if not converged:
                    return NOT_CONVERGED, i, q, x, cov, friction_state
                check = False
            q_state = qi
            rot, ljac, jac_b, q_lin, dq_dx, c_mat, r_mat = out[5], out[8], out[10], out[11], out[12], out[13], out[14]
            phi_max, gain, dx, chi2 = out[16], out[17], out[18], out[19]
            xi = xi + dx
            qi = q_lin + matvec(dq_dx, dx)
            if it == 0 and chi2 <= gate or np.abs(dx).max() < 1e-5:
                break
        cov, friction_state, dpose = finish(p0, gain, c_mat, r_mat, ljac, jac_b, qi, q_prev, q_state,
                                            friction_state, phi_max, presliding)
        x, q, t_prev = xi, qi, t
        # the estimate: CC-equivalent q of the estimated shape (β, γ of the end disc), τ (eq 28)
        w = fixed + basis @ x
        z = rot[:, 2] + matvec(rot, np.array([dpose[4], -dpose[3], 0.0]))    # ω × e_z, ω = dpose[3:]
        beta, gamma = math.atan2(math.hypot(z[0], z[1]), z[2]), math.atan2(z[1], z[0])
        lc = length + pairwise_sum(q[0::4], 0, n_axial, nodes, partial)
        out_wrench[i] = w
        out_tau[i] = cc_jacobian(beta, gamma, lc).T @ w
        out_q[i, 0], out_q[i, 1], out_q[i, 2] = beta, gamma, lc
        out_cov[i] = matmul(matmul(basis, cov), basis.T)
    return OK, times.shape[0], q, x, cov, friction_state
