"""Cable friction hole by hole: partial tendons, capstan per hole, stick, slip, dissipation."""

import math

import mujoco
import numpy as np
import pytest

from models import load_robot
from twin import Twin
from twin.cable_kernel import _tendon_jacobians

OVERDAMPED = 0.5   # s: settle without overshoot, so the holes end at their loading slip limit


def _jacobians(twin):
    m, d, c = twin.model, twin.data, twin._cables
    mujoco.mj_forward(m, d)
    n = twin.robot.n_sections
    jac, wraps = np.zeros((3, n, m.nv)), np.zeros((3, n))
    _tendon_jacobians(d.site_xpos, c.route, c._nanc, d.cdof, d.subtree_com[c._root], n, jac, wraps, np.empty(m.nv))
    return jac, wraps


def _partial_lengths(twin, qpos):
    d = mujoco.MjData(twin.model)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(twin.model, d)
    p = d.site_xpos[twin._cables.route]                       # (3, n+1, 3)
    seg = np.linalg.norm(np.diff(p, axis=1), axis=2)           # (3, n)
    return np.cumsum(seg[:, ::-1], axis=1)[:, ::-1]            # L_k = Σ_{i≥k} |s_i|


def test_partial_tendon_jacobians_are_the_gradients_of_their_lengths():
    twin = Twin.from_robot("paper-7disc", friction=True, hanging_masses=(0.3, 0.2, 0.0))
    twin.set_tip_wrench([0.3, -0.2, 0.05, 0.0, 0.0, 0.01])
    twin.step(200)
    jac, _ = _jacobians(twin)
    m, d = twin.model, twin.data
    assert jac[:, 0] == pytest.approx(d.ten_J.reshape(m.ntendon, m.nv)[twin._cable], abs=1e-13)
    v = np.random.default_rng(3).normal(size=m.nv)
    eps = 1e-6
    plus, minus = d.qpos.copy(), d.qpos.copy()
    mujoco.mj_integratePos(m, plus, v, eps)
    mujoco.mj_integratePos(m, minus, v, -eps)
    fd = (_partial_lengths(twin, plus) - _partial_lengths(twin, minus)) / (2 * eps)
    assert jac @ v == pytest.approx(fd, abs=1e-8)


def _loaded(robot, tension, **options):
    twin = Twin.from_robot(robot, **options)
    twin.set_tensions([tension, 0, 0])
    twin.settle(damping_time=OVERDAMPED)
    return twin


def test_single_wrap_follows_the_capstan_closed_form():
    """One section: one hole (the base). Loaded slowly, the segment carries F·e^{−μη}, and the
    robot bends as the frictionless one does under that tension."""
    one = load_robot("paper-7disc").replace(name="one-section", n_discs=2)
    f = 6.0
    fr = _loaded(one, f, friction=True)
    eta = fr._cables.wraps[0, 0]
    mu = one.friction_coefficient
    t_seg = fr.tension_profile()[0]
    assert t_seg[0] == pytest.approx(f)
    assert t_seg[1] == pytest.approx(f * math.exp(-mu * eta), rel=1e-9)
    free = _loaded(one, f * math.exp(-mu * eta))
    assert fr.truth().q[0] == pytest.approx(free.truth().q[0], rel=2e-4)
    assert eta == pytest.approx(0.5 * fr.truth().q[0], rel=0.02)        # chord to the end disc: β/2


def test_uniformly_curved_cable_loses_tension_like_distributed_friction():
    """7 discs, slow loading: T_out/T_in = e^{−μθ} over the total wrap θ, the mean loss ≈ F·μβ/2,
    and β is the frictionless β scaled by the mean segment tension (moment balance per section)."""
    r = load_robot("paper-7disc")
    f, mu = 6.0, r.friction_coefficient
    fr = _loaded(r, f, friction=True)
    free = _loaded(r, f)
    prof, wraps = fr.tension_profile()[0], fr._cables.wraps[0]
    theta = wraps.sum()
    assert prof[-1] / prof[0] == pytest.approx(math.exp(-mu * theta), rel=1e-9)
    beta = fr.truth().q[0]
    assert theta == pytest.approx(beta * (1 - 1 / (2 * r.n_sections)), rel=0.02)   # chords: β(1 − 1/2n)
    mean_loss = f - prof[1:].mean()
    assert mean_loss == pytest.approx(f * mu * beta / 2, rel=0.05)
    assert beta / free.truth().q[0] == pytest.approx(prof[1:].mean() / f, rel=2e-3)


def test_stick_holds_inside_the_band_and_slips_outside():
    """Lowering the pull by 0.3 % (inside hole 0's band F·e^{−2μη0} ≈ 0.99 F) stops the robot; a
    copy held at F, on its slip limit, keeps creeping toward equilibrium (settle stops at 1e-7 m/s).
    Holes 1..n−1 keep their tensions, so they stay on their loading limits: the ringing element
    modes may slip them by ~1e-8 m/s, always in the loading direction."""
    f = 6.0
    held, twin = (_loaded("paper-7disc", f, friction=True) for _ in range(2))
    q0 = twin.truth().q.copy()
    twin.set_tensions([0.997 * f, 0, 0])
    forces, slide = [], []
    for _ in range(300):
        twin.step(1)
        forces.append(twin._cables.x[0, 2:].copy())
        slide.append(twin._cables.rates[0].copy())
    held.step(300)
    slide = np.array(slide)
    assert np.abs(slide[:, 0]).max() < 1e-10                   # hole 0 sticks at every step
    assert slide[:, 1:].max() < 1e-10 and slide[:, 1:].min() > -1e-7
    creep = held.truth().q[0] - q0[0]
    assert creep > 1e-7
    assert abs(twin.truth().q[0] - q0[0]) < 1e-3 * creep
    forces = np.array(forces)
    # no chatter at zero sliding speed: constant signs; the forces only follow the ringing elastic modes
    assert np.all(np.diff(np.sign(forces), axis=0) == 0)
    assert np.ptp(forces, axis=0).max() < 2e-3 * np.abs(forces).max()
    twin.set_tensions([1.05 * f, 0, 0])
    twin.settle(damping_time=OVERDAMPED)
    assert twin.truth().q[0] > q0[0] + 1e-3


def _energy_balance(h):
    """Slow load 0 → 6 N → 2 N and hold (no weight, no gravity): (stored − work in) / W_friction,
    and W_friction; asserts every hole's power x·l̇ <= 0 at every step."""
    twin = Twin.from_robot("paper-7disc", friction=True, damping_time=5e-3, timestep=h)
    m, d = twin.model, twin.data
    m.opt.gravity[:] = 0.0
    m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)

    def energy():                                              # springs + kinetic, MuJoCo's own sum
        mujoco.mj_forward(m, d)
        return d.energy[0] + d.energy[1]

    profile = np.concatenate([np.linspace(0, 6, 1500), np.linspace(6, 2, 1500), np.full(500, 2.0)])
    e0, w_act, w_fric, w_damp = energy(), 0.0, 0.0, 0.0
    for u in np.repeat(profile, round(2e-3 / h)):
        twin.set_tensions([u, 0, 0])
        jac0 = d.ten_J.reshape(m.ntendon, m.nv)[twin._cable[0]].copy()
        twin.step(1)
        c = twin._cables
        power = c.x[0, 2:] * c.rates[0]
        assert np.all(power <= 1e-12)
        w_fric += h * power.sum()
        w_act -= h * u * (jac0 @ d.qvel)                      # the pull u shortens L_0
        w_damp -= h * np.sum(m.dof_damping * d.qvel**2)
    return (energy() - e0 - (w_act + w_fric + w_damp)) / w_fric, w_fric


def test_slip_dissipates_energy():
    """Energy balance stored = W_actuator + W_friction + W_damping. The semi-implicit step makes
    an O(h) error, so it is checked at two steps and extrapolated (Richardson) to h → 0."""
    r1, w1 = _energy_balance(1e-3)
    r2, w2 = _energy_balance(5e-4)
    assert w1 < -1e-4 and w2 == pytest.approx(w1, rel=1e-3)  # friction's work is converged in h
    assert abs(r2) < 0.6 * abs(r1)                           # the residual is the integrator's, O(h)
    assert abs(2 * r2 - r1) < 5e-3                           # and vanishes as h → 0


def test_line_friction_between_gauge_and_robot():
    """An actuation line wrapped by η_l: the robot sees the gauge tension times e^{−μη_l} on loading."""
    r = load_robot("paper-7disc")
    f, wrap = 6.0, math.pi / 2
    plain = _loaded(r, f, friction=True)
    line = _loaded(r, f, friction=True, line_wrap=wrap)
    scale = math.exp(-r.friction_coefficient * wrap)
    assert line.tension_profile()[0, 0] == pytest.approx(f)
    assert line.tension_profile()[0, 1] / plain.tension_profile()[0, 1] == pytest.approx(scale, rel=5e-3)


def test_line_wrap_is_checked():
    with pytest.raises(ValueError, match="line_wrap"):
        Twin.from_robot("paper-7disc", line_wrap=-0.1)


@pytest.mark.parametrize("weight", [0.0, 0.5])
def test_compiled_step_equals_mujocos_step2_with_the_same_cable_forces(weight):
    """The compiled loop integrates q̇' = q̇ + h·H⁻¹(qfrc_smooth + qfrc) itself; MuJoCo's mj_step2
    with the same applied forces (the Python path of the paper's laws) gives the same step."""
    twin = Twin.from_robot("paper-7disc", friction=True, hanging_masses=(weight, 0, 0))
    twin.set_tensions([3.0, 0, 0])
    twin.set_tip_wrench([0.4, 0.1, 0, 0, 0, 0])
    twin.step(150)
    m, d = twin.model, twin.data
    ref = mujoco.MjData(m)
    mujoco.mj_copyData(ref, m, d)
    state = twin._cables.get_state()
    twin.step(1)
    fast = (d.qpos.copy(), d.qvel.copy(), d.time)
    mujoco.mj_copyData(d, m, ref)
    twin._cables.set_state(state)
    mujoco.mj_step1(m, d)
    d.qfrc_applied[:] = 0.0
    twin._elastic_torques()                                   # torsion beyond the native ball stiffness
    twin._cables.step(m, d, d.ctrl[twin._actuator], m.tendon_armature[twin._cable], twin._g)
    assert d.time == fast[2]
    assert d.qvel == pytest.approx(fast[1], abs=1e-12 * np.abs(fast[1]).max())
    assert d.qpos == pytest.approx(fast[0], abs=1e-14)
