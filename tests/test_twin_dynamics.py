"""Twin dynamics: first bending mode against an independent beam model and the analytic model."""

import numpy as np
import pytest
from scipy.linalg import eigh
from scipy.optimize import curve_fit

from models import load_robot
from twin import Twin

PRESETS = ["paper-3disc", "paper-7disc"]
G = 9.81


def _beam_omegas(r, tip_rotary_inertia, *, elements=96):
    """Cantilever Euler–Bernoulli FE (Hermite cubics): EI = E·Ip + 3·Es·Is, line density of
    backbone + secondary backbones, the discs as point masses with rotary inertia, and an
    extra rotary inertia at the tip. Returns the two lowest ω, rad/s."""
    ell, ne = r.length, elements
    ei = r.backbone_youngs_modulus * r.backbone_second_moment + 3 * r.cable_youngs_modulus * r.cable_second_moment
    rho = r.backbone_density * r.backbone_area + 3 * r.cable_density * r.cable_area
    h = ell / ne
    ke = ei / h**3 * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                               [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])
    me = rho * h / 420 * np.array([[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                                   [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])
    k, m = np.zeros((2 * ne + 2,) * 2), np.zeros((2 * ne + 2,) * 2)
    for e in range(ne):
        k[2 * e:2 * e + 4, 2 * e:2 * e + 4] += ke
        m[2 * e:2 * e + 4, 2 * e:2 * e + 4] += me
    disc_inertia = r.disc_mass * (3 * r.disc_radius**2 + r.disc_thickness**2) / 12
    for j in range(1, r.n_sections + 1):
        node = round(j * ne / r.n_sections)
        m[2 * node, 2 * node] += r.disc_mass
        m[2 * node + 1, 2 * node + 1] += disc_inertia
    m[-1, -1] += tip_rotary_inertia
    return np.sqrt(eigh(k[2:, 2:], m[2:, 2:], eigvals_only=True, subset_by_index=[0, 1]))


def _ringdown(twin, *, push=0.05, duration=1.5):
    """Settle, step a push along +x, fit β(t) = c + a·e^{−ζωt} cos(ω√(1−ζ²) t + φ): (ω, ζ)."""
    twin.settle()
    twin.set_tip_wrench([push, 0, 0, 0, 0, 0])
    h = twin.model.opt.timestep
    n = round(duration / h)
    t, beta = np.arange(1, n + 1) * h, np.empty(n)
    for i in range(n):
        twin.step(1)
        z = twin.data.site("tip").xmat.reshape(3, 3)[:, 2]
        beta[i] = np.arctan2(np.hypot(z[0], z[1]), z[2])
    x = beta - beta[-n // 4:].mean()
    crossings = np.flatnonzero(np.diff(np.sign(x)) != 0)
    w0 = np.pi / np.mean(np.diff(t[crossings]))

    def model(t, c, a, zeta, w, phi):
        return c + a * np.exp(-zeta * w * t) * np.cos(w * np.sqrt(1 - zeta**2) * t + phi)

    p, _ = curve_fit(model, t, beta, p0=[beta.mean(), np.ptp(x) / 2, 0.01, w0, 0.0], maxfev=20000)
    return abs(p[3]), abs(p[2])


def _analytic_omega(r, masses):
    """Lowest ω of the analytic model linearised at its static pose: eig(M⁻¹ ∂(K − D·F)/∂q)."""
    from estimators.analytic_model import AnalyticModel

    am = AnalyticModel(r, include_disc_mass=True, hanging_masses=masses)
    q = am.solve_static([0.0, 0.0, 0.0])
    pull = am.total_tensions(np.zeros(3))
    jac = np.zeros((3, 3))
    for i, eps in enumerate((1e-6, 1e-6, 1e-9)):
        dq = np.zeros(3)
        dq[i] = eps
        jac[:, i] = ((am.stiffness_force(q + dq) - am.actuation_matrix(q + dq) @ pull)
                     - (am.stiffness_force(q - dq) - am.actuation_matrix(q - dq) @ pull)) / (2 * eps)
    return float(np.sqrt(np.min(np.linalg.eigvals(np.linalg.solve(am.mass_matrix(q), jac)).real)))


@pytest.mark.parametrize("robot", PRESETS)
@pytest.mark.parametrize("grams", [0, 50])
def test_first_mode_matches_an_euler_bernoulli_beam(robot, grams):
    """Equal weights m on all cables keep the robot straight; each adds m·d²·cos²α_j of rotary
    inertia to bending about y, 1.5·m·d² in all. Twin within 2 % of the FE beam. (Heavier
    weights compress the backbone between the discs, which the beam lacks: −3 % at 200 g
    for 3 discs, docs/twin.md.)"""
    r, m = load_robot(robot), grams / 1000
    w_twin, _ = _ringdown(Twin.from_robot(robot, hanging_masses=(m, m, m)))
    w_beam = _beam_omegas(r, 1.5 * m * r.pitch_radius**2)[0]
    assert w_twin == pytest.approx(w_beam, rel=0.02)


@pytest.mark.parametrize("robot", PRESETS)
def test_first_mode_with_500g_on_cable_one_is_below_the_constant_curvature_bound(robot):
    """The analytic model restricts the shape to constant curvature, a Rayleigh–Ritz upper
    bound on ω; the twin's converged mode is lower (measured −10.0 % / −9.9 %, docs/twin.md)."""
    r = load_robot(robot)
    w_twin, _ = _ringdown(Twin.from_robot(robot, hanging_masses=(0.5, 0.0, 0.0)))
    w_cc = _analytic_omega(r, (0.5, 0.0, 0.0))
    assert 0.8 * w_cc < w_twin < w_cc


def test_damping_ratio_is_the_stiffness_proportional_value():
    """Hinge damping c = τ·k makes every bending mode ζ = τ·ω/2 (Rayleigh damping)."""
    twin = Twin.from_robot("paper-7disc", hanging_masses=(0.5, 0.0, 0.0))
    w, zeta = _ringdown(twin)
    assert zeta == pytest.approx(twin.options.damping_time * w / 2, rel=0.05)


@pytest.mark.slow
def test_armature_changes_the_first_mode_by_less_than_half_a_percent():
    w_default, _ = _ringdown(Twin.from_robot("paper-7disc", hanging_masses=(0.5, 0, 0)), duration=0.8)
    w_bare, _ = _ringdown(Twin.from_robot("paper-7disc", hanging_masses=(0.5, 0, 0), armature_time=0.0,
                                          timestep=1e-4), duration=0.8)
    assert w_default < w_bare                      # armature only adds inertia
    assert w_default == pytest.approx(w_bare, rel=0.005)


def test_gauge_tension_carries_the_weights_inertia():
    """Tension = ctrl + m·(g + l̈): compare with a central difference of the cable speed."""
    twin = Twin.from_robot("paper-7disc", hanging_masses=(0.5, 0.0, 0.0), timestep=2.5e-4)
    twin.set_tensions([2.0, 0.0, 0.0])
    h = twin.model.opt.timestep
    cable = twin.model.tendon("cable1").id
    errors, swing = [], []
    for _ in range(40):
        twin.step(6)
        twin.forward()                             # the derived quantities at the current state
        v_before = twin.data.ten_velocity[cable]
        twin.step(1)
        tension = twin.truth().tensions[0]
        twin.step(1)
        twin.forward()
        l_dd = (twin.data.ten_velocity[cable] - v_before) / (2 * h)   # central difference
        errors.append(tension - (2.0 + 0.5 * (G + l_dd)))
        swing.append(tension - (2.0 + 0.5 * G))
    assert np.ptp(swing) > 1.0                     # the weight's inertia matters here (> 1 N)
    assert np.max(np.abs(errors)) < 0.05 * np.ptp(swing)
