"""Potential, stiffness, actuation matrix, modulus laws and static equilibria vs independent answers."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize

from estimators import kinematics as kin
from estimators.analytic_model import AnalyticModel
from estimators.modulus import modulus_law
from models import load_robot

P3, P7 = load_robot("paper-3disc"), load_robot("paper-7disc")
LAWS = ["constant", "eq44", "eq45", "eq46", lambda b: 4.8e10 - 1.0e10 * np.tanh(b) ** 2]
_BREAKS = (0.1, 0.2, 0.4, 0.6, 0.9, 1.7)


def _poses(n=8, seed=1):
    rng = np.random.default_rng(seed)
    qs = np.column_stack([rng.uniform(-1.9, 1.9, n), rng.uniform(-math.pi, math.pi, n),
                          0.37 + rng.uniform(-2e-4, 2e-4, n)])
    return [q for q in qs if min(abs(abs(q[0]) - b) for b in _BREAKS) > 1e-3] + [np.array([0.0, 0.4, 0.3699])]


@pytest.mark.parametrize("law", LAWS, ids=["constant", "eq44", "eq45", "eq46", "callable"])
def test_stiffness_is_gradient_of_potential(law):
    model = AnalyticModel(P7, modulus=law)
    for q in _poses():
        k = model.stiffness_force(q)
        fd = np.empty(3)
        for i, h in enumerate((1e-6, 1e-6, 1e-9)):
            e = np.zeros(3)
            e[i] = h
            fd[i] = (model.potential_energy(q + e) - model.potential_energy(q - e)) / (2 * h)
        scale = np.abs(k) + np.array([1e-3, 1e-3, 1e-3])  # N·m, N·m, N floor for the zero at β = 0
        assert np.all(np.abs(fd - k) <= 1e-6 * scale), (q, k, fd)
        np.testing.assert_allclose(model.stiffness_force(q[None])[0], k, rtol=1e-13, atol=1e-15)


def test_actuation_matrix_is_jacobian_of_displacements():
    model = AnalyticModel(P3)
    for q in _poses():
        dmat = model.actuation_matrix(q)
        for i, h in enumerate((1e-6, 1e-6, 1e-7)):
            e = np.zeros(3)
            e[i] = h
            fd = (model.actuation_displacements(q + e) - model.actuation_displacements(q - e)) / (2 * h)
            np.testing.assert_allclose(dmat[i], fd, rtol=1e-8, atol=1e-11)
        np.testing.assert_allclose(model.actuation_matrix(q[None])[0], dmat, rtol=1e-15, atol=0)


def test_modulus_laws_as_printed_and_work_integral():
    ea, em = 4.8e10, 3.15e10
    law = {n: modulus_law(n, youngs_modulus=ea, martensite_modulus=em) for n in ("eq44", "eq45", "eq46")}
    # eq 44–46 evaluated by hand from the printed pieces
    assert law["eq44"](0.05) == ea and law["eq44"](0.5) == pytest.approx(-2.0e10 * 0.4 + ea) and law["eq44"](1.0) == em
    assert law["eq45"](0.3) == pytest.approx(-ea * 0.2 + ea) and law["eq45"](0.5) == pytest.approx(-1.75e10 * -0.1 + em)
    assert law["eq45"](0.7) == em
    assert law["eq46"](0.1) == ea and law["eq46"](1.0) == pytest.approx(-1.5e10 * 0.4 + em) and law["eq46"](2.0) == em
    for lw in list(law.values()) + [modulus_law(LAWS[-1], youngs_modulus=ea, martensite_modulus=em)]:
        for b in (0.05, 0.35, 0.77, 1.3, 2.2):
            pts = [x for x in _BREAKS if x < b]
            ref = quad(lambda x: float(lw(x)) * x, 0, b, points=pts or None, epsabs=0, epsrel=1e-12)[0]
            assert float(lw.work(b)) == pytest.approx(ref, rel=1e-10)
            assert float(lw.work(-b)) == float(lw.work(b))
            e, w = lw.scalar(b)
            assert e == pytest.approx(float(lw(b)), rel=1e-15) and w == pytest.approx(float(lw.work(b)), rel=1e-12)


def test_potential_matches_beam_energies_at_beta_zero_and_pure_bending():
    """V at Lc = L0 is the sum of the bending energies of a rod of curvature β/L0 (backbone) and
    β/L_j (cables); V at β = 0 is the axial spring energy."""
    model = AnalyticModel(P7)
    ep, ip = P7.backbone_youngs_modulus, P7.backbone_second_moment
    es, is_ = P7.cable_youngs_modulus, P7.cable_second_moment
    q = np.array([0.7, 1.0, P7.length])
    lj = kin.cable_lengths(q, P7.pitch_radius)
    assert model.potential_energy(q) == pytest.approx(
        ep * ip * 0.7**2 / (2 * P7.length) + np.sum(es * is_ * 0.7**2 / (2 * lj)), rel=1e-14)
    dl = -1e-5
    assert model.potential_energy([0.0, 0.0, P7.length + dl]) == pytest.approx(
        ep * P7.backbone_area * dl**2 / (2 * P7.length), rel=1e-12)


@pytest.mark.parametrize("weights", [(0.0, 0.0, 0.0), (0.5, 0.0, 0.2)])
def test_static_tensions_and_solve_static_are_inverses(weights):
    model = AnalyticModel(P7, hanging_masses=weights)
    wrench = np.array([0.3, -0.2, 0.1, 0.01, 0.02, 0.0])
    for q in ([0.4, 0.5, 0.36995], [1.0, -2.0, 0.36990], [0.05, 2.5, 0.36998]):
        q = np.array(q)
        for w in (None, wrench):
            f = model.static_tensions(q, w)
            if np.any(f < 0):
                continue
            q2 = model.solve_static(f, w)
            assert np.all(np.abs(q2 - q) <= [1e-10, 1e-9, 1e-13]), (q2 - q)
            # residual of eq 29 at rest: K − D F_tot − Jᵀ Fe = 0
            res = model.stiffness_force(q) - model.actuation_matrix(q) @ model.total_tensions(f)
            if w is not None:
                res -= model.jacobian(q).T @ w
            assert np.max(np.abs(res)) <= 1e-11
    rng = np.random.default_rng(4)
    for _ in range(5):
        f = rng.uniform(0, 8, 3)
        q = model.solve_static(f)
        np.testing.assert_allclose(model.static_tensions(q), f, rtol=1e-9, atol=1e-9)


def test_straight_pose_statics():
    model = AnalyticModel(P3)
    f = model.static_tensions([0.0, 1.0, P3.length - 1e-6])
    assert np.all(np.isfinite(f))
    np.testing.assert_allclose(f, f.mean(), rtol=1e-12)  # equal tensions: pure compression
    assert f.mean() == pytest.approx(P3.backbone_youngs_modulus * P3.backbone_area * 1e-6 / P3.length / 3, rel=1e-9)
    q = model.solve_static([2.0, 2.0, 2.0])
    assert q[0] == pytest.approx(0.0, abs=1e-12) and q[2] == pytest.approx(
        P3.length - 6.0 * P3.length / (P3.backbone_youngs_modulus * P3.backbone_area), rel=1e-12)
    batch = model.static_tensions(np.array([[0.0, 0.0, 0.34], [0.2, 0.1, 0.34]]))
    assert batch.shape == (2, 3) and np.allclose(batch[1], model.static_tensions([0.2, 0.1, 0.34]))


def test_solve_static_minimises_total_potential():
    """Constant tensions and a constant tip force are conservative: the equilibrium minimises
    Π = V − F·ΔL − f·P (independent of the root finder)."""
    model = AnalyticModel(P7, modulus="eq44")
    f = np.array([6.0, 1.0, 0.5])
    force = np.array([0.4, 0.3, -0.2])
    q = model.solve_static(f, np.concatenate([force, np.zeros(3)]))

    def total(x):  # x = [β cγ, β sγ, (Lc − L0)·1e4]
        qq = np.array([math.hypot(x[0], x[1]), math.atan2(x[1], x[0]), P7.length + x[2] * 1e-4])
        return (model.potential_energy(qq) - f @ model.actuation_displacements(qq)
                - force @ model.tip_position(qq))

    x0 = [0.1, 0.0, 0.0]
    res = minimize(total, x0, method="Nelder-Mead", options={"xatol": 1e-12, "fatol": 1e-16, "maxiter": 20000})
    qm = np.array([math.hypot(*res.x[:2]), math.atan2(res.x[1], res.x[0]), P7.length + res.x[2] * 1e-4])
    assert np.all(np.abs(q - qm) <= [1e-6, 1e-5, 1e-9]), (q - qm)


@pytest.mark.parametrize("params", [P3, P7], ids=["3disc", "7disc"])
def test_paper_anchor_slope(params):
    """Eq 42–43: β/F1 ≈ 0.0345 rad/N under 100–1500 g on cable 1 with constant Ea (10 %)."""
    model = AnalyticModel(params)
    force = 9.81 * np.arange(0.1, 1.51, 0.1)
    beta = []
    q = None
    for f1 in force:
        q = model.solve_static([f1, 0.0, 0.0], q0=q)
        beta.append(q[0])
        assert abs(q[1]) < 1e-9  # bends toward cable 1 (γ = 0)
    slope = np.polyfit(force, beta, 1)[0]
    assert slope == pytest.approx(0.0345, rel=0.10)
    # the hanging-weight route gives the same statics
    hm = AnalyticModel(params, hanging_masses=(1.5, 0.0, 0.0))
    np.testing.assert_allclose(hm.solve_static([0.0, 0.0, 0.0]), q, atol=1e-10)


def test_eq44_softens_the_3disc_robot():
    const, corr = AnalyticModel(P3), AnalyticModel(P3, modulus="eq44")
    f = [1.5 * 9.81, 0.0, 0.0]
    assert corr.solve_static(f)[0] > const.solve_static(f)[0] + 0.05


@pytest.mark.parametrize("call, match", [
    (lambda: AnalyticModel(P3, modulus="eq47"), "modulus"),
    (lambda: AnalyticModel(P3, hanging_masses=(0.1, -0.1, 0.0)), "hanging_masses"),
    (lambda: AnalyticModel(P3, hanging_masses=(0.1, 0.0)), "hanging_masses"),
    (lambda: AnalyticModel(P3, gravity=math.nan), "gravity"),
    (lambda: AnalyticModel(P3).solve_static([1.0, -0.5, 0.0]), "tensions"),
    (lambda: AnalyticModel(P3).solve_static([1.0, 0.5]), "tensions"),
    (lambda: AnalyticModel(P3).solve_static([1.0, 0.5, 0.0], wrench=[0.0, np.nan, 0, 0, 0, 0]), "wrench"),
    (lambda: AnalyticModel(P3).static_tensions([0.1, 0.2, 0.3], wrench=[0.0] * 5), "wrench"),
    (lambda: AnalyticModel(P3).stiffness_force([0.1, np.inf, 0.3]), "NaN or inf"),
    (lambda: AnalyticModel(P3).potential_energy([[0.1, 0.2]]), "shape"),
    (lambda: AnalyticModel(P3).actuation_matrix([0.1, 0.2, 0.0]), "Lc"),
])
def test_invalid_inputs(call, match):
    with pytest.raises(ValueError, match=match):
        call()
