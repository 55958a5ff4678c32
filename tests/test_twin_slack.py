"""Slack ropes: a hung weight's rope cannot push, so the gauge never reads a negative tension."""

import numpy as np
import pytest

from twin import Twin

G = 9.81


def _push(twin, force, steps):
    """Step push along +x at rest; per step: gauge (N) and the cable's l̈ over the step (m/s²)."""
    m, d = twin.model, twin.data
    twin.settle()
    twin.set_tip_wrench([force, 0, 0, 0, 0, 0])
    h = m.opt.timestep
    gauge, accel = [], []
    for _ in range(steps):
        twin.forward()                                  # ten_J at the step's start state
        jac0 = d.ten_J.reshape(m.ntendon, m.nv)[twin._cable[0]].copy()
        v0 = jac0 @ d.qvel
        twin.step(1)
        accel.append((jac0 @ d.qvel - v0) / h)
        gauge.append(twin.truth().tensions[0])
    return np.array(gauge), np.array(accel)


@pytest.mark.parametrize("friction, material", [(False, "linear"), (True, "linear"), (False, "eq46")])
def test_fast_push_slackens_the_rope_instead_of_pushing(friction, material):
    """A 3 N step push bends the robot toward cable 1 faster than the 500 g weight can fall
    (the old twin read −2.9 N). Taut steps: T = m(g + l̈) >= 0; slack steps: T = 0 and the
    cable end accelerates down faster than free fall, l̈ <= −g. (eq46: the Python step loop.)"""
    mass = 0.5
    twin = Twin.from_robot("paper-7disc", hanging_masses=(mass, 0, 0), friction=friction, material=material)
    gauge, accel = _push(twin, 3.0, 150)
    assert gauge.min() >= 0.0
    slack = gauge < 1e-9
    assert slack.sum() >= 3                                     # the rope does go slack
    assert np.all(accel[slack] <= -G + 1e-9)
    if not friction:
        assert gauge[~slack] == pytest.approx(mass * (G + accel[~slack]), rel=1e-9, abs=1e-9)


def test_a_gentle_push_never_slackens():
    twin = Twin.from_robot("paper-7disc", hanging_masses=(0.5, 0, 0))
    gauge, accel = _push(twin, 0.5, 150)
    assert gauge.min() > 1.0
    assert gauge == pytest.approx(0.5 * (G + accel), rel=1e-9)
