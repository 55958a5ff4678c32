"""Cables of the twin: friction hole by hole, slack ropes, the tension profile along each cable.

**Tension profile.** Cable j runs from its gauge (below the base, between the robot and the
weight or actuator) through hole 0 (base disc), the holes of discs 1..n−1, to its anchor in the
end disc. T_g is the gauge tension, T_k the tension in segment k (hole k → hole k+1). With
L_k the partial tendon from hole k to the anchor and f_k = T_{k−1} − T_k (T_{−1} = T_g) the
friction of hole k, the virtual work of the cable on the robot is

    −Σ_k T_k ∂|s_k|/∂q = −T_g ∂L_0/∂q + Σ_k f_k ∂L_k/∂q,

so each hole's friction is a force on its own partial tendon L_k, against the sliding l̇_k of
the cable through that hole.

**Capstan law per hole.** A cable turning by η_k at hole k (η_0 from the vertical entry of the
rope, η_k between segments k−1 and k) slides only when T_high = T_low·e^{μη_k}; while it sticks

    T_{k−1} e^{−μη_k} ≤ T_k ≤ T_{k−1} e^{μη_k},   i.e.  f_k ∈ [T_{k−1}(1 − e^{μη_k}), T_{k−1}(1 − e^{−μη_k})].

An optional line friction (``line_wrap`` η_l, same μ) sits between the gauge and hole 0, on L_0.

**Slack.** A rope (hung weight m, actuator pull u) carries T_g = u + m(g + l̈_0) ≥ 0: it cannot
push. The weight's inertia is the tendon armature of L_0, so a release φ ≤ 0 on L_0 with
T_g = u + m(g + l̈_0) − φ ≥ 0 and φ·T_g = 0 makes the robot feel no rope while it would push.

**Solve.** All of it at velocity level with the step's own matrix H = M + h·D of
``implicitfast`` (MuJoCo's ``frictionloss`` rows are solved with M and never stick here, see
docs/twin.md): l̇ = l̇_free + A·x, A = h·J·H⁻¹·Jᵀ, by projected Gauss–Seidel over the rows in
cable order (rope, line, holes 0..n−1), the bounds of each row from the tension upstream of it
(compiled kernel: ``twin.cable_kernel``). Stick is exact (l̇_k = 0), so nothing chatters at
zero sliding speed; slip dissipates x_r·l̇_r ≤ 0 on every friction row.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .cable_kernel import cable_solve, gauge_after_step
from .mjc import FACTOR_M, SOLVE_M

__all__ = ["CableSolver"]


def _moving_dofs(model: mujoco.MjModel, site: int) -> int:
    """How many dofs move ``site``; they must be the first ones (a serial chain from the base)."""
    chain, b = set(), int(model.site_bodyid[site])
    while b > 0:
        chain.add(b)
        b = int(model.body_parentid[b])
    moves = np.array([int(model.dof_bodyid[i]) in chain for i in range(model.nv)])
    count = int(moves.sum())
    if not np.all(moves[:count]):
        raise ValueError(f"site {model.site(site).name!r}: the dofs moving it are not the chain's first {count}")
    return count


class CableSolver:
    """Per-step cable rows of ``model``: friction per hole (``mu`` > 0) and slack ropes.

    Args:
        model: the twin's model. route: (3, n+1) site ids, base hole to anchor, per cable.
        cables: (3,) tendon ids (full cables, for the rope-only check).
        mu: friction coefficient (0: no friction). line_wrap: rad, line friction wrap (0: none).
    Attributes (after each step): ``gauge`` (3,) N, ``profile`` (3, n+1) N [gauge, segments],
        ``rates`` (3, n) m/s sliding l̇_k after the step (friction on), ``wraps`` (3, n) rad.
    """

    def __init__(self, model: mujoco.MjModel, route: np.ndarray, cables: np.ndarray, *, mu: float,
                 line_wrap: float = 0.0, sweeps: int = 100, tol: float = 1e-10) -> None:
        self.route = np.ascontiguousarray(route, dtype=np.int64)
        self.cables = np.asarray(cables)
        self.mu, self.line_wrap = float(mu), float(line_wrap)
        self.sweeps, self.tol = int(sweeps), float(tol)
        n = self.route.shape[1] - 1
        self._nanc = np.array([[_moving_dofs(model, s) for s in row] for row in self.route], dtype=np.int64)
        if np.any(np.diff(self._nanc, axis=1) < 0):
            raise ValueError("cable routes must run from the base toward the end disc")
        chain = [int(model.site_bodyid[s]) for s in self.route.ravel() if model.site_bodyid[s] > 0]
        self._root = int(model.body_rootid[chain[0]]) if chain else 0
        self._diag = (model.M_rowadr + model.M_rownnz - 1).astype(np.int64)   # diagonal of M in its CSR rows
        self.x = np.zeros((3, n + 2))
        self.qfrc = np.zeros(model.nv)
        self.profile = np.zeros((3, n + 1))
        self.rates = np.zeros((3, n))
        self.wraps = np.zeros((3, n))
        self.gauge = np.zeros(3)
        self.sweeps_used = 0
        self._qpos, self._qvel = np.zeros(model.nq), np.zeros(model.nv)

    @staticmethod
    def factor_views(model: mujoco.MjModel, data: mujoco.MjData) -> tuple:
        """(data.qLD, data.qLDiagInv, model.M_rownnz, M_rowadr, M_colind): views of the factor of H that
        :func:`twin.cable_kernel.cable_solve` has ``mj_factorM`` write and then solves with."""
        return data.qLD, data.qLDiagInv, model.M_rownnz, model.M_rowadr, model.M_colind

    def reset(self) -> None:
        self.x[:] = 0.0
        self.profile[:] = 0.0
        self.gauge[:] = 0.0

    def get_state(self) -> tuple:
        return self.x.copy(), self.gauge.copy(), self.profile.copy()

    def set_state(self, state: tuple) -> None:
        self.x[:], self.gauge[:], self.profile[:] = state

    def solve(self, model: mujoco.MjModel, data: mujoco.MjData, pull: np.ndarray, mass: np.ndarray,
              g: float) -> np.ndarray:
        """Generalized cable force (nv,) for the coming step; needs ``data.qfrc_smooth`` current."""
        self.sweeps_used = cable_solve(
            FACTOR_M, SOLVE_M, model._address, data._address, data.site_xpos, self.route, self._nanc, data.cdof,
            data.subtree_com[self._root], data.M, self._diag, model.dof_damping, model.opt.timestep, data.qvel,
            data.qfrc_smooth, pull, mass, g, self.mu, self.line_wrap, self.x, self.qfrc, self.profile,
            self.rates, self.wraps, self.sweeps, self.tol, self._qvel, False, self._qvel, False,
            self.factor_views(model, data))
        self.gauge[:] = self.profile[:, 0]
        return self.qfrc

    def step(self, model: mujoco.MjModel, data: mujoco.MjData, pull: np.ndarray, mass: np.ndarray,
             g: float) -> None:
        """``mj_step2`` with the cable rows; call after ``mj_step1`` and the other applied forces."""
        if self.mu <= 0.0:                               # ropes only: solve only if one would push
            self._qpos[:], self._qvel[:], t = data.qpos, data.qvel, data.time
            mujoco.mj_step2(model, data)
            ten_j = data.ten_J.reshape(model.ntendon, model.nv)[self.cables]
            if gauge_after_step(ten_j, self._qvel, data.qvel, pull, mass, g, model.opt.timestep,
                                self.gauge) >= 0.0:
                self.profile[:] = self.gauge[:, None]
                self.x[:] = 0.0
                return
            data.qpos[:], data.qvel[:], data.time = self._qpos, self._qvel, t   # qfrc_smooth still valid
        else:
            mujoco.mj_fwdActuation(model, data)
            mujoco.mj_fwdAcceleration(model, data)       # qfrc_smooth
        data.qfrc_applied[:] += self.solve(model, data, pull, mass, g)
        mujoco.mj_step2(model, data)
