"""The paper's NiTi laws per joint (eq 44–46) and their loading/unloading hysteresis in the twin."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from models import load_robot
from twin import Twin
from twin.material import BendingMaterial, modulus

EA, EM = 4.8e10, 3.15e10
G = 9.81
# settle overdamped where the path matters (hysteresis, friction): an overshoot would leave
# the robot stuck, or set a new maximum, away from the monotonic-loading answer
OVERDAMPED = 0.5

# the paper's printed pieces (§4.1, eq 44–46), written out once more
PRINTED = {
    "eq44": lambda b: EA if b < 0.1 else (-2.0e10 * (b - 0.1) + EA if b < 0.9 else EM),
    "eq45": lambda b: EA if b < 0.1 else (-EA * (b - 0.1) + EA if b < 0.4 else
                                          (-1.75e10 * (b - 0.6) + EM if b < 0.6 else EM)),
    "eq46": lambda b: EA if b < 0.2 else (-1.5e10 * (b - 0.6) + EM if b < 1.7 else EM),
}


@pytest.mark.parametrize("law", sorted(PRINTED))
def test_laws_are_the_printed_pieces(law):
    betas = np.linspace(0.0, 2.5, 251) + 1e-4      # off the breakpoints
    got = modulus(law, betas, youngs_modulus=EA, martensite_modulus=EM)
    assert got == pytest.approx([PRINTED[law](b) for b in betas], rel=1e-12)
    assert modulus(law, -betas, youngs_modulus=EA, martensite_modulus=EM) == pytest.approx(got)


@pytest.mark.parametrize("law", sorted(PRINTED))
def test_laws_agree_with_the_estimators_transcription(law):
    mod = pytest.importorskip("estimators.modulus")
    other = mod.modulus_law(law, youngs_modulus=EA, martensite_modulus=EM)
    betas = np.linspace(0.0, 2.5, 251) + 1e-4
    assert modulus(law, betas, youngs_modulus=EA, martensite_modulus=EM) == pytest.approx(other(betas), rel=1e-12)


def test_joint_moment_is_the_secant_law_at_the_equivalent_beta():
    r = load_robot("paper-7disc")
    n, le = 12, r.length / 12
    mat = BendingMaterial("eq46", n_elements=n, element_length=le, second_moment=r.backbone_second_moment,
                          youngs_modulus=EA, martensite_modulus=EM)
    theta = np.array([[0.01, 0.0], [0.0, -0.03], [0.05, 0.05], [0.12, -0.02]] * 3)
    beta_eq = n * np.hypot(theta[:, 0], theta[:, 1])                 # κ·L0 = (|θ|/le)·L0
    e = np.array([PRINTED["eq46"](b) for b in beta_eq])
    assert mat.moment(theta) == pytest.approx((e * r.backbone_second_moment / le)[:, None] * theta, rel=1e-12)
    assert mat.correction(theta) == pytest.approx(((EA - e) * r.backbone_second_moment / le)[:, None] * theta)


def _chord_beta(r, tension, law):
    """Constant curvature, chord routing (eq 5), E(β) secant: (E(β)Ip + 3EsIs)β/L0 = F ∂ΔL1/∂β."""
    n, ell, d = r.n_sections, r.length, r.pitch_radius

    def lever(b):
        x = b / (2 * n)
        return 2 * n * ell / b**2 * math.sin(x) - (ell / b - d) * math.cos(x)

    def stiff(b):
        return (PRINTED[law](b) * r.backbone_second_moment + 3 * r.cable_youngs_modulus * r.cable_second_moment) / ell

    return brentq(lambda b: stiff(b) * b - tension * lever(b), 1e-9, 3.0)


@pytest.mark.parametrize("robot, law", [("paper-3disc", "eq44"), ("paper-7disc", "eq46")])
@pytest.mark.parametrize("grams", [300, 800])
def test_nonlinear_material_under_cable_load_matches_the_closed_form(robot, law, grams):
    twin = Twin.from_robot(robot, material=law, hanging_masses=(grams / 1000, 0, 0))
    twin.settle()
    beta = twin.truth().q[0]
    assert beta <= twin.robot.validity_beta
    assert beta == pytest.approx(_chord_beta(twin.robot, grams / 1000 * G, law), rel=0.02)
    linear = Twin.from_robot(robot, hanging_masses=(grams / 1000, 0, 0))
    linear.settle()
    assert beta >= linear.truth().q[0] - 1e-12   # the laws only soften (eq46: Ea below β = 0.2)


def _joint(law="eq44"):
    r = load_robot("paper-3disc")
    return BendingMaterial(law, n_elements=12, element_length=r.length / 12, second_moment=r.backbone_second_moment,
                           youngs_modulus=EA, martensite_modulus=EM, hysteresis=True)


def test_hysteresis_residual_and_memory_of_one_joint():
    mat, n = _joint(), 12
    path = np.concatenate([np.linspace(0, 0.06, 61), np.linspace(0.06, 0.0, 61)[1:], np.linspace(0.0, 0.06, 61)[1:]])
    m = np.array([mat.moment(np.array([[t, 0.0]] * n))[0, 0] for t in path])
    k_el = EA * mat._k_ip
    loading = modulus("eq44", n * path[:61], youngs_modulus=EA, martensite_modulus=EM) * mat._k_ip * path[:61]
    assert m[:61] == pytest.approx(loading, rel=1e-12)                         # virgin loading: the law
    peak = m[60]
    residual = 0.06 - peak / k_el                                              # elastic unloading, slope Ea·Ip/le
    assert residual == pytest.approx(0.06 * (1 - PRINTED["eq44"](n * 0.06) / EA), rel=1e-12)
    unload = path[61:121]
    assert m[61:121][unload > residual] == pytest.approx(k_el * (unload[unload > residual] - residual), rel=1e-9)
    assert m[-1] == pytest.approx(peak, rel=1e-9)                              # reloading meets the old peak


def test_hysteresis_never_creates_energy():
    """Work ∮ M·dθ over any closed path of one joint is >= 0 (dissipative)."""
    rng = np.random.default_rng(5)
    mat, n = _joint("eq45"), 12
    for _ in range(20):
        pts = np.cumsum(rng.normal(0, 0.004, (200, 2)), axis=0)
        pts = np.vstack([np.zeros(2), pts, pts[::-1], np.zeros(2)])        # out and back: a closed path
        mat.reset()
        work = 0.0
        for a, b in zip(pts[:-1], pts[1:]):
            mid = 0.5 * (a + b)
            work += mat.moment(np.tile(mid, (n, 1)))[0] @ (b - a)
        assert work >= -1e-12


@pytest.mark.slow
def test_loading_unloading_loop_of_the_twin_leaves_a_residual_bend():
    twin = Twin.from_robot("paper-3disc", material="eq44", hysteresis=True)
    up, down = {}, {}
    for f in (5.0, 10.0, 15.0):
        twin.set_tensions([f, 0, 0])
        twin.settle(damping_time=OVERDAMPED)
        up[f] = twin.truth().q[0]
    for f in (10.0, 5.0, 0.0):
        twin.set_tensions([f, 0, 0])
        twin.settle(damping_time=OVERDAMPED)
        down[f] = twin.truth().q[0]
    assert down[0.0] > 0.05 * up[15.0]            # residual bend after unloading (paper §4.1.1)
    assert down[5.0] > up[5.0] and down[10.0] > up[10.0]
    plain = Twin.from_robot("paper-3disc", material="eq44")
    plain.set_tensions([5.0, 0, 0])
    plain.settle(damping_time=OVERDAMPED)
    assert plain.truth().q[0] == pytest.approx(up[5.0], rel=1e-6)      # virgin loading = the law
