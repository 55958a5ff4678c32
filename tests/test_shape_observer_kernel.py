"""The compiled SAFE iteration (estimators/shape/_observer_kernel.py) against independent answers.

References: scipy's LAPACK Cholesky and solves, scipy's rotation vector, DiscreteRod.factor's
diagonal shift, and the filter equations of estimators/shape/observer.py's module doc written
out in numpy from the rod state (DiscreteRod.state_reference, the numpy rod).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import cho_factor, cho_solve
from scipy.spatial.transform import Rotation

from estimators.shape import SAFE, DiscreteRod
from estimators.shape import _observer_kernel as kern
from models import load_robot

ROBOT = load_robot("paper-7disc")


def _spd(n, seed):
    a = np.random.default_rng(seed).normal(size=(n, n))
    return a @ a.T + n * np.eye(n)


def _cholesky_rows(a):
    """The textbook lower Cholesky recursion, entry by entry (dot-product form)."""
    n = a.shape[0]
    low = np.zeros((n, n))
    for j in range(n):
        d = a[j, j]
        for m in range(j):
            d -= low[j, m] * low[j, m]
        low[j, j] = np.sqrt(d)
        for i in range(j + 1, n):
            s = a[i, j]
            for m in range(j):
                s -= low[i, m] * low[j, m]
            low[i, j] = s / low[j, j]
    return low


def _solve_rows(low, b):
    """L Lᵀ x = b by forward and back substitution, entry by entry."""
    n, x = low.shape[0], b.copy()
    for i in range(n):
        for j in range(i):
            x[i] -= low[i, j] * x[j]
        x[i] /= low[i, i]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            x[i] -= low[j, i] * x[j]
        x[i] /= low[i, i]
    return x


def test_cholesky_and_solve_equal_lapack():
    a = _spd(24, 1)
    up, ok = kern.cholesky(a)
    assert ok
    assert np.array_equal(up, np.triu(up))
    assert np.abs(up.T - np.linalg.cholesky(a)).max() <= 1e-13 * np.abs(up).max()
    rhs = np.random.default_rng(2).normal(size=(24, 5))
    ref = cho_solve(cho_factor(a), rhs)
    assert np.abs(kern.cho_solve(up, rhs) - ref).max() <= 1e-12 * np.abs(ref).max()


@pytest.mark.parametrize("n, m", [(1, 1), (4, 2), (5, 3), (7, 1), (8, 5), (24, 4), (72, 7), (73, 7), (75, 3), (33, 6)])
def test_vectorised_cholesky_and_solve_round_as_the_entry_by_entry_recursions(n, m):
    """Same operations per entry in the same order: bit for bit (any remainder of the blocks of
    four rows and four right-hand sides)."""
    a = _spd(n, n + m)
    rhs = np.random.default_rng(n * m).normal(size=(n, m))
    up, ok = kern.cholesky(a)
    low = _cholesky_rows(a)
    assert ok and np.array_equal(up.T, low)
    assert np.array_equal(kern.cho_solve(up, rhs), _solve_rows(low, rhs))


def test_factor_shifts_an_indefinite_matrix_like_the_rod():
    rod = DiscreteRod(ROBOT, elements_per_section=1)
    a = _spd(rod.nq, 3)
    a[5, 5] = -1.0                                  # not positive definite
    assert not kern.cholesky(a)[1]
    up = kern.factor(a)
    c, lower = rod.factor(a)                       # the same shift rule, through LAPACK
    ref = c if lower else c.T
    assert np.abs(up.T - np.tril(ref)).max() <= 1e-12 * np.abs(ref).max()


@pytest.mark.parametrize("angle", [0.0, 1e-14, 1e-3, 1.0, 3.0])
def test_so3_log_equals_rotation_vector(angle):
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    rot = Rotation.from_rotvec(angle * axis)
    assert np.abs(kern.so3_log(rot.as_matrix()) - rot.as_rotvec()).max() <= 1e-12


def _reference_iteration(safe, q, tensions, gauge, pos, rot_m, x0, p0):
    """observer.py's linearise + gain step in numpy on the numpy rod."""
    rod, b = safe.rod, safe.basis
    st = rod.state_reference(q, tensions, safe.wrench)
    c, lower = rod.factor(st.hessian)
    jac_b = np.concatenate([st.pose_jacobian[:3], st.tip_rotation.T @ st.pose_jacobian[3:]])
    sol = cho_solve((c, lower), np.column_stack([-st.gradient, st.pose_jacobian.T @ b, -st.length_jacobian.T]))
    k = b.shape[1]
    dq, dq_dx, dq_dt = sol[:, 0], sol[:, 1:1 + k], sol[:, 1 + k:]
    c_mat, g_mat, pred = jac_b @ dq_dx, jac_b @ dq_dt, jac_b @ dq
    nu = np.concatenate([pos - st.tip_position - pred[:3],
                         Rotation.from_matrix(st.tip_rotation.T @ rot_m).as_rotvec() - pred[3:]])
    phi_max = gauge * np.expm1(safe.mu * st.wrap_angles)
    stick = np.where(phi_max > 0, 1 - np.abs(safe.friction_state) / np.where(phi_max > 0, phi_max, 1), 0)
    var_t = safe.tension_noise**2 + (phi_max * stick) ** 2 / 3
    sp2 = safe.position_noise**2 + safe.model_noise**2
    r_mat = np.diag([sp2] * 3 + [safe.orientation_noise**2] * 3) + (g_mat * var_t) @ g_mat.T
    s_mat = c_mat @ p0 @ c_mat.T + r_mat
    gain = p0 @ c_mat.T @ np.linalg.inv(s_mat)
    dx = x0 + gain @ (nu - c_mat @ (x0 - safe.x)) - safe.x
    return dict(jac_b=jac_b, q_lin=q + dq, dq_dx=dq_dx, c_mat=c_mat, r_mat=r_mat, nu=nu, phi_max=phi_max,
                gain=gain, dx=dx, chi2=nu @ np.linalg.solve(s_mat, nu))


def test_linearise_equals_the_filter_equations_in_numpy():
    safe = SAFE(ROBOT, modulus="eq46")
    gauge = np.array([4.0, 0.5, 0.2])
    safe._start(gauge)
    safe.x = np.array([0.2, -0.1, 0.05])
    safe.friction_state = np.array([0.1, -0.02, 0.0])
    rng = np.random.default_rng(4)
    q = safe.q + 1e-4 * rng.normal(size=safe.rod.nq)
    tensions = gauge + safe.friction_state
    ref_rot = Rotation.from_rotvec([0.01, -0.02, 0.005]).as_matrix()
    st = safe.rod.state(q, tensions, safe.wrench)
    pos, rot_m = st.tip_position + [1e-3, -2e-3, 5e-4], st.tip_rotation @ ref_rot
    x0, p0 = safe.x + [0.01, 0.02, -0.03], np.diag([0.3, 0.2, 0.4]) + 0.01
    out = kern.linearise(q, tensions, gauge, safe.wrench, safe.friction_state, safe.basis, safe.x, x0, p0, pos,
                         rot_m, safe.mu, safe.tension_noise, safe.position_noise**2 + safe.model_noise**2,
                         safe.orientation_noise**2, 1.0, True, *safe._rod_args())
    assert out[0] == 0
    names = ("jac_b", "q_lin", "dq_dx", "c_mat", "r_mat", "nu", "phi_max", "gain", "dx", "chi2")
    ref = _reference_iteration(safe, q, tensions, gauge, pos, rot_m, x0, p0)
    for name, got in zip(names, out[10:]):
        want = ref[name]
        assert np.abs(got - want).max() <= 1e-9 * max(np.abs(want).max(), 1e-300), name
    assert np.all(np.asarray(ref["phi_max"]) > 0) and ref["chi2"] > 0     # the friction terms took part
    too_far = kern.linearise(q, tensions, gauge, safe.wrench, safe.friction_state, safe.basis, safe.x, x0, p0,
                             pos, rot_m, safe.mu, safe.tension_noise, 1e-8, 1e-4, 1e-12, True, *safe._rod_args())
    assert too_far[0] == kern.NEWTON_TOO_FAR


def test_joseph_equals_numpy():
    rng = np.random.default_rng(6)
    p0, r_mat = _spd(3, 7), _spd(6, 8)
    gain, c_mat = rng.normal(size=(3, 6)), rng.normal(size=(6, 3))
    a = np.eye(3) - gain @ c_mat
    ref = a @ p0 @ a.T + gain @ r_mat @ gain.T
    got = kern.joseph(p0, gain, c_mat, r_mat)
    assert np.array_equal(got, got.T)
    assert np.abs(got - ref).max() <= 1e-12 * np.abs(ref).max()


def test_finish_equals_numpy():
    rng = np.random.default_rng(9)
    p0, r_mat = _spd(3, 10), _spd(6, 11)
    gain, c_mat = rng.normal(size=(3, 6)), rng.normal(size=(6, 3))
    ljac, jac_b = rng.normal(size=(3, 12)), rng.normal(size=(6, 12))
    q, q_prev, q_state = rng.normal(size=(3, 12))
    phi, phi_max = np.array([0.1, -0.2, 0.0]), np.array([0.3, 0.25, 0.0])
    for presliding, clipped in ((0.05, True), (50.0, False)):
        cov, phi_new, dpose = kern.finish(p0, gain, c_mat, r_mat, ljac, jac_b, q, q_prev, q_state, phi, phi_max,
                                          presliding)
        assert np.abs(cov - kern.joseph(p0, gain, c_mat, r_mat)).max() == 0.0
        free = phi + phi_max * (ljac @ (q - q_prev)) / presliding
        assert np.any(np.abs(free) > phi_max) == clipped
        assert np.abs(phi_new - np.clip(free, -phi_max, phi_max)).max() <= 1e-12
        assert np.abs(dpose - jac_b @ (q - q_state)).max() <= 1e-12 * np.abs(dpose).max()


@pytest.mark.parametrize("moment", [0.0, 0.01])
def test_compiled_statics_equal_the_rod_solve(moment):
    safe = SAFE(ROBOT, modulus="eq46")
    tensions, wrench = np.array([4.0, 0.5, 0.2]), np.array([0.3, -0.2, 0.1, moment, 0.0, 0.0])
    q_ref, st = safe.rod.solve_static(tensions, wrench, tol=1e-10)
    q, converged = kern.solve_static(np.zeros(safe.rod.nq), tensions, wrench, 1e-10, 100, *safe._rod_args())
    assert converged and np.abs(st.gradient).max() <= 1e-8
    assert np.abs(q - q_ref).max() <= 1e-12 * np.abs(q_ref).max()


@pytest.mark.parametrize("q", [(0.0, 0.3, 0.37), (1e-7, -2.0, 0.37), (0.5, 1.0, 0.36), (1.5, -0.2, 0.4)])
def test_cc_jacobian_equals_kinematics(q):
    from estimators import kinematics
    from estimators.shape._filter_kernel import cc_jacobian

    assert np.array_equal(cc_jacobian(*q), kinematics.jacobian(np.array(q)))


def _within_rounding(got, want, a, b):
    """|got − want| ≤ 2 γ_k |a| |b| entrywise, γ_k = k ε / (1 − k ε): both are products of a
    (…, k) and b (k, …) rounded by some order of k multiply-adds (Higham, eq 3.5). BLAS's
    own order depends on the machine's kernel; on this project's OpenBLAS (x86-64, FMA) the
    written-out products are equal bit for bit, which the x-push comparison of docs/architecture.md
    relies on, but no test can ask it of every BLAS."""
    k = np.shape(a)[-1]
    eps = np.finfo(float).eps
    bound = 2 * k * eps / (1 - k * eps) * (np.abs(a) @ np.abs(b))
    return bool(np.all(np.abs(np.asarray(got) - np.asarray(want)) <= bound))


def test_written_out_products_round_as_the_blas_ones():
    """dot3 (fused multiply-adds in ascending k) against numba's ``@`` (BLAS ddot / dgemm)
    on 3-vectors and 3×3 matrices of mixed scales: equal to rounding (:func:`_within_rounding`)."""
    import numba

    from estimators.shape._fma import dot3

    @numba.njit
    def both(a, b, u, v):
        prod, mine = a @ b, np.empty((3, 3))
        for i in range(3):
            for j in range(3):
                mine[i, j] = dot3(a[i, 0], a[i, 1], a[i, 2], b[0, j], b[1, j], b[2, j])
        return prod, mine, u @ v, dot3(u[0], u[1], u[2], v[0], v[1], v[2])

    rng = np.random.default_rng(7)
    for _ in range(2000):
        scale = 10.0 ** rng.integers(-8, 9, size=(4, 3))
        a, b = rng.normal(size=(3, 3)) * scale[0], rng.normal(size=(3, 3)) * scale[1]
        u, v = rng.normal(size=3) * scale[2], rng.normal(size=3) * scale[3]
        prod, mine, d_blas, d_mine = both(a, b, u, v)
        assert _within_rounding(mine, prod, a, b) and _within_rounding(d_mine, d_blas, u, v)


@pytest.mark.filterwarnings("ignore:.@. is faster on contiguous arrays")
@pytest.mark.parametrize("kx", [1, 2, 3, 6])
def test_written_out_matrix_products_round_as_blas_for_the_filter_shapes(kx):
    """matmul / dot (_fma) against ``@`` on the filter's small products (P, C, K, R, B with
    kx free wrench directions), plain and transposed operands: equal to rounding."""
    import numba

    from estimators.shape._fma import dot, matmul

    @numba.njit
    def pair(a, b, transpose_a, transpose_b):
        x = a.T if transpose_a else a
        y = b.T if transpose_b else b
        return x @ y, matmul(x, y)

    @numba.njit
    def dots(u, v):
        return u @ v, dot(u, v)

    rng = np.random.default_rng(kx)
    shapes = [((3, 3), (3, 3)), ((kx, kx), (kx, 6)), ((6, kx), (kx, 6)), ((kx, 6), (6, kx)), ((kx, 6), (6, 6)),
              ((6, kx), (kx, kx))]
    for _ in range(300):
        for sa, sb in shapes:
            for ta in (False, True):
                for tb in (False, True):
                    a = rng.normal(size=sa[::-1] if ta else sa) * 10.0 ** rng.integers(-6, 7)
                    b = rng.normal(size=sb[::-1] if tb else sb) * 10.0 ** rng.integers(-6, 7)
                    want, got = pair(a, b, ta, tb)
                    x, y = (a.T if ta else a), (b.T if tb else b)
                    assert _within_rounding(got, want, x, y), (sa, sb, ta, tb)
        u, v = rng.normal(size=(2, 6))
        want, got = dots(u, v)
        assert _within_rounding(got, want, u, v)


@pytest.mark.parametrize("shape", [(3, 3), (6, 3), (72, 3), (6, 2), (72, 2), (6, 4)])
def test_written_out_matrix_vector_products_round_as_blas(shape):
    """matvec (_fma) against ``@`` (BLAS dgemv) for C-contiguous and transposed matrices: equal
    to rounding."""
    import numba

    from estimators.shape._fma import matvec

    @numba.njit
    def pair(a, v):
        return a @ v, matvec(a, v)

    rng = np.random.default_rng(shape[0] * shape[1])
    for _ in range(2000):
        a = rng.normal(size=shape) * 10.0 ** rng.integers(-6, 7)
        v = rng.normal(size=shape[1]) * 10.0 ** rng.integers(-6, 7)
        want, got = pair(a, v)
        assert _within_rounding(got, want, a, v)
        f = np.asfortranarray(a)
        want, got = pair(f, v)
        assert _within_rounding(got, want, f, v)
