"""The as-built twin: generator, geometry, element stiffness, gauges and clock skew.

References: the drawn robot's model as the generator writes it (``models/<robot>/robot.xml``);
the AsBuiltRobot's own numbers for the straight geometry; the linear small-deflection sum of
the midpoint-joint chain, δ = F/(E·I)·Σ le_i·(L − s_i)², for the element stiffness; the
gauge law reading = gain·T(t − skew) + offset on a tension ramp known in closed form.
"""

import dataclasses

import mujoco
import numpy as np
import pytest

from models import load_robot
from models.as_built import as_built, as_drawn
from models.mjcf import MODELS_DIR, build_spec, robot_xml
from twin import Twin

ROBOT = load_robot("paper-7disc")
_QUIET = {"mocap_position_noise": 0.0, "mocap_orientation_noise": 0.0, "tension_noise": 0.0}


@pytest.mark.parametrize("name", ["paper-3disc", "paper-7disc"])
def test_as_drawn_builds_the_drawn_model(name):
    robot = load_robot(name)
    drawn = robot_xml(as_drawn(robot))
    assert drawn == robot_xml(robot)
    assert drawn == (MODELS_DIR / name / "robot.xml").read_text(encoding="utf-8")
    a, b = build_spec(robot).compile(), build_spec(as_drawn(robot)).compile()
    for field in ("body_pos", "body_mass", "body_inertia", "body_ipos", "site_pos", "jnt_stiffness",
                  "dof_damping", "dof_armature", "geom_size"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)


def test_twin_as_built_none_is_the_drawn_twin():
    twin = Twin.from_robot(ROBOT)
    assert twin.as_built.seed is None and twin.robot is ROBOT
    np.testing.assert_array_equal(twin.as_built.gauge_gain, np.ones(3))


@pytest.mark.parametrize("seed", [0, 5])
def test_straight_as_built_discs_and_holes_sit_where_built(seed):
    built = as_built(ROBOT, seed)
    twin = Twin.from_robot(ROBOT, as_built=seed)
    assert twin.as_built.to_dict() == built.to_dict()
    pos, rot = twin.disc_poses()
    np.testing.assert_allclose(pos[1:, 2], built.disc_positions, rtol=0, atol=1e-12)
    np.testing.assert_allclose(pos[:, :2], 0.0, atol=1e-12)
    m, d = twin.model, twin.data
    for k in range(ROBOT.n_sections + 1):
        z = 0.0 if k == 0 else built.disc_positions[k - 1]
        for j in (1, 2, 3):
            a = 2 * np.pi * (j - 1) / 3
            r = built.hole_pitch_radii[k, j - 1]
            np.testing.assert_allclose(d.site_xpos[m.site(f"disc{k}_c{j}").id], [r * np.cos(a), r * np.sin(a), z],
                                       rtol=0, atol=1e-12)
    masses = [m.body_mass[m.body(f"disc{k}").id] for k in range(1, ROBOT.n_sections + 1)]
    np.testing.assert_allclose(masses, built.disc_masses, rtol=1e-14)
    assert twin.robot.length == pytest.approx(built.disc_positions[-1], abs=1e-15)


def _uneven(seed: int = 2):
    """An as-built robot with sections from 0.5 to 1.5 times the drawn length."""
    base = as_built(ROBOT, seed)
    n = ROBOT.n_sections
    s = ROBOT.length / n * np.linspace(0.5, 1.5, n)
    pos = np.cumsum(s)
    return dataclasses.replace(base, disc_positions=pos, params=base.params.replace(length=float(pos[-1])))


def test_element_stiffness_follows_each_element_length():
    built = _uneven()
    twin = Twin.from_robot(ROBOT, as_built=built, secondary_backbones=False, disc_mass=0.0, **_QUIET)
    lay, r = twin.layout, built.params
    le = lay.element_lengths
    np.testing.assert_allclose(np.sum(le), r.length, rtol=1e-14)
    ei = r.backbone_youngs_modulus * r.backbone_second_moment
    m = twin.model
    stiff = [m.jnt_stiffness[m.joint(f"e{i}_ball").id] for i in range(1, lay.n_elements + 1)]
    np.testing.assert_allclose(stiff, ei / le, rtol=1e-14)
    f = 2e-3                                          # N: δ/L ~ 1e-3, geometric non-linearity ~ 1e-6
    twin.set_tip_wrench([f, 0, 0, 0, 0, 0])
    twin.settle(tol=1e-10)
    s = np.array([lay.joint_arclength(i) for i in range(1, lay.n_elements + 1)])
    # θ_i = M(s_i)·le_i/(E·I), M = F·(L − s_i); the tip moves Σ θ_i·(L − s_i)
    expected = f / ei * np.sum(le * (r.length - s) ** 2)
    mean_k = f / ei * np.sum(np.mean(le) * (r.length - s) ** 2)   # every joint stiffened as a mean element
    got = twin.truth().tip_position[0]
    assert got == pytest.approx(expected, rel=2e-4)
    assert abs(expected - mean_k) > 20 * abs(got - expected)    # the test tells the two chains apart


@pytest.mark.parametrize("material", ["linear", "niti"])
def test_element_twist_follows_each_element_length(material):
    """A tip torque M_z twists joint i by φ_z,i = M_z·le_i/(G·J) (torsion G·J/le_i per element, the
    compiled loop's dk_i = k_t,i − k_b,i); one mean dk would twist every joint alike. The NiTi
    section sees no bending here, so both laws must give the same closed form."""
    built = _uneven()
    twin = Twin.from_robot(ROBOT, as_built=built, secondary_backbones=False, disc_mass=0.0, friction=False,
                           material=material, **_QUIET)
    r, le = built.params, twin.layout.element_lengths
    gj = r.backbone_shear_modulus * r.backbone_polar_moment
    mz = 2e-4                                         # N·m: φ_z ~ 1e-3 rad per joint, J_l⁻¹ − I ~ 1e-7
    twin.set_tip_wrench([0, 0, 0, 0, 0, mz])
    twin.settle(tol=1e-11)
    q = twin.data.qpos[twin._ball_q[:, None] + np.arange(4)]   # (N, 4) w, x, y, z
    phi_z = 2.0 * np.arctan2(q[:, 3], q[:, 0])        # pure twist: q = (cos φ/2, 0, 0, sin φ/2)
    np.testing.assert_allclose(phi_z, mz * le / gj, rtol=1e-5)
    assert np.ptp(le) / np.mean(le) > 0.5             # the elements differ: a mean dk would be far off


def test_gauges_read_gain_times_tension_plus_offset():
    built = dataclasses.replace(as_built(ROBOT, 4), time_skew=0.0)
    twin = Twin.from_robot(ROBOT, as_built=built, hanging_masses=(0.3, 0.1, 0.0), **_QUIET)
    twin.set_tensions([0.5, 0.0, 1.0])
    for s in twin.run(0.1):
        np.testing.assert_array_equal(s.tensions, built.gauge_gain * s.truth.tensions + built.gauge_offset)
    assert np.all(built.gauge_offset != 0) and np.all(built.gauge_gain != 1)


@pytest.mark.parametrize("skew", [3e-3, -4e-3])
def test_gauge_clock_skew_shifts_a_tension_ramp(skew):
    built = dataclasses.replace(as_built(ROBOT, 4), time_skew=skew)
    # no weights: tension = actuator pull; 100 Hz = every 5th 2 ms step, evenly spaced samples
    twin = Twin.from_robot(ROBOT, as_built=built, mocap_rate=100.0, **_QUIET)
    rate = 4.0                                                 # N/s

    def ramp(tw, sample):
        tw.set_tensions([rate * sample.time, 0.5 * rate * sample.time, 0.0])

    samples = twin.run(0.5, callback=ramp)
    slope = rate * np.array([1.0, 0.5, 0.0])
    for s in samples[2:]:             # T_k = rate·t_{k−1}: linear from the second sample on
        # the reading stamped t is the tension at t − skew: T(t) − slope·skew
        np.testing.assert_allclose(s.tensions, built.gauge_gain * (s.truth.tensions - slope * skew)
                                   + built.gauge_offset, rtol=0, atol=1e-12)
    # the true tension is itself linear in t: check the reading against the ramp's closed form
    period = 1.0 / twin.options.mocap_rate
    t = np.array([s.time for s in samples[2:]])
    np.testing.assert_allclose([s.tensions[0] for s in samples[2:]],
                               built.gauge_gain[0] * rate * (t - period - skew) + built.gauge_offset[0],
                               rtol=0, atol=1e-12)


def test_as_built_option_is_checked():
    with pytest.raises(ValueError, match="as_built"):
        Twin.from_robot(ROBOT, as_built=-3)
    with pytest.raises(ValueError, match="as_built"):
        Twin.from_robot("paper-3disc", as_built=as_built(ROBOT, 0))
