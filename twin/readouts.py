"""The twin's readouts: ground truth, lab samples, gauge tensions and geometry for drawing.

A mixin of :class:`twin.Twin` (it reads the twin's model, data and addresses); kept apart so
the twin module holds construction, inputs and time stepping only.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from models.mjcf import WEIGHT_DROP

from . import mjc
from .elastic import rotation_vectors
from .readout_kernel import gather_geometry, posed_geometry
from .sensors import LabSample, TwinTruth, bend_from_rotation

__all__ = ["TwinReadouts"]

_Z = np.array([0.0, 0.0, 1.0])
_Z.flags.writeable = False


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """``np.array_equal(a, b)`` of two float64 arrays of one shape (a state kept and the data's own)."""
    return bool((a == b).all())


def _geometry_dict(p, r, backbone, centers, rotations, cables) -> dict:
    return {"tip_position": p, "tip_rotation": r, "backbone": backbone, "disc_centers": centers,
            "disc_rotations": rotations, "cables": list(cables)}   # three (n + 2, 3) views


class TwinReadouts:
    """Readouts of a :class:`twin.Twin` (SI units, base frame)."""

    def _tensions(self) -> np.ndarray:
        """Gauge tension (3,) N of each cable: T = ctrl + m·(g + l̈) ≥ 0 (a slack rope reads 0).

        After a step, the cable solve's own value (l̈ over that step); before any step at the
        current inputs, l̈ at the synced state, clipped at 0.
        """
        if self._gauge_fresh:
            return self._cables.gauge.copy()
        t = self.data.ctrl[self._actuator] + self.hanging_masses * (self._g + self._cable_acceleration())
        return np.maximum(t, 0.0)

    def tension_profile(self) -> np.ndarray:
        """(3, n + 1) N per cable: the gauge, then segment k = 0..n−1 (hole k → hole k+1).

        Without friction every segment carries the gauge tension.
        """
        if self._gauge_fresh:
            return self._cables.profile.copy()
        return np.repeat(self._tensions()[:, None], self.robot.n_sections + 1, axis=1)

    def _cable_acceleration(self) -> np.ndarray:
        """l̈ (3,) m/s² of the cable lengths at a synced state: J·q̈ + J̇·q̇.

        J̇·q̇ by a central difference of J along the motion, [J(q + εq̇) − J(q − εq̇)]·q̇/(2ε),
        on a scratch copy (ε = 1e-6 s).
        """
        m, d, s, eps = self.model, self.data, self._scratch, 1e-6
        jac = d.ten_J.reshape(m.ntendon, m.nv)[self._cable]
        out = jac @ d.qacc
        for sign in (1.0, -1.0):
            s.qpos[:] = d.qpos
            mujoco.mj_integratePos(m, s.qpos, d.qvel, sign * eps)
            mujoco.mj_kinematics(m, s)
            mujoco.mj_comPos(m, s)
            mujoco.mj_tendon(m, s)
            out += sign / (2 * eps) * (s.ten_J.reshape(m.ntendon, m.nv)[self._cable] @ d.qvel)
        return out

    def _sync(self) -> None:
        """``mj_forward``: the derived quantities at the current state. Skipped when nothing changed
        since the previous sync: the twin drops its record whenever it steps or changes an input or
        the model, and time and qpos are compared (a direct write to ``data.qpos``)."""
        d, last = self.data, self._synced
        if last is not None and last[0] == d.time and _same(last[1], d.qpos):
            return
        mujoco.mj_forward(self.model, d)
        self._synced = (d.time, d.qpos.copy())

    def forward(self) -> None:
        """Bring ``data``'s derived quantities (frames, tendons and their Jacobians, velocities,
        accelerations, sensors, energy) to the current state: ``mj_forward``, skipped when already
        done at this state. The readouts do not need it and leave ``data`` as the step left it
        (its position-stage quantities then belong to the start of the last step)."""
        self._sync()

    def _posed(self, tendons: bool = False) -> mujoco.MjData:
        """MjData with the pose at the current state: body and site frames (``mj_kinematics``), the
        pose sensors (``mj_sensorPos``) and, with ``tendons``, the tendon lengths (``mj_comPos``,
        ``mj_tendon``).

        The twin's data when ``mj_forward`` ran there at this state (:meth:`_sync`); else the
        readout copy ``_view``, on which only these stages of ``mj_forward`` run, with the same
        numbers (MuJoCo's own functions on the same qpos): the twin's data stay as the step left
        them. Cached by (time, qpos) as :meth:`_sync`.
        """
        d, last = self.data, self._synced
        if last is not None and last[0] == d.time and _same(last[1], d.qpos):
            return d
        m, v, key = self.model, self._view, self._view_key
        if key is None or key[0] != d.time or not _same(key[1], d.qpos):
            v.qpos[:] = d.qpos
            mujoco.mj_kinematics(m, v)
            mujoco.mj_sensorPos(m, v)
            key = self._view_key = [d.time, d.qpos.copy(), False]
        if tendons and not key[2]:
            mujoco.mj_comPos(m, v)
            mujoco.mj_tendon(m, v)
            key[2] = True
        return v

    def tip_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """End-disc centre (3,) m and orientation (3, 3) (columns = disc axes) now, base frame: the
        MJCF's pose sensors ``tip_pos``, ``tip_quat`` (the truth's tip_position, tip_rotation)."""
        return self._tip_pose(self._posed())

    def _tip_pose(self, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        pos, quat = self._tip_sensors
        p = d.sensordata[pos:pos + 3].copy()
        r = np.empty(9)
        mujoco.mju_quat2Mat(r, d.sensordata[quat:quat + 4])
        return p, r.reshape(3, 3)

    def truth(self) -> TwinTruth:
        """Ground truth now: q (β, γ from the end disc; Lc = L0 + Σ axial), wrench, tensions, tip pose."""
        if self._gauge_fresh:
            d, tensions = self._posed(), self._cables.gauge.copy()
        else:                                   # l̈ of the cables at this state: mj_forward
            self._sync()
            d, tensions = self.data, self._tensions()
        p, r = self._tip_pose(d)
        beta, gamma = bend_from_rotation(r)
        lc = self.robot.length + float(self.data.qpos[self._axial_q].sum())
        q = np.array([beta, gamma, lc])
        wrench = self._disc_wrench[-1].copy()
        if not math.isfinite(beta + gamma + lc + sum(p.tolist()) + sum(tensions.tolist())):   # every entry finite
            return TwinTruth(q=q, wrench=wrench, tensions=tensions, tip_position=p, tip_rotation=r)  # names it
        return TwinTruth.trusted(q, wrench, tensions, p, r)

    def measure(self) -> LabSample:
        """One noisy lab sample now (mocap pose, gauge tensions) with the truth beside it."""
        return self._lab.measure(self.rng, self.time, self.truth())

    def backbone_points(self) -> np.ndarray:
        """(N + 2, 3) m: base centre, the N joints, end-disc centre."""
        d = self._posed()
        return np.vstack([np.zeros(3), d.xpos[self._elements], d.site_xpos[self._tip_site]])

    def disc_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Disc centres (n + 1, 3) m and orientations (n + 1, 3, 3), base disc first."""
        d = self._posed()
        pos = np.vstack([np.zeros(3), d.xpos[self._discs]])
        rot = np.concatenate([np.eye(3)[None], d.xmat[self._discs].reshape(-1, 3, 3)])
        return pos, rot

    def cable_paths(self) -> list[np.ndarray]:
        """Per cable (n + 2, 3) m: its weight's hook below the base, then every hole to the anchor.

        The hook hangs ``WEIGHT_DROP`` below the base hole when the robot is straight and
        moves with the cable: z = −WEIGHT_DROP − (L0 − l_j).
        """
        return self._cables_of(self._posed(tendons=True))

    def _cables_of(self, d: mujoco.MjData) -> list[np.ndarray]:
        holes = d.site_xpos[self._route]
        drop = WEIGHT_DROP + self.robot.length - d.ten_length[self._cable]
        hooks = holes[:, 0] - drop[:, None] * _Z
        return list(np.concatenate([hooks[:, None], holes], axis=1))   # three (n + 2, 3) views

    def geometry(self) -> dict:
        """The drawing's geometry now in one readout (each entry as its own method returns it):
        tip_position (3,), tip_rotation (3, 3) (:meth:`tip_pose`), backbone (N + 2, 3)
        (:meth:`backbone_points`), disc_centers (n + 1, 3), disc_rotations (n + 1, 3, 3)
        (:meth:`disc_poses`), cables: three (n + 2, 3) (:meth:`cable_paths`); m, base frame.

        Gathered in one compiled call (``twin.readout_kernel``: the same numbers as those methods)."""
        d, key = self.data, self._view_key
        if self._synced is None and key is not None and key[0] == d.time:   # the readout copy, posed at this time
            qpos, args = self._geometry_args()
            ok, *geometry = posed_geometry(key[1], qpos, key[2], *args)
            if ok:
                key[2] = True
                return _geometry_dict(*geometry)
        d = self._posed(tendons=True)
        return _geometry_dict(*gather_geometry(mjc.QUAT2MAT, d.xpos, d.xmat, d.site_xpos, d.sensordata, d.ten_length,
                                               *self._geometry_ids()))

    def _geometry_args(self) -> tuple:
        """(the data's qpos, the arguments of :func:`twin.readout_kernel.posed_geometry` after the posing
        state): views of the fixed buffers of the data and the readout copy, built once per copy."""
        cached = self.__dict__.get("_posed_geometry_args")
        if cached is None or cached[0] is not self._view or cached[1] is not self.data:
            m, d, v = self.model, self.data, self._view
            args = (mjc.COM_POS, mjc.TENDON, m._address, v._address, mjc.QUAT2MAT, v.xpos, v.xmat, v.site_xpos,
                    v.sensordata, v.ten_length, *self._geometry_ids())
            cached = self._posed_geometry_args = (v, d, d.qpos, args)
        return cached[2], cached[3]

    def _geometry_ids(self) -> tuple:
        """The model addresses :func:`twin.readout_kernel.gather_geometry` takes after the data's arrays."""
        return (self._elements, self._tip_site, self._discs, self._route, self._cable, self._tip_sensors[0],
                self._tip_sensors[1], WEIGHT_DROP + self.robot.length)

    def joint_rotations(self) -> np.ndarray:
        """(N, 3) rad: rotation vector φ of each ball joint (relative rotation of element i to
        i − 1, element frame); φ⊥ = φ[:, :2] is the joint's bend, φ[:, 2] its twist."""
        phi = np.zeros((self.layout.n_elements, 3))
        rotation_vectors(self.data.qpos, self._ball_q, phi)
        return phi
