"""Eq 31 null-space projection: fast KKT path vs the literal pinv formula, priors, errors."""

import numpy as np
import pytest

from estimators.projection import PAPER_PRIOR, Prior, project_reference, project_wrench


def _random_jacobians(rng, n):
    return rng.normal(size=(n, 6, 3))


def test_fast_path_equals_literal_eq31():
    rng = np.random.default_rng(0)
    jac = _random_jacobians(rng, 50)
    tau = rng.normal(size=(50, 3))
    fast = project_wrench(jac, tau)
    for k in range(50):
        ref = project_reference(jac[k], tau[k])
        np.testing.assert_allclose(fast[k], ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


def test_constraint_satisfied_and_prior_minimised():
    """J_epᵀ F̂ = τ̂ exactly; any other null-space step increases the prior violation."""
    rng = np.random.default_rng(1)
    jac = rng.normal(size=(6, 3))
    tau = rng.normal(size=3)
    f = project_wrench(jac, tau)
    np.testing.assert_allclose(jac.T @ f, tau, rtol=1e-10, atol=1e-12)
    se, w = PAPER_PRIOR.selection, PAPER_PRIOR.target
    cost = (f - w) @ se @ (f - w)
    null = np.linalg.svd(jac.T)[2][3:].T  # (6, 3) basis of null(J_epᵀ)
    for _ in range(20):
        g = f + null @ rng.normal(scale=1e-3, size=3)
        assert (g - w) @ se @ (g - w) > cost


def test_wrench_satisfying_prior_is_recovered_exactly():
    rng = np.random.default_rng(2)
    for _ in range(20):
        jac = rng.normal(size=(6, 3))
        f_true = np.array([rng.normal(), 0.0, rng.normal(), 0, 0, 0])
        f = project_wrench(jac, jac.T @ f_true)
        np.testing.assert_allclose(f, f_true, rtol=0, atol=1e-9 * np.abs(f_true).max())


def test_vanishing_row_is_scale_free_and_zero_row_is_dropped():
    """The γ row of J_epᵀ and τ̂ vanish like β: the answer must not depend on that scale."""
    rng = np.random.default_rng(3)
    jac = rng.normal(size=(6, 3))
    f_true = np.array([0.7, 0.0, -0.2, 0, 0, 0])
    tau = jac.T @ f_true
    for eps in (1.0, 1e-3, 1e-9):
        js, ts = jac.copy(), tau.copy()
        js[:, 1] *= eps
        ts[1] *= eps
        np.testing.assert_allclose(project_wrench(js, ts), f_true, atol=1e-9)
    js, ts = jac.copy(), tau.copy()
    js[:, 1] = 0.0
    ts[1] = 0.0
    f = project_wrench(js, ts)
    assert np.all(np.isfinite(f))
    np.testing.assert_allclose(js.T @ f, ts, atol=1e-9)


def test_underdetermined_prior_gives_finite_min_norm_answer():
    rng = np.random.default_rng(4)
    jac = rng.normal(size=(6, 3))
    free = Prior(selection=np.zeros(6), target=np.zeros(6))
    f = project_wrench(jac, np.array([1.0, 2.0, 3.0]), free)
    np.testing.assert_allclose(f, np.linalg.pinv(jac.T) @ [1.0, 2.0, 3.0], rtol=1e-6)


@pytest.mark.parametrize("se, wse, words", [
    (np.ones(5), np.zeros(6), "Se must have shape"),
    (np.ones(6), np.zeros(7), "Wse must have shape"),
    (np.ones((6, 6)) - 2 * np.eye(6), np.zeros(6), "positive semi-definite"),
    (np.triu(np.ones((6, 6))), np.zeros(6), "symmetric"),
    (np.full(6, np.nan), np.zeros(6), "finite"),
])
def test_bad_prior_raises(se, wse, words):
    with pytest.raises(ValueError, match=words):
        Prior(selection=se, target=wse)


@pytest.mark.parametrize("prior, m", [
    (PAPER_PRIOR, 3),                                                       # closed form, |U| = 2
    (Prior(selection=np.diag([0.0, 0, 0, 1, 1, 1]), target=np.zeros(6)), 3),  # closed form, |U| = 3
    (Prior(selection=np.diag([0.0, 0, 1, 1, 1, 1]), target=np.zeros(6)), 2),  # IFS, square 2x2
    (Prior(selection=np.diag([0.0, 2, 0, 1, 3, 1]), target=np.arange(6.0)), 3),  # weighted, non-zero prior
    (Prior(selection=np.eye(6) + 0.1, target=np.ones(6)), 3),               # not diagonal: KKT path
])
def test_every_path_equals_the_literal_formula(prior, m):
    rng = np.random.default_rng(5)
    jac = rng.normal(size=(40, 6, m))
    tau = rng.normal(size=(40, m))
    fast = project_wrench(jac, tau, prior)
    for k in range(40):
        ref = project_reference(jac[k], tau[k], prior)
        np.testing.assert_allclose(fast[k], ref, rtol=1e-8, atol=1e-8 * np.abs(ref).max())
        np.testing.assert_allclose(project_wrench(jac[k], tau[k], prior), fast[k], rtol=1e-12, atol=1e-12)


def test_degenerate_samples_fall_back_to_kkt():
    """A zero row (β = 0 exactly) makes the closed form ill-posed: the KKT answer is used."""
    rng = np.random.default_rng(6)
    jac = rng.normal(size=(3, 6, 3))
    jac[1, :, 1] = 0.0
    tau = jac.transpose(0, 2, 1) @ np.array([0.3, 0, 0.5, 0, 0, 0])
    f = project_wrench(jac, tau)
    assert np.all(np.isfinite(f))
    np.testing.assert_allclose(f[1], project_wrench(jac[1], tau[1]), atol=1e-12)


def test_single_and_batched_agree_on_a_row_below_the_floor():
    """β ≈ 1e-14 with noise: the single path drops the γ row; the batched one must too."""
    rng = np.random.default_rng(7)
    jac = rng.normal(size=(4, 6, 3))
    jac[:, :, 1] *= 1e-14
    tau = rng.normal(size=(4, 3))
    tau[:, 1] = 1e-15
    batched = project_wrench(jac, tau)
    for k in range(4):
        np.testing.assert_allclose(batched[k], project_wrench(jac[k], tau[k]), rtol=1e-12, atol=1e-12)
