"""Sensorless tip-wrench observers: IFS baseline, EIFS (eq 32–33), EFOGM (eq 34–41).

Sign convention (docs/model.md): M q̈ + C q̇ + K(q) + Q_f = D(q) F + J_epᵀ Fe, Fe the wrench
the environment applies at the end-disc centre. Each observer estimates τ̂e ≈ J_epᵀ Fe
and maps it to a wrench by eq 31 (:func:`estimators.projection.project_wrench`).

Every observer has ``reset()`` and ``update(measurement) → Estimate``; ``batch(log)``
(and :func:`estimate_batch`) runs a fresh observer over a whole
:class:`~estimators.measurement.MeasurementLog`. Both run one compiled kernel per sample
(:func:`estimators._observer_kernels.observer_sample`): the batch is a compiled loop over
it (:func:`~estimators._observer_kernels.observer_batch`) and ``update`` that loop over one
row, so a batch gives exactly the numbers of ``reset()`` followed by ``update`` on every
sample, and ``batch(segment, reset=False)`` over consecutive segments of a log
(``MeasurementLog.segment``) exactly the numbers of one batch over the whole log.

``ESTIMATORS`` holds these three; ``OBSERVERS`` adds the shape-aware SAFE
(:mod:`estimators.shape`) and SAFE-Fz0 (SAFE with IFS's prior), which take no Lc mode.
"""

from __future__ import annotations

import math

import numpy as np

from . import _observer_kernels as ok
from .estimate import Estimate, EstimateLog
from .lc_modes import LC_MODES, LcSelector
from .measurement import Measurement, MeasurementLog
from .projection import PAPER_PRIOR, Prior
from .shape import SAFE
from .velocity import VelocityFilter

__all__ = ["Estimate", "EstimateLog", "IFS", "EIFS", "EFOGM", "SAFE", "SAFE_Fz0", "estimate_batch", "ESTIMATORS",
           "OBSERVERS"]

# IFS (Xu & Simaan): planar tip force only, Fz = 0 and no moments.
# EFOGM's Q_f sliding signal: trend cut-off f_s Hz and deadband m/s (docs/estimators.md); the
# default (0, 0) is the plain q̇. For the default lab noise: f_s = 0.2 Hz (lag 1/(2π f_s) ≈ 0.8 s,
# sliding-speed noise 7 → 0.08 mm/s) and δ = 0.08 mm/s (1 σ of that trend at rest)
FRICTION_CUTOFF_HZ = 0.0
FRICTION_DEADBAND = 0.0
NOISE_TREND_CUTOFF_HZ, NOISE_TREND_DEADBAND = 0.2, 0.08e-3
_IFS_PRIOR = Prior(selection=np.diag([0.0, 0, 1, 1, 1, 1]), target=np.zeros(6))


def _check_tensions(tensions: np.ndarray, tolerance: float) -> None:
    # one (3,) sample (finite, checked by Measurement): Python's min beats numpy's reduction
    low = min(tensions.tolist()) if tensions.shape == (3,) else tensions.min()
    if low < -tolerance:
        raise ValueError(f"tensions must be >= 0 (a cable can only pull; gauge noise down to "
                         f"-{tolerance} N is accepted), got min {tensions.min()!r} N")


def _settings(kind: int, prior: Prior, *, gain=0.0, cutoff_hz=0.0, friction=False,
              delta=1e-12, rho=1e-12, friction_cutoff_hz=0.0, deadband=0.0) -> np.ndarray:
    """An observer's packed settings (layout: :mod:`estimators._observer_kernels`)."""
    cfg = np.zeros(ok.SETTINGS_SIZE)
    cfg[[ok.KIND, ok.GAIN, ok.CUTOFF, ok.FRICTION, ok.DELTA, ok.RHO]] = kind, gain, cutoff_hz, friction, delta, rho
    cfg[[ok.FRICTION_CUTOFF, ok.DEADBAND]] = friction_cutoff_hz, deadband
    cfg[ok.CLOSED] = prior.closed_form(2 if kind == ok.IFS else 3)
    cfg[ok.SE:ok.SE + 36] = prior.selection.ravel()
    cfg[ok.SW:ok.SW + 6] = prior.selection @ prior.target
    cfg[ok.WSE:ok.WSE + 6] = prior.target
    diagonal = np.diag(prior.selection)
    free = np.flatnonzero(diagonal == 0.0)[:3]
    cfg[ok.FREE:ok.FREE + free.size] = free
    cfg[ok.NFREE] = np.count_nonzero(diagonal == 0.0)
    cfg[ok.SINV:ok.SINV + 6] = [0.0 if s == 0.0 else 1.0 / s for s in diagonal]
    return cfg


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
        self._par = model.record.packed
        self._cfg = self._settings()
        self._state = np.zeros(ok.STATE_SIZE)
        self._ws = np.empty(ok.WS_SIZE)
        self._row_time, self._row_tensions = np.empty(1), np.empty((1, 3))  # update's one-row input
        self.reset()

    def _settings(self) -> np.ndarray:
        return _settings(ok.EIFS, self.prior)

    @property
    def lc_mode(self) -> str:
        return self.lc.lc_mode

    def reset(self) -> None:
        self.lc.reset()
        self._state[:] = 0.0

    def update(self, measurement: Measurement) -> Estimate:
        _check_tensions(measurement.tensions, self.tension_tolerance)
        q = self.lc.q(measurement)
        tau, wrench = np.empty((1, 3)), np.empty((1, 6))
        t_prev = self._state[ok.T_PREV]
        self._row_time[0] = measurement.time
        self._row_tensions[0] = measurement.tensions
        code, _ = ok.observer_batch(self._par, self._cfg, self._state, self._row_time, q.reshape(1, 3),
                                    self._row_tensions, self._ws, tau, wrench)
        if code != ok.OK:
            _raise(code, f"got t = {measurement.time!r} after {t_prev!r}")
        return Estimate(time=measurement.time, wrench=wrench[0], tau=tau[0], q=q)

    def batch(self, log: MeasurementLog, *, reset: bool = True) -> EstimateLog:
        """Every sample of ``log``; ``reset=False`` continues from the state the previous samples
        left (a log run in consecutive segments gives the numbers of one batch over it)."""
        _check_tensions(log.tensions, self.tension_tolerance)
        if reset:
            self.reset()
        q = np.ascontiguousarray(self.lc.q_batch(log, reset=reset))
        n = len(log.time)
        tau, wrench = np.empty((n, 3)), np.empty((n, 6))
        code, row = ok.observer_batch(self._par, self._cfg, self._state, np.ascontiguousarray(log.time, dtype=float),
                                      q, np.ascontiguousarray(log.tensions, dtype=float), self._ws, tau, wrench)
        if code != ok.OK:
            _raise(code, f"sample {row} at t = {log.time[row]!r}")
        return EstimateLog(time=log.time.copy(), wrench=wrench, tau=tau, q=q)


def _raise(code: int, where: str):
    if code == ok.TIME_NOT_INCREASING:
        raise ValueError(f"time must increase: {where}")
    raise np.linalg.LinAlgError(f"eq 31 KKT system singular ({where})")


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


class IFS(EIFS):
    """Baseline intrinsic force sensing (Xu & Simaan): bending equations only.

    The axial row of τ̂e is dropped and the wrench is restricted to (Fx, Fy): two
    equations, two unknowns. Lc still enters the kinematics (its mode is selectable).
    """

    name = "IFS"

    def _settings(self) -> np.ndarray:
        return _settings(ok.IFS, _IFS_PRIOR)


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
        friction_cutoff_hz: f_s of the slow trend of q̇ that gives Q_f its sliding direction
            and speed (first-order low-pass on the filtered q̇; 0: q̇ itself).
        friction_deadband: m/s, each cable's sliding speed shrunk towards 0 by this much
            (sized to the trend's noise at rest; docs/estimators.md).
    """

    name = "EFOGM"

    def __init__(self, model, *, gain: float = 12.0, velocity_cutoff_hz: float = 10.0,
                 friction: bool = True, friction_cutoff_hz: float = FRICTION_CUTOFF_HZ,
                 friction_deadband: float = FRICTION_DEADBAND, **kwargs) -> None:
        if not (isinstance(gain, (int, float)) and math.isfinite(gain) and gain > 0):
            raise ValueError(f"gain = {gain!r} is out of range: Kp must be finite, > 0")
        for name, v, top in (("friction_cutoff_hz", friction_cutoff_hz, 1e4), ("friction_deadband", friction_deadband, 1.0)):
            if not (isinstance(v, (int, float)) and 0 <= v <= top):
                raise ValueError(f"{name} = {v!r} is out of range: must be in [0, {top:g}]")
        self.friction_cutoff_hz, self.friction_deadband = float(friction_cutoff_hz), float(friction_deadband)
        self.gain = float(gain)
        self.friction = bool(friction)
        self.velocity_cutoff_hz = VelocityFilter(velocity_cutoff_hz).cutoff_hz  # validated
        super().__init__(model, **kwargs)

    def _settings(self) -> np.ndarray:
        return _settings(ok.EFOGM, self.prior, gain=self.gain, cutoff_hz=self.velocity_cutoff_hz,
                         friction=self.friction, friction_cutoff_hz=self.friction_cutoff_hz,
                         deadband=self.friction_deadband)


class SAFE_Fz0(SAFE):
    """SAFE (:mod:`estimators.shape`) with IFS's prior: Fz = 0 and no moments (a lateral push).

    Args: as :class:`~estimators.shape.SAFE`, whose ``prior`` this class fixes.
    """

    name = "SAFE-Fz0"

    def __init__(self, model_or_robot, **kwargs) -> None:
        if "prior" in kwargs:
            raise ValueError("SAFE-Fz0 fixes its prior (Fz = 0, no moments); use SAFE for another prior")
        super().__init__(model_or_robot, prior=_IFS_PRIOR, **kwargs)


# the constant-curvature observers: lc_mode / q_source / prior keywords, compiled kernels
ESTIMATORS = {"IFS": IFS, "EIFS": EIFS, "EFOGM": EFOGM}
# every observer a scenario can run; the shape-aware ones have the single mode "shape"
OBSERVERS = {**ESTIMATORS, "SAFE": SAFE, "SAFE-Fz0": SAFE_Fz0}


def estimate_batch(estimator: _Observer, log: MeasurementLog) -> EstimateLog:
    """Run ``estimator`` (reset first) over ``log``; equals the update loop to ~1e-12."""
    return estimator.batch(log)
