"""The push's extra reports in its summary: the relative Fx error and the observability.

``relative_error``: the relative force error along the push, the form of Ref [6]'s "up to 28 % Fx error when axial
compression is ignored" (the paper, §4.2: Ref [6] is cited for the maximum Fx error of a
method that ignores the axial compression).

For a push of peak |F| = F_max, per estimator × Lc mode, with ΔFx = F̂x − Fx:

* ``at_peak``: mean |ΔFx| / |Fx| over the samples at the peak (|F| ≥ 99 % of F_max);
* ``max_ramp``: max |ΔFx| / |Fx| over the window's samples with |Fx| ≥ ``RAMP_FLOOR`` · F_max
  (the ratio is unbounded as Fx → 0, so the start of the ramp is left out);
* ``max_full_scale``: max |ΔFx| over the window / F_max.

``observability``: :func:`scenarios.experiments.push_observability.observability_summary`.
"""

from __future__ import annotations

import numpy as np

from scenarios.experiments.push_observability import observability_summary, peak_mask

__all__ = ["RAMP_FLOOR", "relative_errors", "add_to_summary"]

RAMP_FLOOR = 0.2


def relative_errors(scores: dict, true_force: np.ndarray, window: np.ndarray, peak: np.ndarray,
                    axis: int = 0) -> dict:
    """{estimator: {Lc mode: {at_peak, max_ramp, max_full_scale}}} (fractions, module doc).

    Args:
        scores: {ObserverKey: ForceScore} (error (N, 3) N).
        true_force: (N, 3) N; window, peak: (N,) bool (the scored window, the peak samples).
        axis: 0 = Fx.
    """
    f = np.abs(true_force[:, axis])
    f_max = float(np.max(np.linalg.norm(true_force[window], axis=1)))
    if not f_max > 0.0:
        return {}
    ramp = window & (f >= RAMP_FLOOR * f_max)
    out: dict = {}
    for key, sc in scores.items():
        e = np.abs(sc.error[:, axis])
        pk = peak & (f > 0.0)
        out.setdefault(key.estimator, {})[key.lc_mode] = {
            "at_peak": float(np.mean(e[pk] / f[pk])) if pk.any() else None,
            "max_ramp": float(np.max(e[ramp] / f[ramp])) if ramp.any() else None,
            "max_full_scale": float(np.max(e[window]) / f_max)}
    return out


def add_to_summary(summary: dict, config, run, observers: dict, estimates: dict, scores: dict, model,
                   seed: int) -> None:
    """Adds ``relative_error`` and ``observability`` to a push result's ``summary`` (in place)."""
    true_force = run.log.true_wrench[:, :3]
    if not np.any(np.linalg.norm(true_force[run.window], axis=1) > 0.0):
        return
    peak = peak_mask(run.window, true_force)
    summary["relative_error"] = relative_errors(scores, true_force, run.window, peak)
    summary["observability"] = observability_summary(config, run, observers, estimates, scores, model=model,
                                                     seed=seed)
