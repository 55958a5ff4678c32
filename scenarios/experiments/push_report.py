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

__all__ = ["RAMP_FLOOR", "RelativeErrorStats", "Collector", "relative_errors", "add_to_summary"]

RAMP_FLOOR = 0.2


class RelativeErrorStats:
    """Running ``at_peak``, ``max_ramp`` and ``max_full_scale`` (module doc) of one estimate."""

    def __init__(self) -> None:
        self.peak_sum, self.peak_n, self.ramp_max, self.window_max = 0.0, 0, None, None

    def add(self, abs_error: np.ndarray, f: np.ndarray, window: np.ndarray, peak: np.ndarray,
            ramp: np.ndarray) -> None:
        """abs_error, f: (n,) |ΔFx|, |Fx| N; window, peak, ramp: (n,) bool of the same samples."""
        pk = peak & (f > 0.0)
        if pk.any():
            self.peak_sum += float(np.sum(abs_error[pk] / f[pk]))
            self.peak_n += int(pk.sum())
        if ramp.any():
            m = float(np.max(abs_error[ramp] / f[ramp]))
            self.ramp_max = m if self.ramp_max is None else max(self.ramp_max, m)
        if window.any():
            m = float(np.max(abs_error[window]))
            self.window_max = m if self.window_max is None else max(self.window_max, m)

    def result(self, f_max: float) -> dict:
        return {"at_peak": self.peak_sum / self.peak_n if self.peak_n else None, "max_ramp": self.ramp_max,
                "max_full_scale": None if self.window_max is None else self.window_max / f_max}


class Collector:
    """What the report needs of every estimate, gathered segment by segment (flat memory):
    the relative-error statistics, the error at the peak samples and, for an observer that
    reports one (SAFE), its covariance at the last peak sample."""

    def __init__(self, run, axis: int = 0) -> None:
        true_force = run.log.true_wrench[:, :3]
        self.axis, self.window = axis, run.window
        self.f = np.abs(true_force[:, axis])
        norm = np.linalg.norm(true_force[run.window], axis=1)
        self.f_max = float(np.max(norm)) if norm.size else 0.0
        self.active = self.f_max > 0.0
        if self.active:
            self.peak = peak_mask(run.window, true_force)
            self.ramp = run.window & (self.f >= RAMP_FLOOR * self.f_max)
            self.last_peak = int(np.flatnonzero(self.peak)[-1])
        self.relative: dict = {}
        self.peak_error: dict = {}
        self.peak_covariance: dict = {}

    def add(self, key, start: int, error: np.ndarray, output) -> None:
        """error (n, 3) N of samples start..start+n; output: the observer's estimate of them."""
        if not self.active:
            return
        sl = slice(start, start + len(error))
        self.relative.setdefault(key, RelativeErrorStats()).add(
            np.abs(error[:, self.axis]), self.f[sl], self.window[sl], self.peak[sl], self.ramp[sl])
        self.peak_error.setdefault(key, []).append(error[self.peak[sl]])
        cov = getattr(output, "covariance", None)
        if cov is not None and sl.start <= self.last_peak < sl.stop:
            self.peak_covariance[key] = np.array(cov[self.last_peak - start])

    def relative_errors(self) -> dict:
        out: dict = {}
        for key, acc in self.relative.items():
            out.setdefault(key.estimator, {})[key.lc_mode] = acc.result(self.f_max)
        return out

    def errors_at_peak(self) -> dict:
        """{key: (M, 3) N} the error at the peak samples."""
        return {key: np.concatenate(parts) if parts else np.zeros((0, 3)) for key, parts in self.peak_error.items()}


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
        acc = RelativeErrorStats()
        acc.add(np.abs(sc.error[:, axis]), f, window, peak, ramp)
        out.setdefault(key.estimator, {})[key.lc_mode] = acc.result(f_max)
    return out


def add_to_summary(summary: dict, config, run, observers: dict, collector: Collector, model, seed: int) -> None:
    """Adds ``relative_error`` and ``observability`` to a push result's ``summary`` (in place),
    from a :class:`Collector` that saw every estimate."""
    if not collector.active:
        return
    summary["relative_error"] = collector.relative_errors()
    summary["observability"] = observability_summary(config, run, observers, collector.errors_at_peak(),
                                                     collector.peak_covariance, model=model, seed=seed)
