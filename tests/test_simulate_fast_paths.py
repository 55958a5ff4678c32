"""The simulate stage's fast paths against their general forms (the per-sample push, wrench and frame;
the lab-sample loop in compiled blocks against the per-sample loop), and the cable kernel's hole wrap
angles against numpy."""

import math

import mujoco
import numpy as np
import pytest

from models import load_robot
from scenarios.experiments import push_pipeline, x_push
from scenarios.io.config import load_config
from scenarios.io.results import Frame
from twin import SimulationDiverged, Twin, lab_run
from twin.cable_kernel import _tendon_jacobians
from twin.lab_kernel import PUSH_RAMP, PUSH_STEP, push_magnitude
from twin.lab_run import TipPush
from twin.sensors import Lab, TwinTruth, bend_from_rotation, bends_from_rotations, rotation_of, rotations_of


@pytest.fixture(scope="module")
def bent_twin():
    tw = Twin.from_robot("paper-7disc", friction=True, hanging_masses=(0.2, 0.0, 0.0), seed=3)
    tw.set_tensions([2.0, 0.0, 0.5])
    tw.set_tip_wrench([0.3, -0.2, 0.0, 0.0, 0.0, 0.0])
    tw.step(150)
    return tw


@pytest.mark.parametrize("profile", ["ramp", "step", "sine", "impact"])
@pytest.mark.parametrize("unload", [False, True])
def test_push_at_is_push_profile_bit_for_bit(profile, unload):
    config = load_config(x_push.CONFIG, None, {"push_profile": profile, "unload": unload, "ramp_s": 0.7,
                                               "hold_s": 0.3, "preroll_s": 0.2})
    t = np.concatenate([np.linspace(-0.5, 3.0, 3001), [0.2, 0.9, 1.2, 1.9, 0.2 + 1e-17]])
    t = np.concatenate([t, t + 0.5 / config.mocap_rate])
    expected = push_pipeline.push_profile(config, t)
    got = np.array([push_pipeline.push_at(config, float(x)) for x in t])
    assert np.array_equal(got, expected)
    assert all(type(push_pipeline.push_at(config, float(x))) is float for x in t[:5])


def test_wrench_fast_path_equals_the_checked_path(bent_twin):
    tw = bent_twin
    w = np.array([0.25, -1.5, 3.0, 1e-3, 0.0, -2e-3])
    tw.set_tip_wrench(w)
    fast = tw.disc_wrenches.copy(), tw.data.xfrc_applied.copy()
    tw.set_tip_wrench(w.tolist())                        # a list: the checked path
    assert np.array_equal(tw.disc_wrenches, fast[0]) and np.array_equal(tw.data.xfrc_applied, fast[1])
    w[0] = 9.0                                           # the twin keeps its own copy
    assert tw.disc_wrenches[-1, 0] == 0.25
    for bad in (np.array([np.nan, 0, 0, 0, 0, 0]), np.array([np.inf, 0, 0, 0, 0, 0]),
                np.array([0, 0, 1001.0, 0, 0, 0]), np.zeros(5)):
        with pytest.raises(ValueError, match="wrench"):
            tw.set_tip_wrench(bad)
    assert np.array_equal(tw.disc_wrenches, fast[0])
    tw.set_tip_wrench(np.zeros(6))


def test_frame_from_twin_equals_the_checked_constructor(bent_twin):
    tw = bent_twin
    origin, force = np.array([0.0, 0.0, 0.3]), np.array([0.1, 0.0, 0.0])
    fast = Frame.from_twin(tw, forces={"true": (origin, force)})
    p, r = tw.tip_pose()
    centers, rotations = tw.disc_poses()
    ref = Frame(time=tw.time, backbone=tw.backbone_points(), disc_centers=centers, disc_rotations=rotations,
                cables=tw.cable_paths(), tip_position=p, tip_rotation=r, forces={"true": (origin, force)})
    assert type(fast.time) is float and fast.time == ref.time and fast.streamed is None
    for name in ("backbone", "disc_centers", "disc_rotations", "tip_position", "tip_rotation"):
        a, b = getattr(fast, name), getattr(ref, name)
        assert a.dtype == b.dtype == np.float64 and np.array_equal(a, b), name
    assert len(fast.cables) == 3 and all(np.array_equal(a, b) for a, b in zip(fast.cables, ref.cables))
    assert fast.forces.keys() == ref.forces.keys()
    assert all(np.array_equal(a, b) for a, b in zip(fast.forces["true"], ref.forces["true"]))
    with pytest.raises(ValueError, match="forces"):
        Frame.from_twin(tw, forces={"true": (origin, np.zeros(2))})
    tw.forward()                                         # the geometry from the twin's own data now
    assert tw._posed() is tw.data
    _same_geometry(tw)


def _same_geometry(tw):
    """Twin.geometry() (compiled) equals the per-item readouts (numpy), read after it."""
    geometry = tw.geometry()
    p, r = tw.tip_pose()
    centers, rotations = tw.disc_poses()
    for name, ref_value in (("tip_position", p), ("tip_rotation", r), ("backbone", tw.backbone_points()),
                            ("disc_centers", centers), ("disc_rotations", rotations)):
        assert np.array_equal(geometry[name], ref_value) and geometry[name].shape == ref_value.shape, name
    assert len(geometry["cables"]) == 3
    assert all(np.array_equal(a, b) and a.shape == b.shape for a, b in zip(geometry["cables"], tw.cable_paths()))


def test_geometry_on_the_posed_readout_copy_equals_the_per_item_readouts():
    """The frame's case (the readout copy posed at this qpos by a sample, tendons not yet): one compiled
    call; a qpos written since falls back to posing the copy again; the tendons are computed once."""
    tw = Twin.from_robot("paper-7disc", material="niti", friction=True, hanging_masses=(0.3, 0.0, 0.1), seed=2)
    tw.set_tensions([1.5, 0.0, 0.4])
    tw.step(120)
    tw.truth()                                           # poses the copy (no tendons)
    assert tw._synced is None and tw._view_key[0] == tw.data.time and not tw._view_key[2]
    _same_geometry(tw)
    assert tw._view_key[2]
    _same_geometry(tw)                                   # tendons already there
    tw.truth()
    tw.data.qpos[3] += 1e-4                              # a direct write: the copy is posed again
    _same_geometry(tw)
    assert np.array_equal(tw._view_key[1], tw.data.qpos)


def test_hole_wrap_angles_are_the_turns_of_the_route(bent_twin):
    """η_k = angle between segment k − 1 (the vertical entry for k = 0) and segment k, from the
    site positions in numpy (the Jacobians: tests/test_twin_friction.py)."""
    tw = bent_twin
    m, c = tw.model, tw._cables
    d = mujoco.MjData(m)
    d.qpos[:] = tw.data.qpos
    mujoco.mj_forward(m, d)
    n, nv = c.route.shape[1] - 1, m.nv
    jac, wraps = np.zeros((3, n, nv)), np.zeros((3, n))
    _tendon_jacobians(d.site_xpos, c.route, c._nanc, d.cdof, d.subtree_com[c._root], n, jac, wraps, np.empty(nv))
    u = np.diff(d.site_xpos[c.route], axis=1)
    u /= np.linalg.norm(u, axis=2, keepdims=True)
    prev = np.concatenate([np.broadcast_to([0.0, 0.0, 1.0], (3, 1, 3)), u[:, :-1]], axis=1)
    expected = np.arccos(np.clip(np.sum(prev * u, axis=2), -1.0, 1.0))
    np.testing.assert_allclose(wraps, expected, rtol=0, atol=1e-12)
    assert wraps.max() > 1e-3 and math.isfinite(wraps.sum())


# ---- the lab-sample loop in compiled blocks (twin/lab_run.py, twin/lab_kernel.py) ----------------

_RECORD_FIELDS = ("time", "tip_position", "tip_rotation", "tensions", "true_q", "true_wrench", "true_tensions",
                  "true_tip_position", "true_tip_rotation")


def _pushed_pair(**options):
    """Two identical settled twins (as-built seed 0: gauge skew, gain and offset) and a push on them."""
    pair = [Twin.from_robot("paper-7disc", as_built=0, hanging_masses=(0.5, 0.0, 0.0), seed=5, **options)
            for _ in range(2)]
    for tw in pair:
        tw.settle()
    push = TipPush(direction=(0.6, 0.8, 0.0), force_max=1.5, ramp_s=0.25, hold_s=0.05, unload=True,
                   origin=pair[0].time, lead=0.5 / pair[0].options.mocap_rate, start=0.05)
    return pair, push


def _same_run(a, b, rec_a, rec_b):
    assert len(rec_a) == len(rec_b) > 0
    for name in _RECORD_FIELDS:
        assert np.array_equal(getattr(rec_a, name), getattr(rec_b, name)), name
    assert a.time == b.time and a.steps_taken == b.steps_taken
    for name in ("qpos", "qvel", "xfrc_applied", "qacc_warmstart"):
        assert np.array_equal(getattr(a.data, name), getattr(b.data, name)), name
    assert np.array_equal(a.disc_wrenches, b.disc_wrenches)
    assert a._next_sample == b._next_sample
    assert a._lab._last[0] == b._lab._last[0] and np.array_equal(a._lab._last[1], b._lab._last[1])
    assert np.array_equal(a.rng.standard_normal(4), b.rng.standard_normal(4))   # the same stream position


@pytest.mark.parametrize("rows, options", [(512, {"material": "niti", "friction": True}),
                                           (7, {"material": "niti", "friction": True}),
                                           (512, {"material": "niti", "friction": False}),
                                           (7, {"material": "linear", "friction": False})])
def test_compiled_blocks_equal_the_per_sample_loop(monkeypatch, rows, options):
    """The compiled step with friction (the loop integrates itself) and without (mj_step2, the weight's
    slack check): blocks ending at every 5th sample's slot and at the noise draws (7 rows: many
    draws) give the reference loop's record and twin state bit for bit."""
    monkeypatch.setattr(lab_run, "NOISE_ROWS", rows)
    (fast, ref), push = _pushed_pair(**options)
    assert lab_run._compiled(fast)
    period = 1.0 / fast.options.mocap_rate
    slots = {"next": -math.inf}
    blocks = []

    def block_end():
        return slots["next"], 1e-12

    def on_block(tw, record, start, stop):
        blocks.append((start, stop))
        slots["next"] = tw.time - push.origin + 4.5 * period
        assert len(record) == stop and tw.time == record.time[stop - 1]
    rec_fast = fast.run_push(0.4, push, block_end=block_end, on_block=on_block)
    rec_ref = lab_run.run_push_reference(ref, 0.4, push)
    _same_run(fast, ref, rec_fast, rec_ref)
    assert np.all(np.diff(rec_fast.time) > 0.0)
    assert blocks[0] == (0, 1) and all(b[0] == a[1] for a, b in zip(blocks, blocks[1:]))
    assert max(b - a for a, b in blocks) <= min(5, rows) and blocks[-1][1] == len(rec_fast)
    assert rec_fast.true_wrench[:, :3].max() > 1.0   # the push was on


def test_a_continued_run_and_a_changed_input_between_runs_stay_bit_for_bit():
    """Two pushed runs in a row (the gauge skew over the seam, the sample count) and a tension set in
    between (the gauge is then not the last step's: compiled only when the first sample takes steps)."""
    (fast, ref), push = _pushed_pair(material="niti", friction=True)
    for duration, tension in ((0.15, None), (0.1, 1.0), (0.12, None)):
        if tension is not None:
            fast.set_tensions([0.0, tension, 0.0])
            ref.set_tensions([0.0, tension, 0.0])
        _same_run(fast, ref, fast.run_push(duration, push), lab_run.run_push_reference(ref, duration, push))
    fast.step(1)
    ref.step(1)
    fast.set_tensions([0.5, 0.0, 0.0])
    ref.set_tensions([0.5, 0.0, 0.0])
    _same_run(fast, ref, fast.run_push(0.05, push), lab_run.run_push_reference(ref, 0.05, push))


def test_the_per_sample_loop_where_the_compiled_one_does_not_apply(monkeypatch):
    """The paper's eq 46 law (moments from Python every step) and a first sample due before any step
    with the gauge not from a step (a fresh twin at t = 0): the reference loop, the same numbers."""
    blocks = []
    block = lab_run.lab_block
    monkeypatch.setattr(lab_run, "lab_block", lambda *a: blocks.append(1) or block(*a))
    (fast, ref), push = _pushed_pair(material="eq46", friction=True)
    assert not lab_run._compiled(fast)
    _same_run(fast, ref, fast.run_push(0.1, push), lab_run.run_push_reference(ref, 0.1, push))
    fresh = [Twin.from_robot("paper-7disc", friction=True, hanging_masses=(0.5, 0.0, 0.0), seed=1) for _ in range(2)]
    assert lab_run._compiled(fresh[0]) and not fresh[0]._gauge_fresh and fresh[0].time == 0.0
    _same_run(*fresh, fresh[0].run_push(0.05, push), lab_run.run_push_reference(fresh[1], 0.05, push))
    assert blocks == []
    _same_run(*fresh, fresh[0].run_push(0.05, push), lab_run.run_push_reference(fresh[1], 0.05, push))
    assert blocks                                        # now the gauge is the last step's


@pytest.mark.parametrize("profile", ["ramp", "step"])
def test_simulate_in_blocks_equals_the_per_sample_callback(monkeypatch, profile):
    """push_pipeline.simulate: the compiled blocks against the Twin.run callback path (push_at per
    sample), log, frames and time base bit for bit."""
    config = load_config(x_push.CONFIG, None, {"push_profile": profile, "unload": True, "ramp_s": 0.2,
                                               "hold_s": 0.1, "preroll_s": 0.1})
    robot = load_robot("paper-7disc")
    fast = push_pipeline.simulate(config, robot=robot, seed=2)
    monkeypatch.setattr(TipPush, "PROFILES", ())
    slow = push_pipeline.simulate(config, robot=robot, seed=2)
    for name in _RECORD_FIELDS:
        assert np.array_equal(getattr(fast.log, name), getattr(slow.log, name)), name
    assert np.array_equal(fast.t, slow.t) and len(fast.frames) == len(slow.frames) > 5
    for a, b in zip(fast.frames, slow.frames):
        assert a.time == b.time
        for name in ("backbone", "disc_centers", "disc_rotations", "tip_position", "tip_rotation"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
        assert all(np.array_equal(x, y) for x, y in zip(a.cables, b.cables))
        assert all(np.array_equal(x, y) for x, y in zip(a.forces["true"], b.forces["true"]))


def test_a_divergence_in_a_block_is_named_as_by_the_step(monkeypatch):
    """Hinges without armature blow up at 2 ms (tests/test_twin_runtime.py): the compiled block hands
    the failure to the per-sample replay, which names the same step, warning and joint."""
    def diverging():
        tw = Twin.from_robot("paper-7disc", armature_time=0.0, friction=True, hanging_masses=(0.3, 0.0, 0.0))
        tw.set_tensions([5.0, 0.0, 0.0])
        tw.step(1)
        return tw
    push = TipPush(direction=(1.0, 0.0, 0.0), force_max=0.5, ramp_s=1.0)
    replays = []
    replay = lab_run._replay
    monkeypatch.setattr(lab_run, "_replay", lambda *a: replays.append(a[-1]) or replay(*a))
    errors, steps = [], []
    for run in (lambda tw: tw.run_push(2.0, push), lambda tw: lab_run.run_push_reference(tw, 2.0, push)):
        tw = diverging()
        with pytest.raises(SimulationDiverged) as err:
            run(tw)
        errors.append(err.value)
        steps.append(tw.steps_taken)
    assert (errors[0].time, errors[0].warning, errors[0].joint) == (errors[1].time, errors[1].warning,
                                                                    errors[1].joint)
    assert steps[0] == steps[1]   # the block's steps are counted once: by the replay
    assert str(errors[0]) == str(errors[1]) and replays == [lab_run.DIVERGED]


def test_a_failure_after_earlier_blocks_replays_from_the_draw_start(monkeypatch):
    """The checkpoint is taken once per noise draw: a block failing after others of its draw sends
    the twin back to the draw's start and replays every sample up to the failing one (steps counted
    once, the next sample left at the failing block's start), as the per-sample loop would have run them."""
    (fast, ref), push = _pushed_pair(material="niti", friction=True)
    block, blocks = lab_run.lab_block, []

    def failing(*args):   # the third block reports a divergence after its samples
        t = block(*args)
        blocks.append(int(args[-2][0]))
        if len(blocks) == 3:
            args[-2][2] = lab_run.DIVERGED
        return t
    monkeypatch.setattr(lab_run, "lab_block", failing)
    period = 1.0 / fast.options.mocap_rate
    slots = {"next": -math.inf}

    def on_block(tw, record, start, stop):
        slots["next"] = tw.time - push.origin + 2.5 * period
    with pytest.raises(SimulationDiverged, match="not reproduced on replay"):
        fast.run_push(0.4, push, block_end=lambda: (slots["next"], 1e-12), on_block=on_block)
    assert blocks[0] == 1 and blocks[1] > 1
    samples = sum(blocks) + 1                           # the replay's: up to the sample after the third block
    h = ref.model.opt.timestep
    _, _, due_step = lab_run.sample_schedule(ref, 0.0)
    for k in range(samples):
        due, now = due_step(k + ref._next_sample), round(ref.time / h)
        if due > now:
            ref._step(due - now)
        ref.truth()
        lab_run._set_push(ref, push, ref.time)
    assert fast.time == ref.time and fast.steps_taken == ref.steps_taken
    for name in ("qpos", "qvel", "xfrc_applied"):
        assert np.array_equal(getattr(fast.data, name), getattr(ref.data, name)), name
    assert fast._next_sample == ref._next_sample + blocks[0] + blocks[1]   # the failing block's first sample


@pytest.mark.parametrize("profile", ["ramp", "step"])
@pytest.mark.parametrize("unload", [False, True])
def test_push_magnitude_is_push_profile_bit_for_bit(profile, unload):
    config = load_config(x_push.CONFIG, None, {"push_profile": profile, "unload": unload, "ramp_s": 0.7,
                                               "hold_s": 0.3, "preroll_s": 0.2})
    t = np.concatenate([np.linspace(-0.5, 3.0, 3001), [0.2, 0.9, 1.2, 1.9, 0.2 + 1e-17, 0.2 - 1e-17]])
    kind = PUSH_STEP if profile == "step" else PUSH_RAMP
    got = [push_magnitude(kind, float(x) - 0.2, 1.5, 0.7, 0.3, unload) for x in t]
    assert np.array_equal(np.array(got), push_pipeline.push_profile(config, t))
    assert math.copysign(1.0, push_magnitude(PUSH_RAMP, -0.0, 1.5, 0.7, 0.3, False)) == -1.0   # as max/min


def test_block_noise_is_the_per_sample_noise():
    """Lab.noise_block (n draws at once, vectorised rotations) against n calls of Lab.measure."""
    lab = Lab(position_noise=2e-4, orientation_noise=5e-3, tension_noise=0.01)
    truth = TwinTruth(q=np.zeros(3), wrench=np.zeros(6), tensions=np.ones(3), tip_position=np.zeros(3),
                      tip_rotation=np.eye(3))
    a, b = np.random.default_rng(9), np.random.default_rng(9)
    samples = [lab.measure(a, 0.01 * k, truth) for k in range(300)]
    noise, rot = lab.noise_block(b, 300)
    assert np.array_equal(noise[:, :3], np.array([s.tip_position for s in samples]))
    assert np.array_equal(rot, np.array([s.tip_rotation for s in samples]))
    assert np.array_equal(a.standard_normal(3), b.standard_normal(3))
    w = np.random.default_rng(1).normal(0.0, 0.3, (500, 3))
    w[::7] = 0.0
    assert np.array_equal(rotations_of(w), np.array([rotation_of(x.copy()) for x in w]))
    r = rotations_of(w)
    beta, gamma = bends_from_rotations(r)
    assert np.array_equal(np.stack([beta, gamma], 1), np.array([bend_from_rotation(x) for x in r]))


def test_tip_push_checks_its_fields():
    for field_, value in (("direction", (2.0, 0.0, 0.0)), ("force_max", 1e4), ("ramp_s", 0.0),
                          ("profile", "sine"), ("unload", 1), ("origin", math.nan)):
        with pytest.raises(ValueError, match=field_):
            TipPush(**{"direction": (1.0, 0.0, 0.0), "force_max": 1.0, "ramp_s": 1.0, field_: value})


def test_the_record_read_copied_or_pickled_during_a_run_has_the_derived_columns():
    """Within a noise draw the compiled blocks leave β, γ, Lc and the measured orientation to be derived
    on the record's first read: a read, a deep copy and a pickle taken in on_block (mid-draw) equal the
    reference loop's rows so far."""
    import copy
    import pickle

    (fast, ref), push = _pushed_pair(material="niti", friction=True)
    period = 1.0 / fast.options.mocap_rate
    slots = {"next": -math.inf}
    taken = []

    def block_end():                                    # blocks of ~4 samples, as x-push's frame slots
        return slots["next"], 1e-12

    def on_block(tw, record, start, stop):
        slots["next"] = tw.time - push.origin + 3.5 * period
        if len(taken) < 6 and start > 0:
            taken.append((stop, copy.deepcopy(record), pickle.loads(pickle.dumps(record)), record.true_q.copy()))
    fast.run_push(0.2, push, block_end=block_end, on_block=on_block)
    rec_ref = lab_run.run_push_reference(ref, 0.2, push)
    assert len(taken) == 6
    for stop, copied, unpickled, read in taken:
        for rec in (copied, unpickled):
            assert len(rec) == stop and rec._pending is None
            for name in ("true_q", "tip_rotation", "time", "tensions"):
                assert np.array_equal(getattr(rec, name), getattr(rec_ref, name)[:stop]), name
        assert np.array_equal(read, rec_ref.true_q[:stop])
