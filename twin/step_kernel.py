"""The twin's step loop in compiled code: n steps per call, MuJoCo's C step halves called directly.

Per step: ``mj_step1``; the ball joints' elastic torques (twin/elastic.py): φ = log q of every
joint, the bending moment m(φ⊥) of the law — 0 (linear), the NiTi section (twin/niti.py), or
given by the caller (the paper's eq 44–46, evaluated in Python) — and the torsion beyond the
native stiffness, τ = J_l⁻¹(φ)·(m_x, m_y, −(k_t − k_b)·φ_z) into qfrc_applied; the
cable rows (twin/friction.py, twin/cable_kernel.py): with friction, ``mj_fwdActuation`` and
``mj_fwdAcceleration`` for qfrc_smooth, the row solve, then ``mj_step2``; ropes only, ``mj_step2``
first and, if a rope would push, the release φ is solved on the same step and its velocity and
position change h·H⁻¹Jᵀφ added (exactly the step with φ applied, qpos through
``mj_integratePos``). The C functions are called by address (twin/mjc.py) on the model's and
data's addresses, so the arrays passed in are views of the same memory MuJoCo writes.
"""

from __future__ import annotations

import numba
import numpy as np

from . import mjc
from .cable_kernel import cable_solve, gauge_after_step
from .elastic import ball_torques, rotation_vectors, torsion_torques
from .niti import section_update

__all__ = ["C_FUNCTIONS", "run_steps", "loop_arguments", "LAW_LINEAR", "LAW_NITI", "LAW_GIVEN"]

#: bending law of ``run_steps``: none beyond the native springs, the NiTi section, moments given
LAW_LINEAR, LAW_NITI, LAW_GIVEN = 0, 1, 2

#: the C functions' addresses ``run_steps`` takes first (twin/mjc.py)
C_FUNCTIONS = (mjc.STEP1, mjc.STEP2, mjc.FWD_ACTUATION, mjc.FWD_ACCELERATION, mjc.INTEGRATE_POS, mjc.FACTOR_M,
               mjc.SOLVE_M)


def loop_arguments(m, d, cables, ball_q, ball_v, dk, law, section, phi, corr, actuator, cable, g) -> tuple:
    """The arguments of :func:`run_steps` after n and before time: views of model ``m`` and data ``d``.

    cables: the :class:`twin.friction.CableSolver` (its outputs are written in place); ball_q,
    ball_v (N,) joint addresses; dk (N,) or scalar N·m/rad, k_t − k_b per element; law LAW_*; section: NiTiBending.kernel_args() or
    None; phi (N, 3), corr (N, 2) scratch / given moments; actuator, cable (3,) ids; g m/s².
    """
    n_el = phi.shape[0]
    if section is None:                                  # placeholders of the same types: one specialisation
        section = (np.ones(n_el), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(8), np.zeros((n_el, 1, 4)),
                   np.zeros(n_el))
    c = cables
    return (*C_FUNCTIONS, m._address, d._address, d.qpos, d.qvel, d.qfrc_applied, d.qfrc_smooth, d.ctrl,
            d.ten_J.reshape(m.ntendon, m.nv), d.site_xpos, d.cdof, d.subtree_com[c._root], d.M,
            np.asarray(ball_q, dtype=np.int64), np.asarray(ball_v, dtype=np.int64),
            np.ascontiguousarray(np.broadcast_to(np.asarray(dk, dtype=float), (n_el,))), int(law), *section,
            phi, np.zeros((n_el, 2)), corr, c.route, c._nanc, c._diag,
            m.dof_damping, float(m.opt.timestep), np.asarray(actuator, dtype=np.int64), m.tendon_armature,
            np.asarray(cable, dtype=np.int64), float(g), c.mu, c.line_wrap, c.x, c.qfrc, c.profile, c.rates,
            c.wraps, c.gauge, np.zeros(m.nv), np.zeros(m.nv), np.zeros((3, m.nv)), c.sweeps, c.tol,
            c.factor_views(m, d))


@numba.njit(cache=True)
def run_steps(n, f_step1, f_step2, f_act, f_acc, f_int, f_factor, f_solve, m, d, qpos, qvel, qfrc_applied, qfrc_smooth, ctrl,
              ten_j, site_xpos, cdof, com, mval, ball_q, ball_v, dk, law, inv_le, fx, fy, fw, p, state, k_lin,
              phi, theta, corr, route, nanc, diag, damping, h, act_id, armature, cab_id, g, mu,
              line_wrap, x, qfrc_c, profile, rates, wraps, gauge, qvel0, dv, tj, sweeps, tol, factor, time):
    """Advance ``n`` steps from simulated ``time``; returns the time after them, s.

    Joints: ball_q (N,) quaternion and ball_v (N,) first-dof addresses, dk (N,) = k_t − k_b N·m/rad per
    element, the NiTi section's inv_le (N,) 1/m and k_lin (N,) N·m/rad per element,
    phi (N, 3) rad scratch, theta (N, 2) rad scratch, corr (N, 2) N·m bending moments on φ⊥
    (``law`` LAW_GIVEN: filled by the caller for one step, n = 1); factor: the views of
    :meth:`twin.friction.CableSolver.factor_views` (the cable rows' multi-column solve).

    With friction the velocity update q̇' = q̇ + h·H⁻¹(qfrc_smooth + qfrc) is the row solve's own
    (implicitfast with H = M + h·D), q' by ``mj_integratePos``, and ``mj_step2`` is not called:
    the caller writes the returned time to data.time (MuJoCo's own accumulation, t += h).
    Otherwise ``mj_step2`` advances data.time itself.
    """
    nv = qvel.shape[0]
    pull, mass = np.empty(3), np.empty(3)
    for _ in range(n):
        any_mass = False
        for j in range(3):
            pull[j], mass[j] = ctrl[act_id[j]], armature[cab_id[j]]
            any_mass = any_mass or mass[j] > 0.0
        mjc.call_md(f_step1, m, d)
        qfrc_applied[:] = 0.0
        if law == LAW_LINEAR:                            # torsion only: τ = J_l⁻¹(φ)·(0, 0, −dk_i·φ_z)
            torsion_torques(qpos, ball_q, dk, ball_v, qfrc_applied)
        else:
            rotation_vectors(qpos, ball_q, phi)
            if law == LAW_NITI:                          # M(θ) of the fibre section on θ = φ⊥
                for i in range(ball_q.shape[0]):
                    theta[i, 0], theta[i, 1] = phi[i, 0], phi[i, 1]
                section_update(theta, inv_le, fx, fy, fw, p, state, k_lin, corr)
            ball_torques(phi, corr, dk, ball_v, qfrc_applied)
        if mu > 0.0:
            mjc.call_md(f_act, m, d)
            mjc.call_md(f_acc, m, d)
            cable_solve(f_factor, f_solve, m, d, site_xpos, route, nanc, cdof, com, mval, diag, damping, h, qvel,
                        qfrc_smooth, pull, mass, g, mu, line_wrap, x, qfrc_c, profile, rates, wraps, sweeps, tol,
                        dv, False, qvel0, True, factor)
            for i in range(nv):
                qfrc_applied[i] += qfrc_c[i]
            if np.isnan(qvel0[0]):                       # no cable pulled: MuJoCo's step
                mjc.call_md(f_step2, m, d)
                time += h
            else:
                qvel[:] = qvel0
                mjc.call_integrate(f_int, m, qpos.ctypes.data, qvel.ctypes.data, h)
                time += h
        elif any_mass:
            qvel0[:] = qvel
            for j in range(3):
                tj[j] = ten_j[cab_id[j]]
            mjc.call_md(f_step2, m, d)
            if gauge_after_step(tj, qvel0, qvel, pull, mass, g, h, gauge) < 0.0:
                cable_solve(f_factor, f_solve, m, d, site_xpos, route, nanc, cdof, com, mval, diag, damping, h, qvel0,
                            qfrc_smooth, pull, mass, g, mu, line_wrap, x, qfrc_c, profile, rates, wraps, sweeps,
                            tol, dv, True, qvel0, False, factor)
                for i in range(nv):
                    qvel[i] += dv[i]
                mjc.call_integrate(f_int, m, qpos.ctypes.data, dv.ctypes.data, h)
            else:
                x[:] = 0.0
                for j in range(3):
                    for k in range(profile.shape[1]):
                        profile[j, k] = gauge[j]
        else:
            mjc.call_md(f_step2, m, d)
            for j in range(3):
                for k in range(profile.shape[1]):
                    profile[j, k] = pull[j]
        for j in range(3):
            gauge[j] = profile[j, 0]
    return time
