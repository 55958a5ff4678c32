"""The simulate stage's per-sample fast paths against their general forms, and the cable kernel's
hole wrap angles against numpy."""

import math

import mujoco
import numpy as np
import pytest

from scenarios.experiments import push_pipeline, x_push
from scenarios.io.config import load_config
from scenarios.io.results import Frame
from twin import Twin
from twin.cable_kernel import _tendon_jacobians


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
