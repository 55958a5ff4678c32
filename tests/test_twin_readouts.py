"""The per-sample readouts' fast paths against their references: the pose from MuJoCo's position
stages on a readout copy vs ``mj_forward`` on the twin's data, the lab's one 9-normal draw vs
three ``rng.normal`` draws, the trusted truth vs the validated one, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from twin import Twin
from twin.sensors import Lab, TwinTruth


def _reference_rotation(rng, sigma):
    """exp([ω]×), ω ~ N(0, σ²): the lab's orientation noise as first written (Rodrigues)."""
    w = rng.normal(0.0, sigma, 3)
    a = float(np.linalg.norm(w))
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if a < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + np.sin(a) / a * k + (1.0 - np.cos(a)) / a**2 * (k @ k)


def _reference_measure(lab, rng, time, truth):
    p = truth.tip_position + rng.normal(0.0, lab.position_noise, 3)
    r = truth.tip_rotation @ _reference_rotation(rng, lab.orientation_noise)
    tension = lab._skewed(float(time), truth.tensions)
    return p, r, lab.gauge_gain * tension + lab.gauge_offset + rng.normal(0.0, lab.tension_noise, 3)


def _same(a, b) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


@pytest.fixture(scope="module")
def pushed():
    """A friction + NiTi twin (the x-push twin), settled under a weight."""
    twin = Twin.from_robot("paper-7disc", as_built=0, material="niti", friction=True, hanging_masses=(0.5, 0, 0),
                           seed=3)
    twin.settle()
    return twin


@pytest.mark.parametrize("steps", [1, 3, 7])
def test_readouts_on_the_copy_equal_those_after_mj_forward(pushed, steps):
    twin = pushed
    for k in range(6):
        twin.set_tip_wrench([0.3 * k, 0.1, 0.0, 0.0, 0.0, 0.0])
        twin.step(steps)
        data_before = {n: getattr(twin.data, n).copy() for n in ("qpos", "qvel", "sensordata", "xpos", "ten_J")}
        fast = (twin.truth(), twin.tip_pose(), twin.backbone_points(), twin.disc_poses(), twin.cable_paths())
        for n, v in data_before.items():   # the readouts leave the twin's data as the step left it
            assert _same(getattr(twin.data, n), v), n
        twin.forward()                     # the reference: mj_forward on the twin's data
        assert twin._posed() is twin.data
        slow = (twin.truth(), twin.tip_pose(), twin.backbone_points(), twin.disc_poses(), twin.cable_paths())
        for name in ("q", "wrench", "tensions", "tip_position", "tip_rotation"):
            assert _same(getattr(fast[0], name), getattr(slow[0], name)), name
        for a, b in zip(fast[1:], slow[1:]):
            for x, y in zip(a if isinstance(a, (tuple, list)) else [a], b if isinstance(b, (tuple, list)) else [b]):
                assert _same(x, y)


def test_forward_syncs_the_data_and_is_skipped_when_current(pushed):
    twin = pushed
    twin.step(2)
    stale = twin.data.sensordata.copy()
    twin.truth()
    assert _same(twin.data.sensordata, stale)
    twin.forward()
    p, _ = twin.tip_pose()
    assert _same(twin.data.sensordata[:3], p) and not _same(twin.data.sensordata, stale)
    synced = twin._synced
    twin.forward()
    assert twin._synced is synced


@pytest.mark.parametrize("sigmas", [(0.2e-3, 5e-3, 0.01), (0.0, 0.0, 0.0), (1e-3, 0.3, 2.0), (0.0, 1e-13, 0.0)])
def test_lab_measure_draws_the_same_stream_as_three_normal_draws(sigmas):
    lab = Lab(position_noise=sigmas[0], orientation_noise=sigmas[1], tension_noise=sigmas[2],
              gauge_offset=(0.01, -0.02, 0.0), gauge_gain=(1.01, 0.99, 1.0), time_skew=1e-3, sample_period=1 / 120)
    ref = Lab(position_noise=sigmas[0], orientation_noise=sigmas[1], tension_noise=sigmas[2],
              gauge_offset=(0.01, -0.02, 0.0), gauge_gain=(1.01, 0.99, 1.0), time_skew=1e-3, sample_period=1 / 120)
    a, b = np.random.default_rng(11), np.random.default_rng(11)
    src = np.random.default_rng(5)
    for k in range(200):
        c, s = math.cos(0.01 * k), math.sin(0.01 * k)
        truth = TwinTruth(q=[0.01 * k, 0.2, 0.18], wrench=src.normal(size=6), tensions=5.0 + src.normal(size=3),
                          tip_position=src.normal(size=3), tip_rotation=[[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        got = lab.measure(a, k / 120, truth)
        p, r, t = _reference_measure(ref, b, k / 120, truth)
        assert _same(got.tip_position, p) and _same(got.tip_rotation, r) and _same(got.tensions, t)
    assert a.random() == b.random()   # the generators are left in the same state


def test_lab_noise_set_after_construction_is_used_and_checked():
    sigmas = (0.2e-3, 5e-3, 0.01)
    lab = Lab(position_noise=0.0, orientation_noise=0.0, tension_noise=0.0)
    lab.position_noise, lab.orientation_noise, lab.tension_noise = sigmas
    ref = Lab(position_noise=sigmas[0], orientation_noise=sigmas[1], tension_noise=sigmas[2])
    truth = TwinTruth(q=[0.1, 0.2, 0.18], wrench=np.zeros(6), tensions=[5.0, 4.0, 3.0], tip_position=[0.0, 0.0, 0.2],
                      tip_rotation=np.eye(3))
    got = lab.measure(np.random.default_rng(3), 0.0, truth)
    p, r, t = _reference_measure(ref, np.random.default_rng(3), 0.0, truth)
    assert _same(got.tip_position, p) and _same(got.tip_rotation, r) and _same(got.tensions, t)
    assert not _same(got.tensions, truth.tensions)
    for name, bad in (("position_noise", -1e-4), ("orientation_noise", math.nan), ("tension_noise", math.inf)):
        with pytest.raises(ValueError, match=name):
            setattr(lab, name, bad)
        with pytest.raises(ValueError, match=name):
            Lab(**{"position_noise": 0.0, "orientation_noise": 0.0, "tension_noise": 0.0, name: bad})


def test_trusted_truth_equals_the_validated_one_and_nan_is_named(pushed):
    twin = pushed
    twin.step(1)
    t = twin.truth()
    v = TwinTruth(q=t.q, wrench=t.wrench, tensions=t.tensions, tip_position=t.tip_position, tip_rotation=t.tip_rotation)
    for n in ("q", "wrench", "tensions", "tip_position", "tip_rotation"):
        assert _same(getattr(t, n), getattr(v, n)), n
    tw = Twin.from_robot("paper-3disc", friction=True, hanging_masses=(0.2, 0, 0))
    tw.step(2)
    tw.data.qpos[tw._axial_q[0]] = np.nan
    with pytest.raises(ValueError, match="truth.q"):
        tw.truth()
