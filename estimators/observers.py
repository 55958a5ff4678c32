"""Sensorless tip-wrench observers: IFS baseline, EIFS (eq 32–33), EFOGM (eq 34–41).

Sign convention (docs/model.md): M q̈ + C q̇ + K(q) + Q_f = D(q) F + J_epᵀ Fe, Fe the wrench
the environment applies at the end-disc centre. Each observer estimates τ̂e ≈ J_epᵀ Fe
and maps it to a wrench by eq 31 (:func:`estimators.projection.project_wrench`).

Every observer has ``reset()`` and ``update(measurement) → Estimate``; ``batch(log)``
(and :func:`estimate_batch`) runs a fresh observer over a whole
:class:`~estimators.measurement.MeasurementLog` with vectorised model calls and gives
the same numbers as ``reset()`` followed by ``update`` on every sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _dynamics, _scalar
from ._recurrence import first_order_recurrence
from .lc_modes import LC_MODES, LcSelector
from .measurement import Measurement, MeasurementLog
from .projection import PAPER_PRIOR, Prior, project_wrench
from .velocity import VelocityFilter, velocity_batch

__all__ = ["Estimate", "EstimateLog", "IFS", "EIFS", "EFOGM", "estimate_batch", "ESTIMATORS"]

# IFS (Xu & Simaan): planar tip force only, Fz = 0 and no moments.
_IFS_PRIOR = Prior(selection=np.diag([0.0, 0, 1, 1, 1, 1]), target=np.zeros(6))


@dataclass(frozen=True)
class Estimate:
    """One observer output.

    Attributes:
        time: s.  wrench: (6,) [N, N·m] base frame.  tau: (3,) τ̂e.  q: (3,) q used.
    """

    time: float
    wrench: np.ndarray
    tau: np.ndarray
    q: np.ndarray


@dataclass(frozen=True)
class EstimateLog:
    """Observer outputs over a log: time (N,), wrench (N, 6), tau (N, 3), q (N, 3)."""

    time: np.ndarray
    wrench: np.ndarray
    tau: np.ndarray
    q: np.ndarray


def _check_tensions(tensions: np.ndarray, tolerance: float) -> None:
    # one (3,) sample (finite, checked by Measurement): Python's min beats numpy's reduction
    low = min(tensions.tolist()) if tensions.shape == (3,) else tensions.min()
    if low < -tolerance:
        raise ValueError(f"tensions must be >= 0 (a cable can only pull; gauge noise down to "
                         f"-{tolerance} N is accepted), got min {tensions.min()!r} N")


class _Observer:
    name = ""
    lc_modes: tuple[str, ...] = LC_MODES

    def __init__(self, model, *, lc_mode: str = "constant", q_source: str = "position",
                 prior: Prior = PAPER_PRIOR, nominal_lc: float | None = None,
                 tension_tolerance: float = 0.1) -> None:
        if lc_mode not in self.lc_modes:
            raise ValueError(f"lc_mode = {lc_mode!r} is not supported by {self.name}; "
                             f"choose one of {self.lc_modes}")
        if not isinstance(prior, Prior):
            raise ValueError(f"prior must be an estimators.Prior, got {type(prior).__name__}")
        if not (isinstance(tension_tolerance, (int, float)) and 0 <= tension_tolerance < math.inf):
            raise ValueError(f"tension_tolerance = {tension_tolerance!r} is out of range: must be finite, >= 0 N")
        self.model = model
        self.prior = prior
        self.tension_tolerance = float(tension_tolerance)
        self.lc = LcSelector(model, lc_mode=lc_mode, q_source=q_source, nominal_lc=nominal_lc)
        self.reset()

    @property
    def lc_mode(self) -> str:
        return self.lc.lc_mode

    def reset(self) -> None:
        self.lc.reset()

    def update(self, measurement: Measurement) -> Estimate:
        _check_tensions(measurement.tensions, self.tension_tolerance)
        q = self.lc.q(measurement)
        tau = self._tau(measurement.time, q, measurement.tensions)
        wrench = self._wrench(q, tau)
        return Estimate(time=measurement.time, wrench=wrench, tau=tau, q=q)

    def batch(self, log: MeasurementLog) -> EstimateLog:
        _check_tensions(log.tensions, self.tension_tolerance)
        self.reset()
        q = self.lc.q_batch(log)
        tau = self._tau_batch(log.time, q, log.tensions)
        return EstimateLog(time=log.time.copy(), wrench=self._wrench(q, tau), tau=tau, q=q)

    def _static_tau(self, q: np.ndarray, tensions: np.ndarray, dmat: np.ndarray | None = None) -> np.ndarray:
        if dmat is None:
            dmat = self.model.actuation_matrix(q, check=False)
        # eq 33 (sign per discrepancy 2): τ̂e = K(q) − D(q) F
        return self.model.stiffness_force(q, check=False) - np.einsum("...ij,...j->...i", dmat, tensions)

    def _wrench(self, q: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return project_wrench(self.model.jacobian(q, check=False), tau, self.prior)  # eq 31


class EIFS(_Observer):
    """Extended intrinsic force sensing (eq 32–33): quasi-static, with the axial term.

    Args:
        model: AnalyticModel without hanging masses (the gauges measure the tensions).
        lc_mode: one of constant | measured | model | oracle.
        q_source: position | orientation.
        prior: Se, Wse of eq 31 (default the paper's).
        nominal_lc: m, the ``constant`` mode's Lc (default: from the first sample).
        tension_tolerance: N; gauge readings down to −tolerance (noise on a slack cable)
            are used as they are, lower ones raise ValueError.
    """

    name = "EIFS"

    def _tau(self, t: float, q: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        return np.array(_scalar.static_tau(self.model, q.tolist(), tensions.tolist()))

    def _tau_batch(self, time, q, tensions):
        return self._static_tau(q, tensions)


class IFS(EIFS):
    """Baseline intrinsic force sensing (Xu & Simaan): bending equations only.

    The axial row of τ̂e is dropped and the wrench is restricted to (Fx, Fy): two
    equations, two unknowns. Lc still enters the kinematics (its mode is selectable).
    """

    name = "IFS"

    def _wrench(self, q: np.ndarray, tau: np.ndarray) -> np.ndarray:
        jac = self.model.jacobian(q, check=False)[..., :, :2]
        return project_wrench(jac, tau[..., :2], _IFS_PRIOR)


class EFOGM(_Observer):
    """Generalized-momentum observer (eq 34–41) with the corrected momentum rate.

    ṗ = Cᵀ(q, q̇) q̇ − K(q) − Q_f + D F + τe (discrepancy 5), p = M(q) q̇. The residual obeys
    ṙ = Kp (ṗ − u − r), u = Cᵀq̇ − K − Q_f + D F, so r → τe with ė = −Kp e. Per sample,
    with ṗ − u held at its interval mean, it is integrated exactly (stable for any Kp·Δt):

        r_k = a r_{k−1} + (1 − a) [(p_k − p_{k−1})/Δt − (u_k + u_{k−1})/2],  a = e^{−Kp Δt}.

    r_0 = 0 (the observer assumes no external load at start).

    Args:
        model, lc_mode, q_source, prior, nominal_lc: as :class:`EIFS`.
        gain: Kp > 0, 1/s (paper: 12).
        velocity_cutoff_hz: f_c of the causal q̇ filter (:mod:`estimators.velocity`).
        friction: include Q_f (model.friction_force) in u.
    """

    name = "EFOGM"

    def __init__(self, model, *, gain: float = 12.0, velocity_cutoff_hz: float = 10.0,
                 friction: bool = True, **kwargs) -> None:
        if not (isinstance(gain, (int, float)) and math.isfinite(gain) and gain > 0):
            raise ValueError(f"gain = {gain!r} is out of range: Kp must be finite, > 0")
        self.gain = float(gain)
        self.friction = bool(friction)
        self._velocity = VelocityFilter(velocity_cutoff_hz)
        super().__init__(model, **kwargs)

    def reset(self) -> None:
        super().reset()
        self._velocity.reset()
        self._prev: tuple[float, list[float], list[float]] | None = None
        self._r = [0.0, 0.0, 0.0]

    def _drift(self, q, qd, tensions):
        """p (N, 3) and u (N, 3) = Cᵀq̇ − K − Q_f + D F (batch; one sample: _scalar.drift)."""
        m = self.model
        p, rate = m.momentum_terms(q, qd, check=False)  # M q̇ and Cᵀq̇ from one evaluation of M
        dmat = m.actuation_matrix(q, check=False)  # shared by D F and Q_f
        u = rate - self._static_tau(q, tensions, dmat)
        if self.friction and m.friction_coefficient != 0.0:  # = m.friction_force, D reused
            u = u - _dynamics.friction(m, q, qd, m.total_tensions(tensions), dmat)
        return p, u

    def _tau(self, t: float, q: np.ndarray, tensions: np.ndarray) -> np.ndarray:
        qd = self._velocity.step(t, q)
        p, u = _scalar.drift(self.model, q.tolist(), qd, tensions.tolist(), self.friction)
        if self._prev is not None:
            t0, p0, u0 = self._prev
            dt = t - t0
            a = math.exp(-self.gain * dt)
            # r_k = a r_{k−1} + (1 − a) [(p_k − p_{k−1})/Δt − (u_k + u_{k−1})/2]
            self._r = [a * r + (1 - a) * ((pk - pj) / dt - 0.5 * (uk + uj))
                       for r, pk, pj, uk, uj in zip(self._r, p, p0, u, u0)]
        self._prev = (t, p, u)
        return np.array(self._r)

    def _tau_batch(self, time, q, tensions):
        qd = velocity_batch(time, q, self._velocity.cutoff_hz)
        p, u = self._drift(q, qd, tensions)
        r = np.zeros_like(q)
        if len(time) < 2:
            return r
        dt = np.diff(time)
        w = (p[1:] - p[:-1]) / dt[:, None] - 0.5 * (u[1:] + u[:-1])
        a = np.exp(-self.gain * dt)
        r[1:] = first_order_recurrence(a, (1 - a)[:, None] * w, np.zeros(3))
        return r


ESTIMATORS = {"IFS": IFS, "EIFS": EIFS, "EFOGM": EFOGM}


def estimate_batch(estimator: _Observer, log: MeasurementLog) -> EstimateLog:
    """Run ``estimator`` (reset first) over ``log``; equals the update loop to ~1e-12."""
    return estimator.batch(log)
