"""Cable–disc friction: capstan sizing of the dry friction a cable meets in its disc holes.

A cable bent by the wrap angle η_j over its holes needs F_j·e^{μη_j} on one side to slide
against F_j on the other (capstan law), so its sliding is resisted by

    f_j = F_j (e^{μ η_j} − 1)                                            (eq 24–25)

opposing the sliding l̇_j of cable j through its holes (paper-notes discrepancy 7), re-sized
every step from the current pull and route.

Dry friction is solved per step at velocity level (:class:`CableFriction`), not with
MuJoCo's ``frictionloss``: MuJoCo solves constraint forces with the mass matrix M while
``implicitfast`` integrates with M + h·D, and the stiff axial joints' damping D makes the
two disagree so much that a frictionloss constraint never sticks (measured: loading and
unloading equilibria identical to 5 digits with μ = 0.1). Here the step's own matrix
H = M + h·D is used: with l̇_free the cable speeds after a friction-free step and
A = h·J·H⁻¹·Jᵀ, the forces f (|f_j| ≤ f_max,j) make l̇_free + A·f = 0 where they can
(stick) and saturate otherwise (slip), by projected Gauss–Seidel on the 3×3 problem.
"""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["wrap_angles", "capstan_friction", "CableFriction"]


def wrap_angles(paths: np.ndarray) -> np.ndarray:
    """η (C,) rad: total turning angle of polylines ``paths`` (C, M, 3) at their interior points.

    For a cable path hook → base hole → disc holes → anchor this is the angle it wraps
    over the base hole (entering from the hanging rope) and every intermediate disc.
    """
    seg = np.diff(np.asarray(paths, dtype=float), axis=1)                       # (C, M−1, 3)
    seg /= np.sqrt(np.einsum("cmi,cmi->cm", seg, seg))[..., None]
    cos = np.einsum("cmi,cmi->cm", seg[:, 1:], seg[:, :-1])
    return np.arccos(np.clip(cos, -1.0, 1.0)).sum(axis=1)


def capstan_friction(tensions, wrap, mu: float) -> np.ndarray:
    """f = F (e^{μη} − 1), (C,) N, for tensions F (C,) N ≥ 0 (negatives count as 0) and η (C,) rad."""
    f = np.maximum(np.asarray(tensions, dtype=float), 0.0)
    return f * np.expm1(mu * np.asarray(wrap, dtype=float))


class CableFriction:
    """Velocity-level dry friction on the cable tendons of ``model`` (ids ``cables``)."""

    def __init__(self, model: mujoco.MjModel, cables: np.ndarray) -> None:
        self._cables = np.asarray(cables)
        self._diag = model.M_rowadr + model.M_rownnz - 1            # diagonal of M in its CSR rows
        self._rhs = np.zeros((1 + len(self._cables), model.nv))
        self._sol = np.zeros_like(self._rhs)

    def forces(self, model: mujoco.MjModel, data: mujoco.MjData, f_max: np.ndarray,
               *, sweeps: int = 20) -> np.ndarray:
        """Generalized friction force (nv,) for the coming step; call after ``mj_step1``.

        ``data.qfrc_applied`` must already hold every other applied force.
        """
        mujoco.mj_fwdActuation(model, data)
        mujoco.mj_fwdAcceleration(model, data)                         # qfrc_smooth
        h = model.opt.timestep
        jac = data.ten_J.reshape(model.ntendon, model.nv)[self._cables]  # (3, nv)
        self._rhs[0], self._rhs[1:] = data.qfrc_smooth, jac
        diag = data.M[self._diag].copy()
        data.M[self._diag] = diag + h * model.dof_damping               # implicitfast: H = M + h·D
        mujoco.mj_factorM(model, data)
        mujoco.mj_solveM(model, data, self._sol, self._rhs)            # H⁻¹ [qfrc_smooth, Jᵀ]
        data.M[self._diag] = diag
        mujoco.mj_factorM(model, data)                                 # M again, for mj_step2
        l_free = (jac @ (data.qvel + h * self._sol[0])).tolist()       # cable speeds without friction
        a = (h * jac @ self._sol[1:].T).tolist()                       # A = h J H⁻¹ Jᵀ
        fm = [float(x) for x in f_max]
        act = [j for j in range(len(fm)) if fm[j] > 0.0]
        f = [0.0] * len(fm)
        for _ in range(sweeps):                                        # box-constrained l̇_free + A f = 0
            change = 0.0
            for j in act:
                r = l_free[j] + sum(a[j][k] * f[k] for k in act)
                new = min(max(f[j] - r / a[j][j], -fm[j]), fm[j])
                change, f[j] = max(change, abs(new - f[j])), new
            if change <= 1e-12 * (1.0 + max(fm)):
                break
        return jac.T @ np.array(f)
