"""3D elasticity of the twin: ball-joint torques, energy, and statics against a Kirchhoff rod.

References: finite differences of the elastic energy V(φ) = ½ φᵀ diag(k_b, k_b, k_t) φ,
conservation of energy in an undamped run, the rod boundary-value solve of
``rod_reference.py`` (scipy ``solve_bvp``), and the robot's three-fold symmetry.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from rod_reference import solve_rod

from twin import Twin
from twin.elastic import elastic_energy, rotation_vectors

ROBOT = "paper-7disc"
ROD = {"secondary_backbones": False, "disc_mass": 0.0, "gravity_on_robot": True}   # a plain NiTi rod


def _phi(twin: Twin, qpos: np.ndarray) -> np.ndarray:
    out = np.zeros((twin.layout.n_elements, 3))
    rotation_vectors(qpos, twin._ball_q, out)
    return out


def _potential(twin: Twin, qpos: np.ndarray) -> float:
    """Elastic energy, J: ball joints (bending and torsion) plus the axial springs."""
    lay = twin.layout
    axial = 0.5 * lay.axial_stiffness * float(np.sum(qpos[twin._axial_q] ** 2))
    return elastic_energy(_phi(twin, qpos), lay.bending_stiffness, lay.torsion_stiffness) + axial


def _random_pose(twin: Twin, rng, angle: float) -> None:
    for adr in twin._ball_q:
        v = rng.normal(size=3)
        v *= angle * rng.uniform(0.3, 1.0) / np.linalg.norm(v)
        mujoco.mju_axisAngle2Quat(twin.data.qpos[adr:adr + 4], v / np.linalg.norm(v), np.linalg.norm(v))
    twin.data.qpos[twin._axial_q] = rng.normal(scale=1e-6, size=len(twin._axial_q))


def _elastic_force(twin: Twin) -> np.ndarray:
    """Generalized elastic force (nv,): MuJoCo's springs plus the twin's applied torques."""
    m, d = twin.model, twin.data
    d.qfrc_applied[:] = 0.0
    twin._elastic_torques()
    mujoco.mj_forward(m, d)
    return d.qfrc_spring + d.qfrc_applied


@pytest.mark.parametrize("angle", [0.05, 0.6, 1.5])
def test_ball_torques_are_the_gradient_of_the_energy(angle):
    """τ = −∂V/∂ε along every DOF, ε the MuJoCo DOF displacement (mj_integratePos), central FD."""
    twin = Twin.from_robot(ROBOT)
    m, rng = twin.model, np.random.default_rng(3)
    _random_pose(twin, rng, angle)
    tau = _elastic_force(twin)
    q0, eps = twin.data.qpos.copy(), 1e-6
    fd = np.zeros(m.nv)
    for i in range(m.nv):
        dv = np.zeros(m.nv)
        dv[i] = eps
        plus, minus = q0.copy(), q0.copy()
        mujoco.mj_integratePos(m, plus, dv, 1.0)
        mujoco.mj_integratePos(m, minus, dv, -1.0)
        fd[i] = -(_potential(twin, plus) - _potential(twin, minus)) / (2 * eps)
    rot = twin._rot_v
    scale = np.max(np.abs(fd[rot]))
    assert np.max(np.abs(tau[rot] - fd[rot])) < 1e-6 * scale
    assert np.max(np.abs(tau[twin._axial_v] - fd[twin._axial_v])) < 1e-6 * np.max(np.abs(fd[twin._axial_v]))
    # the naive −K·φ (no Jacobian of log) is off by O(φ²·(k_t − k_b)): the test sees it
    phi = _phi(twin, q0)
    lay = twin.layout
    naive = -phi * np.array([lay.bending_stiffness, lay.bending_stiffness, lay.torsion_stiffness])
    if angle > 0.5:
        assert np.max(np.abs(naive.ravel() - fd[rot])) > 1e-3 * scale


class _QuarticBending:
    """A conservative stand-in for the NiTi law: ΔV = c/4·|θ|⁴ per joint, correction −c·|θ|²·θ."""

    def __init__(self, c: float) -> None:
        self.c = c

    def correction(self, theta: np.ndarray) -> np.ndarray:
        return -self.c * np.sum(theta**2, axis=1, keepdims=True) * theta

    def energy(self, theta: np.ndarray) -> float:
        return 0.25 * self.c * float(np.sum(np.sum(theta**2, axis=1) ** 2))


def test_bending_moments_on_phi_perp_are_mapped_exactly():
    """A law's moments on θ = φ⊥ (material interface) reach the ball DOFs as −∂(V + ΔV)/∂ε."""
    twin = Twin.from_robot(ROBOT)
    law = _QuarticBending(c=50.0 * twin.layout.bending_stiffness)
    twin._material = law
    m, rng = twin.model, np.random.default_rng(11)
    _random_pose(twin, rng, 0.4)
    tau = _elastic_force(twin)
    q0, eps = twin.data.qpos.copy(), 1e-6

    def total(q):
        return _potential(twin, q) + law.energy(_phi(twin, q)[:, :2])

    fd = np.zeros(m.nv)
    for i in twin._rot_v:
        dv = np.zeros(m.nv)
        dv[i] = eps
        plus, minus = q0.copy(), q0.copy()
        mujoco.mj_integratePos(m, plus, dv, 1.0)
        mujoco.mj_integratePos(m, minus, dv, -1.0)
        fd[i] = -(total(plus) - total(minus)) / (2 * eps)
    rot = twin._rot_v
    assert np.max(np.abs(tau[rot] - fd[rot])) < 1e-6 * np.max(np.abs(fd[rot]))


def test_undamped_chain_conserves_energy():
    """No damping, no gravity, no load: kinetic + elastic energy constant (symplectic Euler, h = 10 µs)."""
    twin = Twin.from_robot(ROBOT, timestep=1e-5, damping_time=0.0, axial_damping_time=0.0, mocap_rate=100.0)
    m, d = twin.model, twin.data
    _random_pose(twin, np.random.default_rng(5), 0.3)
    mujoco.mj_forward(m, d)

    def kinetic() -> float:
        mujoco.mj_forward(m, d)
        mv = np.zeros(m.nv)
        mujoco.mj_mulM(m, d, mv, d.qvel)              # M includes the armature
        return 0.5 * float(d.qvel @ mv)

    e0, peak, moving = _potential(twin, d.qpos), 0.0, 0.0
    for _ in range(40):
        twin.step(250)
        k = kinetic()
        moving = max(moving, k)
        peak = max(peak, abs(k + _potential(twin, d.qpos) - e0))
    assert moving > 0.2 * e0                         # the chain really moves
    assert peak < 2e-3 * e0


def _rod_constants(twin: Twin) -> tuple[float, float, float]:
    r = twin.robot
    return (r.backbone_youngs_modulus * r.backbone_second_moment, r.backbone_shear_modulus * r.backbone_polar_moment,
            r.backbone_youngs_modulus * r.backbone_area)


def _random_case(rng) -> dict:
    def ball(radius):
        v = rng.normal(size=3)
        return radius * rng.uniform() ** (1 / 3) * v / np.linalg.norm(v)
    g = rng.normal(size=3)
    return {"gravity": g * rng.uniform(20.0, 50.0) / np.linalg.norm(g),
            "tip": np.r_[ball(1.0), ball(0.25)], "point": np.r_[ball(0.8), ball(0.15)]}


def _tip_error(case: dict, k: int | None) -> float:
    """|tip − tip_ref| / L of the plain rod under gravity, a tip wrench and a wrench at disc 3 (s = L/2)."""
    twin = Twin.from_robot(ROBOT, elements_per_section=k, gravity=tuple(case["gravity"]), **ROD)
    twin.set_tip_wrench(case["tip"])
    twin.set_disc_wrench(3, case["point"])
    twin.settle(tol=1e-9)
    ei, gj, ea = _rod_constants(twin)
    ref, _ = solve_rod(twin.robot.length, ei, gj, ea, line_weight=twin.layout.line_density * case["gravity"],
                       tip=case["tip"], point=case["point"], s_point=0.5 * twin.robot.length)
    return float(np.linalg.norm(twin.truth().tip_position - ref)) / twin.robot.length


def test_rod_reference_against_closed_forms():
    """The reference itself: F·L³/(3EI) for a small tip force, the exact arc under a tip moment."""
    length, ei, gj = 0.37, 0.2, 0.15
    p, _ = solve_rod(length, ei, gj, 1e12, tip=(0.002, 0, 0, 0, 0, 0))
    assert p[0] == pytest.approx(0.002 * length**3 / (3 * ei), rel=1e-4)
    b = 0.3 * length / ei
    p, rot = solve_rod(length, ei, gj, 1e12, tip=(0, 0, 0, 0, 0.3, 0))
    assert p == pytest.approx(length / b * np.array([1 - math.cos(b), 0, math.sin(b)]), abs=1e-9)
    assert rot[:, 2] == pytest.approx([math.sin(b), 0, math.cos(b)], abs=1e-9)


@pytest.mark.slow
def test_3d_statics_match_the_kirchhoff_rod():
    """12 seeded random 3D load cases at the default k: tip error ≤ 0.1 % L mean, ≤ 0.3 % L max."""
    rng = np.random.default_rng(2024)
    errors = np.array([_tip_error(_random_case(rng), None) for _ in range(12)])
    assert errors.mean() <= 1e-3 and errors.max() <= 3e-3


@pytest.mark.slow
def test_3d_statics_converge_at_second_order():
    """Observed order of the tip error in N = 6k, k = 1, 2, 4: slope of log error vs log N ≤ −1.8."""
    rng = np.random.default_rng(7)
    for _ in range(2):
        case = _random_case(rng)
        ks = (1, 2, 4)
        errors = [_tip_error(case, k) for k in ks]
        order = -np.polyfit(np.log([6 * k for k in ks]), np.log(errors), 1)[0]
        assert order >= 1.8


def _rz(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _twist(rot: np.ndarray) -> float:
    """ψ of R = R_swing·Rz(ψ), R_swing the shortest rotation taking e_z to R·e_z, rad."""
    z = rot[:, 2]
    axis = np.cross([0.0, 0.0, 1.0], z)
    s = np.linalg.norm(axis)
    swing = np.eye(3)
    if s > 0.0:
        a = axis / s
        k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        swing = np.eye(3) + s * k + (1.0 - z[2]) * k @ k
    local = swing.T @ rot
    return math.atan2(local[1, 0], local[0, 0])


def _settled_discs(masses) -> tuple[np.ndarray, np.ndarray]:
    twin = Twin.from_robot(ROBOT, hanging_masses=masses)
    twin.settle(tol=1e-10)
    return twin.disc_poses()


def test_cables_two_and_three_are_cable_one_rotated():
    """1.5 kg on cable 2 (3): every disc pose is cable 1's rotated by +120° (−120°) about z, ≤ 1 µm."""
    pos1, rot1 = _settled_discs((1.5, 0.0, 0.0))
    for j, angle in ((1, 2 * math.pi / 3), (2, -2 * math.pi / 3)):
        masses = [0.0, 0.0, 0.0]
        masses[j] = 1.5
        pos, rot = _settled_discs(masses)
        rz = _rz(angle)
        assert np.max(np.linalg.norm(pos - pos1 @ rz.T, axis=1)) <= 1e-6
        assert np.max(np.abs(rot - rz @ rot1 @ rz.T)) <= 1e-6
        assert abs(_twist(rot[-1])) <= 1e-6


def test_no_twist_under_pure_bending():
    """A tip force in an oblique direction (no moment) bends the rod in one plane: end disc ψ ≤ 1e-6 rad."""
    twin = Twin.from_robot(ROBOT)
    twin.set_tip_wrench([0.3, 0.4, 0.0, 0, 0, 0])
    twin.settle(tol=1e-10)
    rot = twin.truth().tip_rotation
    assert abs(_twist(rot)) <= 1e-6
    z = rot[:, 2]
    assert math.atan2(z[1], z[0]) == pytest.approx(math.atan2(0.4, 0.3), abs=1e-6)   # bends toward the force


def test_disc_wrench_and_gravity_options():
    """A wrench on disc k acts at its centre; the gravity vector pulls the robot along it."""
    twin = Twin.from_robot(ROBOT, gravity=(0.0, 9.81, 0.0), gravity_on_robot=True)
    twin.settle()
    assert twin.truth().tip_position[1] > 1e-4 and abs(twin.truth().tip_position[0]) < 1e-12
    with pytest.raises(ValueError, match="disc"):
        twin.set_disc_wrench(0, np.zeros(6))
    with pytest.raises(ValueError, match="gravity"):
        Twin.from_robot(ROBOT, gravity=(0.0, 0.0))
    # the same force on the end disc through both calls
    a, b = Twin.from_robot(ROBOT), Twin.from_robot(ROBOT)
    a.set_tip_wrench([0.1, 0, 0, 0, 0, 0.01])
    b.set_disc_wrench(b.robot.n_sections, [0.1, 0, 0, 0, 0, 0.01])
    a.settle()
    b.settle()
    assert np.array_equal(a.truth().tip_position, b.truth().tip_position)
    assert a.truth().wrench.tolist() == [0.1, 0, 0, 0, 0, 0.01]
