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
from estimators.lc_modes import LC_MODES
from estimators.lc_simulated import shared_batches
from estimators.observers import OBSERVERS, EstimateLog
from estimators.projection import PAPER_PRIOR, Prior
from scenarios.experiments.stage_clock import stage
from scenarios.io import names

__all__ = ["ObserverKey", "ForceScore", "build_observers", "estimate", "score_forces", "score_covariance",
           "error_statistics", "AXES", "PRIORS", "PRIOR_NAMES", "paper_law", "validity_warnings"]

AXES = ("x", "y", "z")

# eq 31 priors: "paper" = Se diag(0,1,0,1,1,1), Wse [1,0,1,0,0,0] (Fy = 0, no moments);
# "force" = no moments only (a pure tip force of any direction)
PRIORS = {"paper": PAPER_PRIOR, "force": Prior(selection=np.diag([0.0, 0, 0, 1, 1, 1]), target=np.zeros(6))}
PRIOR_NAMES = tuple(PRIORS)

_PAPER_LAW = {3: "eq45", 7: "eq46"}  # the paper's with-external-force corrections


def paper_law(robot) -> str:
    """The paper's NiTi modulus law for ``robot`` (eq45 for 3 discs, eq46 otherwise)."""
    return _PAPER_LAW.get(robot.n_discs, "eq46")


@dataclass(frozen=True, order=True)
class ObserverKey:
    """One observer run: estimator name (IFS, EIFS, EFOGM, SAFE, SAFE-Fz0) × Lc mode ("shape" for SAFE)."""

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
        error: (N, 3) N, estimated − true force, every sample (None when scored in segments:
            ``scenarios.experiments.push_stream``).
        mae: (3,) N, mean |error| per axis over the scored window.
        mae_norm: N, mean |ΔF| (Euclidean norm of the error) over the window.
    """

    error: np.ndarray
    mae: np.ndarray
    mae_norm: float
    statistics: dict | None = None

    def as_dict(self) -> dict[str, float]:
        """{"x", "y", "z", "norm"}: N."""
        return {**{ax: float(self.mae[a]) for a, ax in enumerate(AXES)}, "norm": self.mae_norm}


def error_statistics(error: np.ndarray, mask: np.ndarray) -> dict[str, dict[str, float]] | None:
    """MAE, RMS and max |error| per axis and of |ΔF| over ``mask`` (N,) bool; error (N, 3) N.

    Returns {"mae" | "rms" | "max": {"x", "y", "z", "norm"}} in N, or None for an empty mask."""
    if not np.any(mask):
        return None
    e = error[mask]
    cols = {**{ax: np.abs(e[:, a]) for a, ax in enumerate(AXES)}, "norm": np.linalg.norm(e, axis=1)}
    return {"mae": {k: float(np.mean(v)) for k, v in cols.items()},
            "rms": {k: float(np.sqrt(np.mean(v ** 2))) for k, v in cols.items()},
            "max": {k: float(np.max(v)) for k, v in cols.items()}}


def build_observers(model: AnalyticModel, *, estimators, lc_modes, q_source: str, prior: Prior,
                    efogm: dict | None = None, safe: dict | None = None) -> dict[ObserverKey, object]:
    """Fresh observers for every estimator × Lc mode it supports, in the given order.

    An observer without an Lc mode (SAFE, SAFE-Fz0: mode "shape") runs once, whatever
    ``lc_modes`` lists, with its own prior (SAFE: no moments, Fx, Fy, Fz free; SAFE-Fz0:
    Fz = 0 too); ``prior`` is the CC observers' eq 31 prior. The shape-aware observers share
    one smoothed moment law of the model's modulus law (built by the first of them).

    Args:
        efogm: extra keyword arguments of EFOGM (gain, velocity_cutoff_hz, friction).
        safe: extra keyword arguments of SAFE and SAFE-Fz0 (position_noise, ...).
    """
    out, table = {}, {}
    for name in estimators:
        cls = OBSERVERS[name]
        if set(cls.lc_modes).isdisjoint(LC_MODES):
            for mode in cls.lc_modes:
                obs = out[ObserverKey(name, mode)] = cls(model, **(safe or {}), **table)
                table = {"moment_table": obs.rod.moment}
            continue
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
    out = {}
    with shared_batches():   # the simulated Lc once for the observers sharing a model
        for key, obs in observers.items():
            with stage(f"estimate: {key.label}"):
                out[key] = obs.batch(log)
    return out


def score_forces(estimates: dict[ObserverKey, EstimateLog], true_force: np.ndarray,
                 window: np.ndarray, phases: dict[str, np.ndarray] | None = None) -> dict[ObserverKey, ForceScore]:
    """Force error of each estimate against ``true_force`` (N, 3) N, MAE over ``window`` (N,) bool.

    ``phases``: {name: (N,) bool}, e.g. loading / unloading; ForceScore.statistics then holds
    :func:`error_statistics` for "all" (the window) and each phase."""
    out = {}
    for key, est in estimates.items():
        err = est.wrench[:, :3] - true_force
        stats = None
        if phases is not None:
            stats = {"all": error_statistics(err, window),
                     **{name: error_statistics(err, window & m) for name, m in phases.items()}}
        out[key] = ForceScore(error=err, mae=np.array([np.mean(np.abs(err[window, a])) for a in range(3)]),
                              mae_norm=float(np.mean(np.linalg.norm(err[window], axis=1))), statistics=stats)
    return out


def score_covariance(estimate: EstimateLog, score: ForceScore, window: np.ndarray) -> dict | None:
    """Reported force covariance vs the measured error over ``window`` (None without covariance).

    Per axis a with a free force (predicted variance > 0 somewhere in the window):
    ``sigma_mean_N`` = mean √P_aa, ``error_std_N`` / ``error_rms_N`` = std / RMS of the error.
    ``nees_mean`` = mean over the window of eᵀ P⁻¹ e on the free axes (``nees_dof`` of them;
    a consistent filter gives ≈ nees_dof).
    """
    cov = getattr(estimate, "covariance", None)
    if cov is None:
        return None
    p = cov[window][:, :3, :3]
    free = [a for a in range(3) if np.max(p[:, a, a]) > 0.0]
    err = score.error[window][:, free]
    p = p[:, free][:, :, free]
    nees = np.einsum("ni,ni->n", err, np.linalg.solve(p, err[..., None])[..., 0])
    per_axis = {"sigma_mean_N": np.sqrt(np.maximum(np.diagonal(p, axis1=1, axis2=2), 0.0)).mean(axis=0),
                "error_std_N": err.std(axis=0), "error_rms_N": np.sqrt(np.mean(err**2, axis=0))}
    out = {k: {AXES[a]: float(v[i]) for i, a in enumerate(free)} for k, v in per_axis.items()}
    return {**out, "nees_mean": float(nees.mean()), "nees_dof": len(free)}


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
