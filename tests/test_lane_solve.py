"""The lane solve (twin/lane_solve.py) is ``mujoco.mj_solveM`` bit for bit, several vectors at once."""

import mujoco
import numpy as np
import pytest

from twin import Twin
from twin.lane_solve import LANES, solve_lanes

# a tree with branches, simple dofs (a slide on the world: rownnz 1), a free body and a ball joint
_BRANCHED = """
<mujoco>
  <worldbody>
    <body name="slider"><joint type="slide" axis="1 0 0"/><geom size="0.1" mass="0.7"/></body>
    <body name="free" pos="0 1 0"><freejoint/><geom type="box" size="0.1 0.2 0.3" mass="1.3"/></body>
    <body name="a" pos="0 0 1">
      <joint type="hinge" axis="0 1 0"/><geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.05"/>
      <body name="b" pos="0.3 0 0">
        <joint type="ball"/><geom type="capsule" fromto="0 0 0 0.3 0 0.1" size="0.04"/>
        <body name="c" pos="0.3 0 0.1"><joint type="hinge" axis="1 0 0"/><geom size="0.05"/></body>
      </body>
      <body name="d" pos="0 0 -0.2"><joint type="slide" axis="0 0 1"/><geom size="0.05"/></body>
    </body>
  </worldbody>
</mujoco>
"""


def _in_lanes(y):
    """(n, nv) → (blocks, nv, LANES), vector c in block c // LANES, lane c % LANES."""
    n, nv = y.shape
    x = np.zeros(((n + LANES - 1) // LANES, nv, LANES))
    for c in range(n):
        x[c // LANES, :, c % LANES] = y[c]
    return x


def _out_of_lanes(x, n):
    return np.array([x[c // LANES, :, c % LANES] for c in range(n)])


def _right_hand_sides(rng, n, nv, trial):
    y = rng.normal(size=(n, nv)) * 10.0 ** rng.integers(-8, 8, size=(n, 1))
    if trial % 3 == 0:                                  # the cable Jacobians' leading zeros
        y[:, :rng.integers(0, nv)] = 0.0
    if trial % 5 == 0:
        y[rng.integers(0, n)] = 0.0
    if trial % 7 == 0:                                  # signed zeros: the x_i = 0 skip decides their sign
        y[rng.integers(0, n), rng.integers(0, nv, 4)] = -0.0
    if trial % 11 == 0:                                 # only ±0: the partial sums' start decides the sign
        y[rng.integers(0, n)] = np.where(rng.random(nv) < 0.5, 0.0, -0.0)
    return y


def _check(model, data, rng, trials=300):
    for trial in range(trials):
        n = int(rng.integers(1, 3 * LANES + 2))
        y = _right_hand_sides(rng, n, model.nv, trial)
        ref = np.zeros_like(y)
        mujoco.mj_solveM(model, data, ref, y)
        x = _in_lanes(y)
        solve_lanes(x, data.qLD, data.qLDiagInv, model.M_rownnz, model.M_rowadr, model.M_colind)
        got = _out_of_lanes(x, n)
        assert np.array_equal(got.view(np.int64), ref.view(np.int64)), f"trial {trial}: {n} vectors differ"


@pytest.mark.parametrize("preset", ["paper-7disc", "paper-3disc"])
def test_lane_solve_is_mj_solveM_on_the_twin_factor_of_m_plus_h_d(preset):
    twin = Twin.from_robot(preset, friction=True, hanging_masses=(0.3, 0.0, 0.1))
    twin.set_tip_wrench(np.array([0.8, -0.3, 0.0, 0.0, 0.0, 0.0]))
    twin.step(200)                                      # a bent pose
    m, d = twin.model, twin.data
    mujoco.mj_forward(m, d)
    rng = np.random.default_rng(7)
    _check(m, d, rng)                                   # the factor of M
    diag = m.M_rowadr + m.M_rownnz - 1                  # the factor of H = M + h·D, as the cable rows solve it
    d.M[diag] += m.opt.timestep * m.dof_damping
    mujoco.mj_factorM(m, d)
    _check(m, d, rng)


def test_lane_solve_is_mj_solveM_on_a_branched_tree_with_simple_dofs():
    m = mujoco.MjModel.from_xml_string(_BRANCHED)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    assert np.any(m.M_rownnz == 1) and m.nv == 13
    for _ in range(5):
        d.qpos[:] = rng.normal(size=m.nq)
        mujoco.mj_normalizeQuat(m, d.qpos)
        mujoco.mj_forward(m, d)
        _check(m, d, rng, trials=100)


def test_lane_solve_lets_nan_through_like_mujoco():
    m = mujoco.MjModel.from_xml_string(_BRANCHED)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    y = np.ones((3, m.nv))
    y[1, 5] = np.nan
    ref = np.zeros_like(y)
    mujoco.mj_solveM(m, d, ref, y)
    x = _in_lanes(y)
    solve_lanes(x, d.qLD, d.qLDiagInv, m.M_rownnz, m.M_rowadr, m.M_colind)
    got = _out_of_lanes(x, 3)
    assert np.array_equal(np.isnan(got), np.isnan(ref)) and np.array_equal(got[~np.isnan(got)], ref[~np.isnan(ref)])
