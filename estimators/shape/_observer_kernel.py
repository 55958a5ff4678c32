"""Compiled SAFE linearisation and Kalman step (numba), around the rod kernel of _kernel.py.

One call per filter iteration: the rod state at q, the Cholesky factor of ∇²V (shifted if not
positive definite, as DiscreteRod.factor; kept as the upper U = Lᵀ), the Newton step and the
sensitivities from one factorisation, the innovation, R, and the gain (observer.py's module doc); then one call for
the covariance, the friction state and the shape's pose change. The numpy wrappers
(cho_factor/cho_solve, np.where, np.diag, np.concatenate) cost more than the arithmetic on
these small arrays. The Cholesky factorisation and the triangular solves run in allocation-free
cores compiled without numba's reference counting (``_nrt=False``: no atomic incref/decref for
every row view); the wrappers allocate. The filter's small products (P, C, K, R: k <= 6) are
written out in OpenBLAS's rounding (:mod:`._fma`), without a BLAS call each. Checked against
the numpy formulas in tests/test_shape_observer_kernel.py.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ._fma import dot, matmul, matvec
from ._kernel import rod_state

NEWTON_TOO_FAR = 1   # status of linearise: the Newton step bends a joint by more than the limit


# The loops below run over contiguous row views from index 0 (a loop from a non-zero start
# does not vectorise in numba), each entry receiving its products in the order of the
# textbook recursions (ascending m, j): the same rounding as the scalar dot-product forms.


@numba.njit(cache=True)
def cholesky(a):
    """Upper U with Uᵀ U = a (n, n), i.e. U = Lᵀ of the lower factor; (U, False) if a is not
    positive definite. L_ij = (a_ij − Σ_{m<j} L_im L_jm) / L_jj, L_jj = √(a_jj − Σ_{m<j} L_jm²)."""
    n = a.shape[0]
    up = np.zeros((n, n))
    return up, cholesky_into(a, up, np.empty(n))


@numba.njit(cache=True, _nrt=False)
def cholesky_into(a, up, col):
    """:func:`cholesky` into up (n, n), zero on entry (rows from the first non-positive pivot
    on stay unwritten); col: workspace (n,). → positive definite. No allocation, no reference
    counting (every row view would cost an atomic incref/decref pair). Four rows m of U per
    pass over s (the same subtractions per entry in ascending m: one load and store of s_i
    for four products), s from row j rounded down to a multiple of 4 (the up to 3 entries
    above row j are work only)."""
    n = a.shape[0]
    for j in range(n):
        lo = j - j % 4                           # from a multiple of 4: whole vector blocks
        s = col[lo:]                             # s_i = a_ij − Σ_m L_im L_jm, i >= j (at s[j − lo])
        w = n - lo
        for i in range(w):
            s[i] = a[lo + i, j]
        m = 0
        while m + 4 <= j:
            l0, l1, l2, l3 = up[m, j], up[m + 1, j], up[m + 2, j], up[m + 3, j]
            r0, r1, r2, r3 = up[m, lo:], up[m + 1, lo:], up[m + 2, lo:], up[m + 3, lo:]
            for i in range(w):
                v = s[i] - r0[i] * l0
                v -= r1[i] * l1
                v -= r2[i] * l2
                s[i] = v - r3[i] * l3
            m += 4
        while m < j:
            ljm = up[m, j]
            row = up[m, lo:]
            for i in range(w):
                s[i] -= row[i] * ljm
            m += 1
        d = s[j - lo]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        out = up[j, j:]
        out[0] = d
        for i in range(1, n - j):
            out[i] = s[j - lo + i] / d
    return True


@numba.njit(cache=True)
def factor(hess):
    """Upper Cholesky factor U (Uᵀ U) of H, or of H + s I with s = 1e-6 median|diag H|, ×10
    until positive definite."""
    up, ok = cholesky(hess)
    if ok:
        return up
    n = hess.shape[0]
    shift = 1e-6 * np.median(np.abs(np.diag(hess)))
    while True:
        shifted = hess.copy()
        for i in range(n):
            shifted[i, i] += shift
        up, ok = cholesky(shifted)
        if ok:
            return up
        shift *= 10.0


@numba.njit(cache=True)
def cho_solve(up, rhs):
    """X (n, m) with Uᵀ U X = rhs (n, m), U upper (:func:`cholesky`)."""
    xt = rhs.T.copy()                            # (m, n): one right-hand side per row
    cho_solve_rows(up, xt)
    return xt.T.copy()


@numba.njit(cache=True, _nrt=False)
def cho_solve_rows(up, xt):
    """Uᵀ U x = b for every row b of xt (m, n), in place. No allocation, no reference counting."""
    m, n = xt.shape
    j = 0                                        # Uᵀ y = b: y_i = (b_i − Σ_{j<i} U_ji y_j) / U_ii,
    while j + 4 <= n:                            # four j per pass over the rest of each x
        d0, d1, d2, d3 = up[j, j], up[j + 1, j + 1], up[j + 2, j + 2], up[j + 3, j + 3]
        r0, r1, r2, r3 = up[j, j + 4:], up[j + 1, j + 4:], up[j + 2, j + 4:], up[j + 3, j + 4:]
        for c in range(m):
            x = xt[c]
            v0 = x[j] / d0
            x[j + 1] -= up[j, j + 1] * v0
            x[j + 2] -= up[j, j + 2] * v0
            x[j + 3] -= up[j, j + 3] * v0
            v1 = x[j + 1] / d1
            x[j + 2] -= up[j + 1, j + 2] * v1
            x[j + 3] -= up[j + 1, j + 3] * v1
            v2 = x[j + 2] / d2
            x[j + 3] -= up[j + 2, j + 3] * v2
            v3 = x[j + 3] / d3
            x[j], x[j + 1], x[j + 2], x[j + 3] = v0, v1, v2, v3
            rest = x[j + 4:]
            for i in range(n - j - 4):
                y = rest[i] - r0[i] * v0
                y -= r1[i] * v1
                y -= r2[i] * v2
                rest[i] = y - r3[i] * v3
        j += 4
    while j < n:
        d, row = up[j, j], up[j, j + 1:]
        for c in range(m):
            x = xt[c]
            v = x[j] / d
            x[j] = v
            rest = x[j + 1:]
            for i in range(n - j - 1):
                rest[i] -= row[i] * v
        j += 1
    for i in range(n - 1, -1, -1):               # U x = y: x_i = (y_i − Σ_{j>i} U_ij x_j) / U_ii
        d = up[i, i]
        row = up[i, i + 1:]
        c = 0
        while c + 4 <= m:                        # four right-hand sides per pass
            x0, x1, x2, x3 = xt[c, i + 1:], xt[c + 1, i + 1:], xt[c + 2, i + 1:], xt[c + 3, i + 1:]
            s0, s1, s2, s3 = xt[c, i], xt[c + 1, i], xt[c + 2, i], xt[c + 3, i]
            for j in range(n - i - 1):
                u = row[j]
                s0 -= u * x0[j]
                s1 -= u * x1[j]
                s2 -= u * x2[j]
                s3 -= u * x3[j]
            xt[c, i], xt[c + 1, i], xt[c + 2, i], xt[c + 3, i] = s0 / d, s1 / d, s2 / d, s3 / d
            c += 4
        if m - c == 3:                           # the rest in one pass too
            x0, x1, x2 = xt[c, i + 1:], xt[c + 1, i + 1:], xt[c + 2, i + 1:]
            s0, s1, s2 = xt[c, i], xt[c + 1, i], xt[c + 2, i]
            for j in range(n - i - 1):
                u = row[j]
                s0 -= u * x0[j]
                s1 -= u * x1[j]
                s2 -= u * x2[j]
            xt[c, i], xt[c + 1, i], xt[c + 2, i] = s0 / d, s1 / d, s2 / d
        elif m - c == 2:
            x0, x1 = xt[c, i + 1:], xt[c + 1, i + 1:]
            s0, s1 = xt[c, i], xt[c + 1, i]
            for j in range(n - i - 1):
                u = row[j]
                s0 -= u * x0[j]
                s1 -= u * x1[j]
            xt[c, i], xt[c + 1, i] = s0 / d, s1 / d
        elif m - c == 1:
            x0 = xt[c, i + 1:]
            s0 = xt[c, i]
            for j in range(n - i - 1):
                s0 -= row[j] * x0[j]
            xt[c, i] = s0 / d


@numba.njit(cache=True)
def so3_log(r):
    """Rotation vector (3,) rad of a rotation matrix (angle < π)."""
    v = 0.5 * np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    s = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    c = 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)
    if s < 1e-12:
        return v
    return v * (math.atan2(s, c) / s)


@numba.njit(cache=True)
def solve_static(q, tensions, wrench, tol, max_iter, n_sec, k, le, offsets, ka, kt, kcb, ip_le, step, m_tab,
                 s_tab, u_tab):
    """DiscreteRod.solve_static compiled: damped Newton from q (at most 0.1 rad per joint per
    iteration, backtracking on V, or on |∇V − J_ωᵀM| with a tip moment) until the largest step
    entry is below tol; (q, converged)."""
    moment_free = wrench[3] == 0.0 and wrench[4] == 0.0 and wrench[5] == 0.0
    nq = q.shape[0]
    out = rod_state(q, n_sec, k, le, offsets, ka, kt, kcb, ip_le, step, m_tab, s_tab, u_tab, tensions, wrench, True)
    energy, grad, hess = out[0], out[1], out[2]
    merit = energy if moment_free else math.sqrt(np.sum(grad * grad))
    for _ in range(max_iter):
        dq = -cho_solve(factor(hess), grad.reshape(nq, 1))[:, 0]
        big = 0.0
        for i in range(nq):
            if i % 4 != 0:
                big = max(big, abs(dq[i]))
        if big > 0.1:
            dq *= 0.1 / big
        alpha = 1.0
        while True:
            trial = q + alpha * dq
            out = rod_state(trial, n_sec, k, le, offsets, ka, kt, kcb, ip_le, step, m_tab, s_tab, u_tab, tensions,
                            wrench, True)
            m_trial = out[0] if moment_free else math.sqrt(np.sum(out[1] * out[1]))
            if m_trial <= merit + 1e-15 * abs(merit) or alpha < 1e-3:
                break
            alpha *= 0.5
        q, grad, hess, merit = trial, out[1], out[2], m_trial
        if np.abs(alpha * dq).max() < tol:
            return q, True
    return q, False


@numba.njit(cache=True)
def linearise(q, tensions, gauge, wrench, friction_state, basis, x, x0, p0, meas_pos, meas_rot,
              mu, tension_noise, sp2, so2, newton_limit, check_newton,
              n_sec, k, le, offsets, ka, kt, kcb, ip_le, step, m_tab, s_tab, u_tab):
    """One IEKF iteration at q (observer.py): status (0, or NEWTON_TOO_FAR when ``check_newton``
    and the Newton step exceeds ``newton_limit``; the rest is then not computed), the rod state,
    jac_b (6, nq), q + dq, dq/dx (nq, kx), C (6, kx), R (6, 6), ν (6,), φ_max (3,),
    gain K (kx, 6), Δx (kx,) and χ² = νᵀS⁻¹ν."""
    energy, grad, hess, tip, rot, pose, lengths, ljac, wrap = rod_state(
        q, n_sec, k, le, offsets, ka, kt, kcb, ip_le, step, m_tab, s_tab, u_tab, tensions, wrench, True)
    nq, kx = q.shape[0], basis.shape[1]
    up = factor(hess)
    rhs = np.empty((nq, 1 + kx + 3))
    for i in range(nq):
        rhs[i, 0] = -grad[i]
        for j in range(kx):
            s = 0.0
            for d in range(6):
                s += pose[d, i] * basis[d, j]
            rhs[i, 1 + j] = s                              # J_6ᵀ B
        for j in range(3):
            rhs[i, 1 + kx + j] = -ljac[j, i]               # −∂ℓᵀ
    sol = cho_solve(up, rhs)             # [dq | dq/dx | dq/dT]: one factorisation
    if check_newton:
        big_a, big_b = 0.0, 0.0
        for e in range(nq // 4):
            big_a = max(big_a, abs(sol[4 * e + 1, 0]))
            big_b = max(big_b, abs(sol[4 * e + 2, 0]))
        if big_a + big_b > newton_limit:
            return (NEWTON_TOO_FAR, energy, grad, hess, tip, rot, pose, lengths, ljac, wrap, np.empty((6, nq)),
                    q.copy(), np.empty((nq, kx)), np.empty((6, kx)), np.empty((6, 6)), np.empty(6), np.empty(3),
                    np.empty((kx, 6)), np.empty(kx), 0.0)
    jac_b = np.empty((6, nq))                              # [ṗ_tip; Rᵀ ω_tip]
    for i in range(nq):
        for d in range(3):
            jac_b[d, i] = pose[d, i]
            jac_b[3 + d, i] = rot[0, d] * pose[3, i] + rot[1, d] * pose[4, i] + rot[2, d] * pose[5, i]
    proj = jac_b @ sol                                     # [pred | C | G]
    c_mat = proj[:, 1:1 + kx].copy()
    g_mat = proj[:, 1 + kx:]
    rel = matmul(rot.T, meas_rot)
    log_r = so3_log(rel)
    nu = np.empty(6)
    for d in range(3):
        nu[d] = meas_pos[d] - tip[d] - proj[d, 0]
        nu[3 + d] = log_r[d] - proj[3 + d, 0]
    phi_max = np.empty(3)
    var_t = np.empty(3)
    for j in range(3):
        phi_max[j] = gauge[j] * math.expm1(mu * wrap[j])
        stick = 1.0 - abs(friction_state[j]) / phi_max[j] if phi_max[j] > 0 else 0.0
        var_t[j] = tension_noise**2 + (phi_max[j] * stick) ** 2 / 3.0   # φ uniform over its free range
    r_mat = np.zeros((6, 6))
    for a in range(6):
        r_mat[a, a] = sp2 if a < 3 else so2
    for a in range(6):
        for b in range(6):
            s = 0.0
            for j in range(3):
                s += g_mat[a, j] * var_t[j] * g_mat[b, j]
            r_mat[a, b] += s
    q_lin = q + sol[:, 0]
    dq_dx = sol[:, 1:1 + kx].copy()
    # K = P Cᵀ S⁻¹, S = C P Cᵀ + R;  x ← x0 + K (ν − C (x0 − x))
    pc = matmul(p0, c_mat.T)
    s_mat = matmul(c_mat, pc) + r_mat
    gain = np.linalg.solve(s_mat, pc.T).T.copy()
    dx = x0 + gain @ (nu - matvec(c_mat, x0 - x)) - x
    chi2 = dot(nu, np.linalg.solve(s_mat, nu))
    return (0, energy, grad, hess, tip, rot, pose, lengths, ljac, wrap, jac_b, q_lin, dq_dx, c_mat, r_mat,
            nu, phi_max, gain, dx, chi2)


@numba.njit(cache=True)
def joseph(p0, gain, c_mat, r_mat):
    """P ← (I − K C) P (I − K C)ᵀ + K R Kᵀ, symmetrised."""
    a = np.eye(p0.shape[0]) - matmul(gain, c_mat)
    cov = matmul(matmul(a, p0), a.T) + matmul(matmul(gain, r_mat), gain.T)
    return 0.5 * (cov + cov.T)


@numba.njit(cache=True)
def finish(p0, gain, c_mat, r_mat, length_jac, jac_b, q, q_prev, q_state, friction_state, phi_max, presliding):
    """After the last iteration: P (joseph), the friction state
    φ ← clip(φ + φ_max Δℓ / δ, ±φ_max) with Δℓ = ∂ℓ (q − q_prev), and the pose change
    jac_b (q − q_state) (6,) of the updated shape from the linearisation point."""
    cov = joseph(p0, gain, c_mat, r_mat)
    dl = length_jac @ (q - q_prev)
    phi = np.empty(3)
    for j in range(3):
        v = friction_state[j] + phi_max[j] * dl[j] / presliding
        phi[j] = min(max(v, -phi_max[j]), phi_max[j])
    return cov, phi, jac_b @ (q - q_state)
