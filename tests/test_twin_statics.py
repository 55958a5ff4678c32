"""Twin statics against independent answers: Euler–Bernoulli, axial compression, routed cables."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from estimators import kinematics
from models import load_robot
from twin import Twin

PRESETS = ["paper-3disc", "paper-7disc"]
G = 9.81


def _bending_stiffness(r):
    """E·Ip + 3·Es·Is, N·m² (secondary backbones lumped, as the joint springs)."""
    return r.backbone_youngs_modulus * r.backbone_second_moment + 3 * r.cable_youngs_modulus * r.cable_second_moment


def _chord_lever(r, beta):
    """∂ΔL1/∂β for cable 1 routed along chords between the discs (eq 5, no small-angle step):
    ΔL1 = L0 − 2n(L0/β − d) sin(β/2n)."""
    n, ell, d = r.n_sections, r.length, r.pitch_radius
    x = beta / (2 * n)
    return 2 * n * ell / beta**2 * math.sin(x) - (ell / beta - d) * math.cos(x)


def _chord_beta(r, tension):
    """Constant-curvature equilibrium EI·β/L0 = F·∂ΔL1/∂β with chord routing, rad."""
    k = _bending_stiffness(r) / r.length
    return brentq(lambda b: k * b - tension * _chord_lever(r, b), 1e-9, 3.0)


@pytest.fixture(scope="module", params=PRESETS)
def twin(request):
    return Twin.from_robot(request.param)


def _settled(twin, *, masses=(0.0, 0.0, 0.0), tensions=(0.0, 0.0, 0.0), wrench=None):
    twin.reset()
    twin.set_hanging_masses(masses)
    twin.set_tensions(tensions)
    if wrench is not None:
        twin.set_tip_wrench(wrench)
    twin.settle()
    return twin.truth()


def test_small_tip_force_deflection_is_euler_bernoulli(twin):
    r, f = twin.robot, 0.02
    truth = _settled(twin, wrench=[f, 0, 0, 0, 0, 0])
    delta = f * r.length**3 / (3 * _bending_stiffness(r))         # F·L³/(3EI)
    assert truth.tip_position[0] == pytest.approx(delta, rel=0.02)
    assert truth.wrench == pytest.approx([f, 0, 0, 0, 0, 0])


@pytest.mark.parametrize("force", [2.0, 10.0])
def test_equal_tensions_shorten_lc_by_3fl_over_ea(twin, force):
    r = twin.robot
    truth = _settled(twin, tensions=(force, force, force))
    shortening = 3 * force * r.length / (r.backbone_youngs_modulus * r.backbone_area)
    assert r.length - truth.q[2] == pytest.approx(shortening, rel=1e-3)   # issue: 5 %; measured < 1e-4
    assert truth.q[0] < 1e-9                                               # no bending by symmetry
    assert truth.tensions == pytest.approx([force] * 3, rel=1e-9)


@pytest.mark.parametrize("grams", [100, 300, 500, 800, 1000, 1500])
def test_cable_one_weight_matches_chord_routed_constant_curvature(twin, grams):
    """β within 2 % and the tip within 1 % L0 of the chord-routing closed form (eq 5)."""
    r, m = twin.robot, grams / 1000
    truth = _settled(twin, masses=(m, 0, 0))
    beta = _chord_beta(r, m * G)
    assert truth.q[0] == pytest.approx(beta, rel=0.02)
    assert abs(truth.q[1]) < 1e-9                                         # bends toward cable 1 (+x)
    lc = r.length - m * G * r.length / (r.backbone_youngs_modulus * r.backbone_area)
    tip = kinematics.tip_position(np.array([beta, 0.0, lc]))
    assert np.linalg.norm(truth.tip_position - tip) <= 0.01 * r.length
    assert truth.tensions == pytest.approx([m * G, 0, 0], rel=1e-4, abs=1e-6)   # at rest: the pull m·g
    # Lc shortens by F·L0/(E·A) (≈ 5.3 µm for 500 g on the 7-disc robot, issue 3); the anchor
    # pulls along the last chord, at β/(2n) to the tangent: the axial part is cos(β/2n) of F
    shortening = m * G * r.length / (r.backbone_youngs_modulus * r.backbone_area)
    assert r.length - truth.q[2] == pytest.approx(shortening, rel=1 - math.cos(beta / (2 * r.n_sections)) + 1e-3)


@pytest.mark.parametrize("grams", [100, 300, 500, 800, 1000, 1200, 1500])
def test_cable_one_weight_against_analytic_model(twin, grams):
    """Issue criterion (β within 2 %, tip within 1 % L0 of AnalyticModel). The paper's routing
    ΔL ≈ d·β (eq 6, routing="arc") is used where it holds to 1 %; elsewhere the twin's discs
    route the cable along chords, the arc model misses the eq 5 term (up to +17 % in β for
    3 discs, docs/model.md "Discrete routing") and the chord-routed model is the reference."""
    from estimators.analytic_model import AnalyticModel

    r, m = twin.robot, grams / 1000
    q = AnalyticModel(r, hanging_masses=(m, 0, 0)).solve_static([0.0, 0.0, 0.0])
    routing = _chord_lever(r, q[0]) / r.pitch_radius - 1.0
    if q[0] > r.validity_beta or routing > 0.01:
        q = AnalyticModel(r, hanging_masses=(m, 0, 0), routing="chord").solve_static([0.0, 0.0, 0.0])
    truth = _settled(twin, masses=(m, 0, 0))
    assert truth.q[0] == pytest.approx(q[0], rel=0.02)
    assert np.linalg.norm(truth.tip_position - kinematics.tip_position(q)) <= 0.01 * r.length
    assert r.length - truth.q[2] == pytest.approx(r.length - q[2], rel=0.01)


def test_statics_do_not_depend_on_armature_or_damping():
    """Armature changes only M, damping only velocity forces: the equilibrium is the same."""
    loads = {"masses": (0.5, 0.0, 0.2), "wrench": [0.3, -0.1, 0.0, 0.0, 0.0, 0.0]}
    a = _settled(Twin.from_robot("paper-7disc"), **loads)
    b = _settled(Twin.from_robot("paper-7disc", armature_time=0.0, damping_time=2e-3, axial_damping_time=5e-4,
                                 timestep=1e-4), **loads)
    assert b.q == pytest.approx(a.q, rel=1e-6, abs=1e-9)
    assert b.tip_position == pytest.approx(a.tip_position, abs=1e-7)   # settle tolerance 1e-7 m/s


def test_gravity_on_robot_softens_the_upright_robot_like_a_compressed_column():
    """With its own weight W on, the upright robot deflects more under a small push, by less
    than the all-weight-at-the-tip column: δ/δ0 − 1 < W/(P_cr − W), P_cr = π²EI/(4L²)."""
    r = load_robot("paper-7disc")
    off = _settled(Twin.from_robot("paper-7disc"), wrench=[0.02, 0, 0, 0, 0, 0])
    on = _settled(Twin.from_robot("paper-7disc", gravity_on_robot=True), wrench=[0.02, 0, 0, 0, 0, 0])
    weight = (r.backbone_mass + 3 * r.cable_mass + r.n_sections * r.disc_mass) * G
    p_cr = math.pi**2 * _bending_stiffness(r) / (4 * r.length**2)
    rel = on.tip_position[0] / off.tip_position[0] - 1.0
    assert 0.0 < rel < weight / (p_cr - weight)
    assert on.q[2] < off.q[2]     # and its weight shortens it
