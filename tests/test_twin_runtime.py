"""Twin runtime: determinism, lab noise and rate, truth, readouts, bad input, divergence."""

import math

import numpy as np
import pytest

from scenarios.experiments.lab import to_measurement
from twin import SimulationDiverged, Twin, TwinOptions
from twin.sensors import LabSample


def _push_later(twin, sample):
    if sample.time >= 0.1:
        twin.set_tip_wrench([0.5, 0.0, 0.0, 0.0, 0.0, 0.0])


class _Stacked:
    """The twin's samples as arrays: time, tip_position, ..., true_q, true_wrench, true_tensions."""

    def __init__(self, samples):
        for name in ("time", "tip_position", "tip_rotation", "tensions"):
            setattr(self, name, np.array([getattr(s, name) for s in samples]))
        for name in ("q", "wrench", "tensions"):
            setattr(self, f"true_{name}", np.array([getattr(s.truth, name) for s in samples]))


def _log(seed, **options):
    twin = Twin.from_robot("paper-7disc", hanging_masses=(0.5, 0, 0), seed=seed, **options)
    return _Stacked(twin.run(0.25, callback=_push_later))


def test_same_seed_gives_identical_measurements():
    a, b = _log(3), _log(3)
    for name in ("time", "tip_position", "tip_rotation", "tensions", "true_q", "true_wrench", "true_tensions"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    c = _log(4)
    assert np.array_equal(a.true_q, c.true_q)                   # the physics does not depend on the seed
    assert not np.array_equal(a.tip_position, c.tip_position)   # the noise does
    assert a.true_wrench[-1, 0] == 0.5 and a.true_wrench[0, 0] == 0.0


def test_reset_with_seed_replays_and_measuring_does_not_perturb():
    twin = Twin.from_robot("paper-7disc", hanging_masses=(0.5, 0, 0), seed=1)
    first = twin.run(0.1)
    twin.reset(seed=1)
    second = twin.run(0.1)
    assert [m.tip_position.tolist() for m in first] == [m.tip_position.tolist() for m in second]
    quiet = Twin.from_robot("paper-7disc", hanging_masses=(0.5, 0, 0), seed=1)
    quiet.step(round(0.1 / quiet.model.opt.timestep))
    assert np.array_equal(quiet.data.qpos, twin.data.qpos)


def test_mocap_rate_and_sample_times():
    twin = Twin.from_robot("paper-3disc", mocap_rate=120.0)
    samples = twin.run(0.5)
    t = np.array([s.time for s in samples])
    h = twin.model.opt.timestep
    assert len(t) == math.floor(0.5 * 120) + 1
    # sample k is taken at the first step at or after k/120 s
    assert np.all(t >= np.arange(len(t)) / 120 - 1e-12) and np.all(t < np.arange(len(t)) / 120 + h)
    assert twin.time == pytest.approx(0.5)
    assert all(isinstance(s, LabSample) and s.truth is not None for s in samples)


def test_noise_has_the_configured_spread():
    sp, so, st = 0.2e-3, 4e-3, 0.05
    twin = Twin.from_robot("paper-7disc", hanging_masses=(0.3, 0, 0), mocap_position_noise=sp,
                           mocap_orientation_noise=so, tension_noise=st, seed=7)
    twin.settle()
    ms = [twin.measure() for _ in range(3000)]
    truth = ms[0].truth
    dp = np.array([m.tip_position - truth.tip_position for m in ms])
    rot = np.array([truth.tip_rotation.T @ m.tip_rotation for m in ms])
    dw = np.stack([rot[:, 2, 1] - rot[:, 1, 2], rot[:, 0, 2] - rot[:, 2, 0], rot[:, 1, 0] - rot[:, 0, 1]], 1) / 2
    dt = np.array([m.tensions - truth.tensions for m in ms])
    # 3000·3 samples: the std estimate is good to ~1 %; 5 % leaves room
    assert dp.std() == pytest.approx(sp, rel=0.05) and abs(dp.mean()) < 4 * sp / math.sqrt(dp.size)
    assert dw.std() == pytest.approx(so, rel=0.05)
    assert dt.std() == pytest.approx(st, rel=0.05)
    for m in ms[:20]:
        assert m.tip_rotation.T @ m.tip_rotation == pytest.approx(np.eye(3), abs=1e-12)


def test_noise_free_lab_reads_the_truth_and_q_as_the_paper():
    twin = Twin.from_robot("paper-7disc", hanging_masses=(0.5, 0, 0), mocap_position_noise=0.0,
                           mocap_orientation_noise=0.0, tension_noise=0.0)
    twin.settle()
    m = to_measurement(twin.measure())   # q from the estimators' CC inverse, truth from the twin
    assert np.array_equal(m.tip_position, m.truth.tip_position)
    assert np.array_equal(m.tensions, m.truth.tensions)
    assert m.q_orientation[:2] == pytest.approx(m.truth.q[:2], abs=1e-12)   # same definition of β, γ
    # cable loading bends it nearly with constant curvature: the position-based fit is close
    assert m.q_position == pytest.approx(m.truth.q, rel=5e-3, abs=1e-9)
    z = m.truth.tip_rotation[:, 2]
    b, g = m.truth.q[:2]
    assert z == pytest.approx([math.sin(b) * math.cos(g), math.sin(b) * math.sin(g), math.cos(b)], abs=1e-12)


def test_truth_q_is_finite_and_gamma_zero_when_straight():
    twin = Twin.from_robot("paper-3disc")
    truth = twin.truth()
    assert truth.q.tolist() == [0.0, 0.0, twin.robot.length]
    m = to_measurement(twin.measure())
    assert np.all(np.isfinite(m.q_position)) and np.all(np.isfinite(m.q_orientation))


def test_readouts_are_consistent():
    twin = Twin.from_robot("paper-7disc", hanging_masses=(0.4, 0, 0))
    twin.settle()
    r, n_el = twin.robot, twin.layout.n_elements
    pts = twin.backbone_points()
    tip = twin.truth().tip_position
    assert pts.shape == (n_el + 2, 3) and np.array_equal(pts[0], np.zeros(3)) and pts[-1] == pytest.approx(tip)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert seg.sum() == pytest.approx(twin.truth().q[2], rel=1e-3)       # polygon ≈ arc length Lc
    pos, rot = twin.disc_poses()
    assert pos.shape == (r.n_discs, 3) and rot.shape == (r.n_discs, 3, 3) and pos[-1] == pytest.approx(tip)
    paths = twin.cable_paths()
    assert len(paths) == 3 and all(p.shape == (r.n_discs + 1, 3) for p in paths)
    for j, p in enumerate(paths):
        a = 2 * math.pi * j / 3
        assert np.linalg.norm(p[-1] - tip) == pytest.approx(r.pitch_radius, rel=1e-9)   # anchor on the end disc
        assert p[1] == pytest.approx([r.pitch_radius * math.cos(a), r.pitch_radius * math.sin(a), 0.0])
        assert p[0][2] < 0.0                                                              # the weight hangs below
    # cable 1 is pulled in by the bend: its weight hangs lower than the slack cables' hooks
    assert paths[0][0][2] < paths[1][0][2]


@pytest.mark.parametrize("field, value", [
    ("elements_per_section", 0), ("elements_per_section", 2.5), ("timestep", 0.01), ("timestep", 0.0),
    ("material", "steel"), ("mocap_rate", 0.0), ("mocap_rate", 1e4), ("mocap_position_noise", -1e-3),
    ("mocap_orientation_noise", float("nan")), ("tension_noise", -0.1), ("hanging_masses", (1.0, 2.0)),
    ("hanging_masses", (0.0, 0.0, 11.0)), ("seed", -1), ("friction", "yes"), ("max_tension", 0.0),
    ("armature_time", -1.0), ("no_such_option", 1)])
def test_bad_option_is_a_value_error_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        Twin.from_robot("paper-3disc", **{field: value})


def test_hysteresis_needs_a_nonlinear_material():
    with pytest.raises(ValueError, match="hysteresis"):
        TwinOptions(hysteresis=True)
    assert TwinOptions(hysteresis=True, material="eq44").hysteresis


def test_bad_inputs_at_the_api_boundary():
    twin = Twin.from_robot("paper-3disc")
    for call, arg, name in ((twin.set_tensions, [-1.0, 0, 0], "tensions"),
                            (twin.set_tensions, [0, 0, 51.0], "tensions"),
                            (twin.set_tensions, [1.0, 2.0], "tensions"), (twin.set_tip_wrench, [np.nan] * 6, "wrench"),
                            (twin.set_hanging_masses, [0, -0.1, 0], "hanging_masses"), (twin.step, 0, "n"),
                            (twin.run, -1.0, "duration"), (twin.reset, -2, "seed")):
        with pytest.raises(ValueError, match=name):
            call(arg)
    with pytest.raises(ValueError, match="robot"):
        Twin.from_robot("paper-99disc")


def test_divergence_names_time_and_joint():
    twin = Twin.from_robot("paper-7disc", armature_time=0.0)   # hinges without armature: unstable at 2 ms
    twin.set_tensions([5.0, 0.0, 0.0])
    with pytest.raises(SimulationDiverged) as err:
        twin.step(1000)
    e = err.value
    assert 0.0 < e.time < 1000 * twin.model.opt.timestep
    assert e.joint in {twin.model.joint(i).name for i in range(twin.model.njnt)}
    assert e.warning.startswith("mjWARN_") and f"{e.time:.6f}" in str(e) and e.joint in str(e)


def test_changing_weights_mid_run_keeps_the_state():
    twin = Twin.from_robot("paper-7disc", hanging_masses=(0.5, 0, 0))
    twin.settle()
    q = twin.data.qpos.copy()
    twin.set_hanging_masses([0.8, 0.0, 0.0])
    assert np.array_equal(twin.data.qpos, q) and twin.hanging_masses.tolist() == [0.8, 0.0, 0.0]
    twin.settle()
    fresh = Twin.from_robot("paper-7disc", hanging_masses=(0.8, 0, 0))
    fresh.settle()
    assert twin.truth().q == pytest.approx(fresh.truth().q, rel=1e-6)
