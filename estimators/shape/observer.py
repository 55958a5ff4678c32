"""SAFE: shape-aware force estimation — a Kalman filter on the tip wrench over the rod statics.

Per sample (docs/model.md, "Shape-aware estimator"), with w = w0 + B x the wrench (B a basis
of the prior's free directions, w0 its fixed part) and T = F_gauge + φ the tensions acting on
the rod (φ the friction state of each cable):

    predict   P ← P + Qc Δt                                   (random walk, Qc = σ_w² I)
    statics   q ← q − H⁻¹ ∇V(q; T, w)                         (one warm-started Newton step)
    linearise C = J_b H⁻¹ J_6ᵀ B,  G = −J_b H⁻¹ ∂ℓᵀ            (implicit function theorem)
    update    ν = [p_mocap − p(q); log(R(q)ᵀ R_mocap)],  R = Rₘ + G Σ_T Gᵀ,
              K = P Cᵀ (C P Cᵀ + R)⁻¹,  x ← x + K ν,  P ← (I − K C) P (I − K C)ᵀ + K R Kᵀ
    shape     q ← q + H⁻¹ J_6ᵀ B Δx
    friction  φ_j ← clip(φ_j + φ_max,j Δℓ_j / δ, ±φ_max,j),  φ_max,j = F_j (e^{μ η_j} − 1)

J_6 is the world-frame tip pose Jacobian, J_b the same with ω in the end-disc frame (the
mocap's orientation noise is body-frame). Inputs are only the raw end-disc pose and the
gauge tensions; no Lc, no q from constant curvature. ``update`` and ``batch`` run the same
compiled filter (_filter_kernel.py): one call for one sample or for the whole log.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from models import RobotParams
from models.validation import boolean, integer, number

from .. import kinematics
from ..measurement import Measurement, MeasurementLog
from ..estimate import Estimate, EstimateLog
from ..projection import Prior
from ._filter_kernel import NOT_CONVERGED, filter_run
from ._observer_kernel import NEWTON_TOO_FAR, finish, linearise, solve_static
from .rod import DiscreteRod, RodState

__all__ = ["SAFE", "CovEstimate", "CovEstimateLog", "FORCE_PRIOR"]

# a pure tip force of any direction: no moments
FORCE_PRIOR = Prior(selection=np.diag([0.0, 0, 0, 1, 1, 1]), target=np.zeros(6))


@dataclass(frozen=True)
class CovEstimate(Estimate):
    """:class:`Estimate` plus covariance: (6, 6) [N², N²·m, N²·m²] of ``wrench``."""

    covariance: np.ndarray


@dataclass(frozen=True)
class CovEstimateLog(EstimateLog):
    """:class:`EstimateLog` plus covariance (N, 6, 6)."""

    covariance: np.ndarray


def _prior_basis(prior: Prior) -> tuple[np.ndarray, np.ndarray]:
    """B (6, k) orthonormal basis of Se's null space (free), w0 (6,) = Wse on Se's range."""
    vals, vecs = np.linalg.eigh(prior.selection)
    free = vals <= 1e-12 * max(1.0, float(np.abs(vals).max()))
    basis = vecs[:, free]
    return basis, prior.target - basis @ (basis.T @ prior.target)


class SAFE:
    """Shape-aware force estimator (module doc); same protocol as the other observers.

    Args:
        model_or_robot: an :class:`~estimators.AnalyticModel` (its params, modulus law and
            friction coefficient are used) or :class:`models.RobotParams` (nominal preset).
        prior: eq 31's Se, Wse; here the directions Se weighs are fixed to Wse, the rest
            (Se's null space) is estimated. Default: no moments (a pure tip force).
        modulus: backbone law for a RobotParams (default "constant"); ignored for a model.
        elements_per_section: the rod's discretisation, independent of any other model's.
        friction: cable friction state (μ from the model or preset); False: φ = 0.
        process_noise: σ_w, N/√s (N·m/√s for moments), random-walk intensity of the wrench.
        initial_std: N, σ of the wrench at the first sample (the filter starts at w = w0).
        position_noise: m, mocap σ per axis.  orientation_noise: rad, mocap σ per body axis.
        tension_noise: N, gauge σ.
        presliding: δ, m, change of the rod's cable length that takes φ across its range
            (stick–slip).
        model_noise: m, σ of model error added to the position noise (rod vs. robot).
        newton_limit: rad; a Newton step bending any joint by more is replaced by a
            converged solve (rod.solve_static) before the update.
        gate: χ² (6 dof) of the innovation above which the update is iterated (IEKF:
            relinearised at the updated wrench), at most ``max_iterations`` times.
        tension_tolerance: N, gauge readings down to −tolerance are clipped to 0.
        moment_table: the rod's smoothed moment law (:class:`~.law.SmoothedMoment`) shared
            with another SAFE of the same modulus law (``self.rod.moment``); None: built.
    """

    name = "SAFE"
    lc_modes = ("shape",)

    def __init__(self, model_or_robot, *, prior: Prior = FORCE_PRIOR, modulus="constant",
                 elements_per_section: int = 3, friction: bool = True, process_noise: float = 0.1,
                 initial_std: float = 0.5, position_noise: float = 0.2e-3, orientation_noise: float = 5e-3,
                 tension_noise: float = 0.01, presliding: float = 0.45e-3, model_noise: float = 0.1e-3,
                 newton_limit: float = 2e-3, gate: float = 30.0, max_iterations: int = 5,
                 tension_tolerance: float = 0.1, moment_table=None) -> None:
        if hasattr(model_or_robot, "params") and hasattr(model_or_robot, "modulus"):
            robot, modulus = model_or_robot.params, model_or_robot.modulus
            mu = model_or_robot.friction_coefficient
        elif isinstance(model_or_robot, RobotParams):
            robot, mu = model_or_robot, model_or_robot.friction_coefficient
        else:
            raise ValueError(f"model_or_robot must be an AnalyticModel or RobotParams, got "
                             f"{type(model_or_robot).__name__}")
        if not isinstance(prior, Prior):
            raise ValueError(f"prior must be an estimators.Prior, got {type(prior).__name__}")
        self.rod = DiscreteRod(robot, elements_per_section=elements_per_section, modulus=modulus,
                               moment_table=moment_table)
        self.prior = prior
        self.basis, self.fixed = _prior_basis(prior)
        if self.basis.shape[1] == 0:
            raise ValueError("prior leaves no wrench direction free (Se has full rank): nothing to estimate")
        self.mu = mu if boolean("friction", friction) else 0.0
        self.process_noise = number("process_noise", process_noise, 0.0, 1e3)
        self.initial_std = number("initial_std", initial_std, 0.0, 1e3, lo_open=True)
        self.position_noise = number("position_noise", position_noise, 0.0, 1.0)
        self.orientation_noise = number("orientation_noise", orientation_noise, 0.0, 1.0)
        self.tension_noise = number("tension_noise", tension_noise, 0.0, 1e3)
        self.presliding = number("presliding", presliding, 0.0, 1.0, lo_open=True)
        self.model_noise = number("model_noise", model_noise, 0.0, 1.0)
        self.tension_tolerance = number("tension_tolerance", tension_tolerance, 0.0, 1e3)
        self.newton_limit = number("newton_limit", newton_limit, 0.0, 1.0, lo_open=True)
        self.gate = number("gate", gate, 0.0, np.inf, lo_open=True)
        self.max_iterations = integer("max_iterations", max_iterations, 1, 100)
        if not self.position_noise + self.model_noise > 0 or not self.orientation_noise > 0:
            raise ValueError("position_noise + model_noise and orientation_noise must be > 0 "
                             "(the filter's measurement covariance must be positive definite)")
        self.reset()

    def reset(self) -> None:
        k = self.basis.shape[1]
        self.x = np.zeros(k)
        self.cov = self.initial_std**2 * np.eye(k)
        self.q: np.ndarray | None = None
        self.friction_state = np.zeros(3)
        self._t = None

    @property
    def wrench(self) -> np.ndarray:
        """(6,) current estimate, world frame."""
        return self.fixed + self.basis @ self.x

    def _tensions(self, tensions: np.ndarray) -> np.ndarray:
        """Gauge readings (..., 3) N clipped to >= 0; ValueError below −tension_tolerance."""
        low = float(tensions.min())
        if low < -self.tension_tolerance:
            raise ValueError(f"tensions must be >= 0 (a cable can only pull; gauge noise down to "
                             f"-{self.tension_tolerance} N is accepted), got min {low!r} N")
        return np.maximum(tensions, 0.0)

    def _start(self, gauge: np.ndarray) -> None:
        """First sample: equilibrium from straight, friction as after monotone loading."""
        q, st = self.rod.solve_static(gauge, self.wrench)
        phi_max = gauge * np.expm1(self.mu * st.wrap_angles)
        self.friction_state = phi_max * np.clip((st.cable_lengths - self.rod.robot.length) / self.presliding, -1, 1)
        self.q, _ = self.rod.solve_static(gauge + self.friction_state, self.wrench, q)

    def _rod_args(self) -> tuple:
        rod, law = self.rod, self.rod.moment
        return (rod.n_sections, rod.k, rod.le, rod.hole_offsets, rod.k_axial, rod.k_twist, rod.k_cable_bend,
                rod.ip_le, law.step, law.m, law.slope, law.u)

    def _linearise(self, q, tensions, gauge, measurement, x0, p0):
        """One IEKF iteration at q (compiled, module doc): (RodState, jac_b, q + dq, dq/dx, C, R, ν,
        φ_max, gain K, Δx, χ² of ν)."""
        wrench = self.wrench
        args = (tensions, gauge, wrench, self.friction_state, self.basis, self.x, x0, p0,
                np.ascontiguousarray(measurement.tip_position, dtype=float),
                np.ascontiguousarray(measurement.tip_rotation, dtype=float), self.mu, self.tension_noise,
                self.position_noise**2 + self.model_noise**2, self.orientation_noise**2, self.newton_limit)
        out = linearise(q, *args, True, *self._rod_args())
        if out[0] == NEWTON_TOO_FAR:
            # far from equilibrium (a load step, a stiff band of the law): converge first
            q, converged = solve_static(q, tensions, wrench, 1e-10, 100, *self._rod_args())
            if not converged:
                raise RuntimeError("SAFE: the rod statics did not converge in 100 Newton iterations "
                                   f"(tensions {tensions.tolist()} N, wrench {wrench.tolist()})")
            out = linearise(q, *args, False, *self._rod_args())
        st = RodState()
        (_, st.energy, st.gradient, st.hessian, st.tip_position, st.tip_rotation, st.pose_jacobian,
         st.cable_lengths, st.length_jacobian, st.wrap_angles) = out[:10]
        st.q = q
        return (st,) + out[10:]

    def update(self, measurement: Measurement) -> CovEstimate:
        gauge = self._tensions(measurement.tensions)[None]
        out = self._run(np.array([measurement.time]), np.ascontiguousarray(measurement.tip_position[None]),
                        np.ascontiguousarray(measurement.tip_rotation[None]), gauge)
        return CovEstimate(time=measurement.time, wrench=out.wrench[0], tau=out.tau[0], q=out.q[0],
                           covariance=out.covariance[0])

    def _run(self, times, tip_position, tip_rotation, gauge) -> CovEstimateLog:
        """The filter over samples (compiled, _filter_kernel.filter_run): times (N,) s,
        tip_position (N, 3) m, tip_rotation (N, 3, 3), gauge (N, 3) N >= 0."""
        n = times.shape[0]
        start = self.q is None
        if start:
            self._start(gauge[0])
        out = CovEstimateLog(time=times.copy(), wrench=np.empty((n, 6)), tau=np.empty((n, 3)), q=np.empty((n, 3)),
                             covariance=np.empty((n, 6, 6)))
        rod = self.rod
        status, index, self.q, self.x, self.cov, self.friction_state = filter_run(
            times, tip_position, tip_rotation, gauge, not start, 0.0 if start else self._t, self.q, self.x,
            self.cov, self.friction_state, self.basis, self.fixed, self.process_noise**2, self.mu,
            self.tension_noise, self.position_noise**2 + self.model_noise**2, self.orientation_noise**2,
            self.newton_limit, self.gate, self.max_iterations, self.presliding, float(rod.robot.length),
            *self._rod_args(), out.wrench, out.tau, out.q, out.covariance)
        if index > 0:
            self._t = float(times[index - 1])
        elif start:  # failed on the first sample: nothing was filtered, the next call starts afresh
            self.q = None
        if status == NOT_CONVERGED:
            tensions = gauge[index] + self.friction_state
            raise RuntimeError("SAFE: the rod statics did not converge in 100 Newton iterations "
                               f"at t = {times[index]:.6g} s (sample {index} of the batch; "
                               f"tensions {tensions.tolist()} N, wrench {self.wrench.tolist()})")
        return out

    def _update_reference(self, measurement: Measurement) -> CovEstimate:
        """:meth:`update` step by step in Python around the compiled linearisation (the
        reference the compiled filter is tested against)."""
        gauge = self._tensions(np.asarray(measurement.tensions, dtype=float))
        if self.q is None:
            self._start(gauge)
        else:  # predict: random walk
            self.cov = self.cov + self.process_noise**2 * (measurement.time - self._t) * np.eye(len(self.x))
        self._t = measurement.time
        tensions = gauge + self.friction_state
        q_prev, x0, p0 = self.q, self.x.copy(), np.ascontiguousarray(self.cov)
        for it in range(self.max_iterations):
            # iterated EKF: relinearise at x_i while the innovation is implausible (χ² gate)
            st, jac_b, q_lin, dq_dx, c_mat, r_mat, nu, phi_max, gain, dx, chi2 = self._linearise(
                self.q, tensions, gauge, measurement, x0, p0)
            self.x = self.x + dx
            self.q = q_lin + dq_dx @ dx
            if it == 0 and chi2 <= self.gate or np.abs(dx).max() < 1e-5:
                break
        self.cov, self.friction_state, dpose = finish(p0, gain, c_mat, r_mat, st.length_jacobian, jac_b, self.q,
                                                      q_prev, st.q, self.friction_state, phi_max, self.presliding)
        return self._estimate(measurement.time, st, dpose)

    def _estimate(self, time: float, st, dpose: np.ndarray) -> CovEstimate:
        w = self.wrench
        rot = st.tip_rotation  # CC-equivalent q of the estimated shape: β, γ of the end disc
        z = rot[:, 2] + rot @ np.array([dpose[4], -dpose[3], 0.0])   # ω × e_z, ω = dpose[3:]
        beta, gamma = math.atan2(math.hypot(z[0], z[1]), z[2]), math.atan2(z[1], z[0])
        q_cc = np.array([beta, gamma, self.rod.robot.length + float(np.sum(self.q[0::4]))])
        tau = kinematics.jacobian(q_cc).T @ w                        # eq 28: τe = J_epᵀ Fe
        return CovEstimate(time=time, wrench=w, tau=tau, q=q_cc,
                           covariance=self.basis @ self.cov @ self.basis.T)

    def batch(self, log: MeasurementLog, *, reset: bool = True) -> CovEstimateLog:
        """reset() (unless ``reset`` is False: continue from the previous samples), then update
        on every sample of ``log``, stacked (one compiled call on the log's arrays)."""
        if reset:
            self.reset()
        return self._run(np.ascontiguousarray(log.time), np.ascontiguousarray(log.tip_position),
                         np.ascontiguousarray(log.tip_rotation), self._tensions(log.tensions))
