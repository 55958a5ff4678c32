"""The typed stages every estimator scenario runs, and their data types.

    simulate(...)              -> MeasurementLog (+ frames)      (per experiment)
    estimate(log, observers)   -> {ObserverKey: EstimateLog}     (also runs on a lab log)
    score_forces(estimates, …) -> {ObserverKey: ForceScore}
    to_result(...)             -> ScenarioResult                 (per experiment; names, paths
                                                                 and columns formed in scenarios.io)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from estimators import AnalyticModel, MeasurementLog
from estimators.observers import ESTIMATORS, EstimateLog
from estimators.projection import Prior
from scenarios.io import names

__all__ = ["ObserverKey", "ForceScore", "build_observers", "estimate", "score_forces", "validity_warnings", "AXES"]

AXES = ("x", "y", "z")


@dataclass(frozen=True, order=True)
class ObserverKey:
    """One observer run: estimator name (IFS, EIFS, EFOGM) × Lc mode."""

    estimator: str
    lc_mode: str

    @property
    def label(self) -> str:
        """Series source / arrow label, e.g. ``EIFS/constant`` (spelled by ``scenarios.io.names``)."""
        return names.observer(self.estimator, self.lc_mode)


@dataclass(frozen=True)
class ForceScore:
    """An estimate's tip-force error against the truth.

    Attributes:
        error: (N, 3) N, estimated − true force, every sample.
        mae: (3,) N, mean |error| per axis over the scored window.
        mae_norm: N, mean |ΔF| (Euclidean norm of the error) over the window.
    """

    error: np.ndarray
    mae: np.ndarray
    mae_norm: float

    def as_dict(self) -> dict[str, float]:
        """{"x", "y", "z", "norm"}: N."""
        return {**{ax: float(self.mae[a]) for a, ax in enumerate(AXES)}, "norm": self.mae_norm}


def build_observers(model: AnalyticModel, *, estimators, lc_modes, q_source: str, prior: Prior,
                    efogm: dict | None = None) -> dict[ObserverKey, object]:
    """Fresh observers for every estimator × Lc mode it supports, in the given order.

    Args:
        efogm: extra keyword arguments of EFOGM (gain, velocity_cutoff_hz, friction).
    """
    out = {}
    for name in estimators:
        cls = ESTIMATORS[name]
        for mode in lc_modes:
            if mode not in cls.lc_modes:
                continue
            kwargs = {"lc_mode": mode, "q_source": q_source, "prior": prior}
            if name == "EFOGM":
                kwargs.update(efogm or {})
            out[ObserverKey(name, mode)] = cls(model, **kwargs)
    return out


def estimate(log: MeasurementLog, observers: dict) -> dict:
    """Run every observer over ``log`` (simulated or recorded): {key: EstimateLog}."""
    return {key: obs.batch(log) for key, obs in observers.items()}


def score_forces(estimates: dict[ObserverKey, EstimateLog], true_force: np.ndarray,
                 window: np.ndarray) -> dict[ObserverKey, ForceScore]:
    """Force error of each estimate against ``true_force`` (N, 3) N, MAE over ``window`` (N,) bool."""
    out = {}
    for key, est in estimates.items():
        err = est.wrench[:, :3] - true_force
        out[key] = ForceScore(error=err, mae=np.array([np.mean(np.abs(err[window, a])) for a in range(3)]),
                              mae_norm=float(np.mean(np.linalg.norm(err[window], axis=1))))
    return out


def validity_warnings(robot, true_beta, *, what: str = "the twin's beta") -> list[str]:
    """Warnings for a run beyond the model's validity: max |β| (rad) over ``true_beta`` (N,)
    above ``robot.validity_beta`` = 0.2 n (the paper's constant-curvature cable limit)."""
    b = np.abs(np.asarray(true_beta, dtype=float))
    if b.size == 0 or not np.all(np.isfinite(b)):
        return [] if b.size == 0 else [f"{what} is not finite in every sample"]
    peak, limit = float(np.max(b)), float(robot.validity_beta)
    if peak <= limit:
        return []
    return [f"{what} reached {peak:.3g} rad, beyond the model's validity limit 0.2 n = {limit:.3g} rad "
            f"({robot.name}, n = {robot.n_sections}): the estimators run outside their model's range"]
