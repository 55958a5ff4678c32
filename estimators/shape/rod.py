"""Discrete-rod statics of the multi-backbone robot (numpy only): energy, gradient, Hessian.

The backbone is cut into N = n·k elements of length le = L0/N (k = ``elements_per_section``,
chosen freely). Element i has one joint at its mid-point s_i = (i + ½)·le with four
coordinates, in chain order q[4i:4i+4] = [e_i, a_i, b_i, c_i]: an axial slide e (m) along
the incoming link, then rotations a about the local x, b about the local y, c (twist)
about the local z (rad). Links between joints are le long, the first and last le/2.
Disc m (m = 1..n) sits le/2 after joint m·k − 1 with that joint's frame; disc n is the end
disc, its centre the tip. Cable j passes the hole h_jm = c_m + R_m r_j,
r_j = d [cos φ_j, sin φ_j, 0], φ_j = 2π(j−1)/3, as straight chords (eq 5).

Potential (docs/model.md, "Discrete rod"):

    V(q) = Σ_i [½ ka e_i² + Ub(r_i) + ½ kt c_i²] + Σ_j T_j ℓ_j(q) − f·p_tip(q),

r_i = |(a_i, b_i)|, Ub(r) = (Ip/le) U_h(N r)/N² + ½ (3 Es Is/le) r² (U_h the integral of the
modulus law's bending moment E(β)β, smoothed, at the equivalent segment angle N r),
ℓ_j = Σ_m |h_j,m+1 − h_j,m|. A tip moment M enters as the generalized force J_ωᵀM (in the
gradient; its load-stiffness is not in H).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import cho_factor, cho_solve

from models.validation import array, integer, number

from ..modulus import modulus_law
from ._kernel import rod_state
from .law import SmoothedMoment

__all__ = ["DiscreteRod", "RodState"]


class RodState:
    """Everything the statics and the observer need at one q (built by :meth:`DiscreteRod.state`).

    Attributes:
        q: (nq,). tip_position: (3,) m. tip_rotation: (3, 3). pose_jacobian: (6, nq),
        [ṗ_tip; ω_tip] (world frame) per q̇. cable_lengths: (3,) m ℓ_j.
        length_jacobian: (3, nq) ∂ℓ_j/∂q. wrap_angles: (3,) rad η_j (entry from −z included).
        gradient: (nq,) ∂V/∂q − J_ωᵀM (zero at equilibrium). hessian: (nq, nq) or None.
    """

    __slots__ = ("q", "tip_position", "tip_rotation", "pose_jacobian", "cable_lengths",
                 "length_jacobian", "wrap_angles", "gradient", "hessian", "energy")


class DiscreteRod:
    """Statics of the discretised rod (module doc) from the nominal preset.

    Args:
        robot: :class:`models.RobotParams` (nominal preset or calibrated values).
        elements_per_section: k >= 1 (N = n·k elements).
        modulus: backbone bending law E(β) (name, callable or ModulusLaw), evaluated per
            element at the equivalent segment angle N·r_i (same local curvature).
        law_smoothing: h, rad, half-width of the moment law's smoothing (:mod:`.law`).
        moment_table: the :class:`~.law.SmoothedMoment` of this law and smoothing, shared with
            another rod (read only; ValueError if it is another law's or smoothing's); None:
            built here.
    """

    def __init__(self, robot, *, elements_per_section: int = 3, modulus="constant",
                 law_smoothing: float = 0.01, moment_table: SmoothedMoment | None = None) -> None:
        k = integer("elements_per_section", elements_per_section, 1, 64)
        self.robot, self.k = robot, k
        self.n_sections = robot.n_sections
        self.n_elements = n_el = robot.n_sections * k
        self.nq = 4 * n_el
        self.le = robot.length / n_el
        self.law = modulus_law(modulus, youngs_modulus=robot.backbone_youngs_modulus,
                               martensite_modulus=robot.backbone_martensite_modulus)
        law_smoothing = number("law_smoothing", law_smoothing, 0.0, 0.5, lo_open=True)
        if moment_table is None:
            moment_table = SmoothedMoment(self.law, half_width=law_smoothing)
        elif not (isinstance(moment_table, SmoothedMoment) and moment_table.matches(self.law, half_width=law_smoothing)):
            raise ValueError(f"moment_table must be the SmoothedMoment of the law {self.law!r} with half_width "
                             f"{law_smoothing!r}, got {moment_table!r}")
        self.moment = moment_table
        ea = robot.backbone_youngs_modulus
        self.k_axial = ea * robot.backbone_area / self.le                          # E A / le
        self.k_twist = robot.backbone_shear_modulus * robot.backbone_polar_moment / self.le  # G J / le
        self.k_cable_bend = 3 * robot.cable_youngs_modulus * robot.cable_second_moment / self.le
        self.ip_le = robot.backbone_second_moment / self.le
        phi = 2 * np.pi * np.arange(3) / 3
        self.hole_offsets = robot.pitch_radius * np.stack([np.cos(phi), np.sin(phi), np.zeros(3)], 1)
        self.disc_joint = np.arange(1, self.n_sections + 1) * k - 1   # joint index carrying disc m
        # columns upstream of disc m: dofs of joints 0..m·k−1
        cols = np.arange(self.nq) // 4
        self._disc_mask = cols[None, :] <= self.disc_joint[:, None]      # (n, nq)
        self._is_slide = (np.arange(self.nq) % 4) == 0

    # ---- constitutive law per element ----------------------------------------------------
    def _bending(self, r: np.ndarray):
        """Ub(r) (J), Ub'(r)/r and Ub''(r) (N·m/rad) for element bending angles r (N,) rad.

        Ub = (Ip/le) U_h(N r)/N² + ½ (3EsIs/le) r², U_h the smoothed law's moment integral.
        """
        n = self.n_elements
        u_h, m_h, dm_h = self.moment(n * r)
        small = n * r < 1e-9
        m_over_r = self.ip_le * np.where(small, dm_h, m_h / (n * np.where(small, 1.0, r))) + self.k_cable_bend
        u = self.ip_le * u_h / n**2 + 0.5 * self.k_cable_bend * r**2
        return u, m_over_r, self.ip_le * dm_h + self.k_cable_bend

    # ---- kinematics ----------------------------------------------------------------------
    def _chain(self, q: np.ndarray):
        """Joint points O (3, nq), rotation axes W (3, nq; 0 for slides), slide axes U
        (3, nq; 0 for rotations), and the frames (position, rotation) after each joint."""
        n_el, le = self.n_elements, self.le
        pos, rot = np.zeros((n_el, 3)), np.zeros((n_el, 3, 3))
        axes = np.zeros((n_el, 4, 3))                # per joint: slide, x, y, z axis (world)
        p0, p1, p2 = 0.0, 0.0, 0.0
        r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]   # rows of R (float math: 3×3 is
        for i, (e, a, b, c) in enumerate(q.reshape(-1, 4).tolist()):  # cheaper than numpy calls)
            step = (0.5 if i == 0 else 1.0) * le + e
            p0, p1, p2 = p0 + r[0][2] * step, p1 + r[1][2] * step, p2 + r[2][2] * step
            ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
            # Rx(a) Ry(b) Rz(c), composed on the right of R
            m = [[cb * cc, -cb * sc, sb],
                 [sa * sb * cc + ca * sc, -sa * sb * sc + ca * cc, -sa * cb],
                 [-ca * sb * cc + sa * sc, ca * sb * sc + sa * cc, ca * cb]]
            y_axis = [ca * row[1] + sa * row[2] for row in r]           # R Rx(a) e_y
            axes[i] = ((r[0][2], r[1][2], r[2][2]), (r[0][0], r[1][0], r[2][0]), y_axis,
                       (0.0, 0.0, 0.0))
            r = [[row[0] * m[0][k] + row[1] * m[1][k] + row[2] * m[2][k] for k in range(3)] for row in r]
            axes[i, 3] = (r[0][2], r[1][2], r[2][2])                    # R Rx Ry e_z = R_i e_z
            pos[i], rot[i] = (p0, p1, p2), r
        flat = axes.reshape(-1, 3).T                                    # (3, nq)
        u_cols = np.where(self._is_slide, flat, 0.0)
        w_cols = np.where(self._is_slide, 0.0, flat)
        o_cols = np.repeat(pos.T, 4, axis=1)
        return o_cols, w_cols, u_cols, pos, rot

    def _point_jacobians(self, points, mask, o_cols, w_cols, u_cols):
        """(P, 3, nq) ∂point/∂q: ω × (P − o) for rotations, the slide axis for slides."""
        rel = points[:, :, None] - o_cols[None]
        jac = np.cross(w_cols[None], rel, axis=1) + u_cols[None]
        return jac * mask[:, None, :]

    def state(self, q, tensions, wrench=np.zeros(6), *, hessian: bool = True) -> RodState:
        """Kinematics, V, ∇V − J_ωᵀM and (optionally) ∇²V at q (compiled kernel).

        Args:
            q: (nq,) rod coordinates. tensions: (3,) N, cable tensions acting on the rod.
            wrench: (6,) [f N, M N·m] at the end-disc centre, world frame.
        """
        law = self.moment
        out = rod_state(np.ascontiguousarray(q, dtype=float), self.n_sections, self.k, self.le,
                        self.hole_offsets, self.k_axial, self.k_twist, self.k_cable_bend, self.ip_le,
                        law.step, law.m, law.slope, law.u, np.ascontiguousarray(tensions, dtype=float),
                        np.ascontiguousarray(wrench, dtype=float), bool(hessian))
        s = RodState()
        (s.energy, s.gradient, hess, s.tip_position, s.tip_rotation, s.pose_jacobian,
         s.cable_lengths, s.length_jacobian, s.wrap_angles) = out
        s.q, s.hessian = np.asarray(q, dtype=float), hess if hessian else None
        return s

    def state_reference(self, q, tensions, wrench=np.zeros(6), *, hessian: bool = True) -> RodState:
        """:meth:`state` in numpy (the reference the compiled kernel is tested against)."""
        q = np.asarray(q, dtype=float)
        tensions = np.asarray(tensions, dtype=float)
        wrench = np.asarray(wrench, dtype=float)
        n, le = self.n_sections, self.le
        o_cols, w_cols, u_cols, pos, rot = self._chain(q)
        centres = pos[self.disc_joint] + rot[self.disc_joint][:, :, 2] * (0.5 * le)    # (n, 3)
        rots = rot[self.disc_joint]
        holes = centres[:, None, :] + np.einsum("mab,jb->mja", rots, self.hole_offsets)  # (n, 3, 3)
        # points: holes of discs 1..n (cable-major), then the tip
        pts = np.concatenate([holes.transpose(1, 0, 2).reshape(-1, 3), centres[-1:]])
        mask = np.concatenate([np.tile(self._disc_mask, (3, 1)), self._disc_mask[-1:]])
        jac = self._point_jacobians(pts, mask, o_cols, w_cols, u_cols)        # (3n + 1, 3, nq)
        hole_jac = jac[:-1].reshape(3, n, 3, self.nq)
        path = np.concatenate([self.hole_offsets[:, None, :], holes.transpose(1, 0, 2)], axis=1)  # (3, n+1, 3)
        chords = np.diff(path, axis=1)                                         # (3, n, 3)
        clen = np.linalg.norm(chords, axis=2)
        chat = chords / clen[..., None]
        dchord = np.diff(np.concatenate([np.zeros((3, 1, 3, self.nq)), hole_jac], axis=1), axis=1)
        s = RodState()
        s.q, s.tip_position, s.tip_rotation = q, centres[-1].copy(), rots[-1].copy()
        s.pose_jacobian = np.concatenate([jac[-1], w_cols])
        s.cable_lengths = clen.sum(axis=1)
        s.length_jacobian = np.einsum("jmi,jmia->ja", chat, dchord)          # eq 5 chords: ∂ℓ_j/∂q
        dirs = np.concatenate([np.tile([[[0.0, 0.0, 1.0]]], (3, 1, 1)), chat], axis=1)
        cosang = np.einsum("jmi,jmi->jm", dirs[:, 1:], dirs[:, :-1])
        sinang = np.linalg.norm(np.cross(dirs[:, 1:], dirs[:, :-1]), axis=2)
        s.wrap_angles = np.arctan2(sinang, cosang).sum(axis=1)
        # elastic part
        e, a, b, c = q[0::4], q[1::4], q[2::4], q[3::4]
        r = np.hypot(a, b)
        ub, m_r, curv = self._bending(r)
        f, moment = wrench[:3], wrench[3:]
        s.energy = float(np.sum(0.5 * self.k_axial * e**2 + ub + 0.5 * self.k_twist * c**2)
                         + tensions @ s.cable_lengths - f @ s.tip_position)
        grad = np.zeros(self.nq)
        grad[0::4], grad[1::4], grad[2::4], grad[3::4] = self.k_axial * e, m_r * a, m_r * b, self.k_twist * c
        grad += tensions @ s.length_jacobian - jac[-1].T @ f - w_cols.T @ moment
        s.gradient = grad
        s.hessian = None
        if hessian:
            s.hessian = self._hessian(q, r, m_r, curv, tensions, f, jac, chat, clen, dchord, w_cols)
        return s

    def _hessian(self, q, r, m_r, curv, tensions, f, jac, chat, clen, dchord, w_cols):
        nq = self.nq
        # point weights g_p of Σ_p g_p·p: cable j pulls hole m along ĉ_{m−1} − ĉ_m; tip: −f
        g_holes = tensions[:, None, None] * (chat - np.concatenate([chat[:, 1:], np.zeros((3, 1, 3))], axis=1))
        g = np.concatenate([g_holes.reshape(-1, 3), -f[None]])
        # ∂²p/∂q_α∂q_β = w_α × ∂p/∂q_β (α ≤ β in chain order; 0 for a slide α)
        gw = np.cross(g[:, :, None], w_cols[None], axis=1)                     # (P, 3, nq)
        amat = gw.reshape(-1, nq).T @ jac.reshape(-1, nq)                    # Σ_p (g_p × ω_α)·∂p/∂q_β
        h = np.triu(amat) + np.triu(amat, 1).T
        # chord curvature: T_j/|c| ∇cᵀ (I − ĉĉᵀ) ∇c
        proj = dchord - chat[..., None] * np.einsum("jmi,jmia->jma", chat, dchord)[:, :, None, :]
        h += (proj * (tensions[:, None] / clen)[..., None, None]).reshape(-1, nq).T @ dchord.reshape(-1, nq)
        # elements: axial, bending (isotropic in a, b), twist
        a, b = q[1::4], q[2::4]
        safe = np.where(r > 0, r, 1.0)
        extra = np.where(r > 0, (curv - m_r) / safe**2, 0.0)                  # (M' − M/r)/r²
        idx = np.arange(self.n_elements) * 4
        h[idx, idx] += self.k_axial
        h[idx + 3, idx + 3] += self.k_twist
        h[idx + 1, idx + 1] += m_r + extra * a * a
        h[idx + 2, idx + 2] += m_r + extra * b * b
        h[idx + 1, idx + 2] += extra * a * b
        h[idx + 2, idx + 1] += extra * a * b
        return 0.5 * (h + h.T)

    # ---- statics --------------------------------------------------------------------------
    def factor(self, hessian: np.ndarray):
        """Cholesky of H (a diagonal shift if it is not positive definite): (c, lower)."""
        try:
            return cho_factor(hessian, check_finite=False)
        except np.linalg.LinAlgError:
            shift = 1e-6 * float(np.median(np.abs(np.diag(hessian))))
            while True:
                try:
                    return cho_factor(hessian + shift * np.eye(self.nq), check_finite=False)
                except np.linalg.LinAlgError:
                    shift *= 10

    def solve_static(self, tensions, wrench=None, q0=None, *, tol: float = 1e-12,
                     max_iter: int = 100) -> tuple[np.ndarray, RodState]:
        """Equilibrium ∇V = J_ωᵀM by damped Newton from q0 (default straight).

        Args:
            tensions: (3,) N >= 0 on the rod. wrench: (6,) tip wrench, world frame (default 0).
            q0: (nq,) start. tol: stop when the step's largest entry (m or rad) is below.
        Returns:
            (q (nq,), RodState at q with Hessian). RuntimeError if not converged.
        """
        tensions = array("tensions", tensions, (3,))
        wrench = np.zeros(6) if wrench is None else array("wrench", wrench, (6,))
        q = np.zeros(self.nq) if q0 is None else array("q0", q0, (self.nq,))
        number("tol", tol, 0.0, 1.0, lo_open=True)
        moment_free = not np.any(wrench[3:])

        def merit(st):  # V where it is the potential (no tip moment), else |∇V − J_ωᵀM|
            return st.energy if moment_free else float(np.linalg.norm(st.gradient))

        st = self.state(q, tensions, wrench)
        for _ in range(integer("max_iter", max_iter, 1)):
            step = -cho_solve(self.factor(st.hessian), st.gradient, check_finite=False)
            big = np.abs(step[~self._is_slide]).max(initial=0.0)
            if big > 0.1:                           # at most 0.1 rad per joint per iteration
                step *= 0.1 / big
            alpha = 1.0
            while True:                             # backtracking: the merit must not grow
                trial = self.state(q + alpha * step, tensions, wrench)
                if merit(trial) <= merit(st) + 1e-15 * abs(merit(st)) or alpha < 1e-3:
                    break
                alpha *= 0.5
            q, st = q + alpha * step, trial
            if np.abs(alpha * step).max() < tol:
                return q, st
        raise RuntimeError(f"solve_static: no convergence in {max_iter} iterations (last step "
                           f"{np.abs(alpha * step).max():.3g})")

    def body_pose_jacobian(self, st: RodState) -> np.ndarray:
        """(6, nq): [ṗ_tip (world); ω_tip in the end-disc frame] per q̇."""
        return np.concatenate([st.pose_jacobian[:3], st.tip_rotation.T @ st.pose_jacobian[3:]])
