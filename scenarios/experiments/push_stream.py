"""The push experiment's estimate, score and to_result stages over the log in segments.

Memory stays flat in simulated time: every observer runs over one segment of SEGMENT samples
at a time, its state carried to the next (``batch(segment, reset=False)``: the numbers of one
batch over the whole log); each segment's errors go into running sums (MAE, RMS, max per axis
and of |ΔF|, for the window and each phase; the covariance consistency) and its estimated
series to a :class:`~scenarios.io.spool.SeriesSpool` on disk, so no EstimateLog, error array
or estimated series of the whole run is ever held. The scores equal
:func:`scenarios.experiments.pipeline.score_forces` / ``score_covariance`` up to the order
of summation (~1e-15 relative); the series are the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from estimators.lc_modes import USES_KNOWN_PUSH
from estimators.lc_simulated import shared_batches
from scenarios.experiments._error_kernel import error_sums
from scenarios.experiments.pipeline import AXES, ForceScore, ObserverKey, validity_warnings
from scenarios.experiments.stage_clock import stage
from scenarios.io import names
from scenarios.io.config import config_to_dict
from scenarios.io.results import ScenarioResult
from scenarios.io.spool import SeriesSpool

__all__ = ["SEGMENT", "ErrorStats", "error_columns", "segment_errors", "CovarianceStats", "Streamed",
           "estimate_and_score", "lab_series", "summary", "to_result", "stream_scores"]

SEGMENT = 4096  # samples per segment (34 s at the default 120 Hz)


class ErrorStats:
    """Running MAE, RMS and max of |error| per axis and of |ΔF| over the samples added:
    :func:`scenarios.experiments.pipeline.error_statistics` of all of them at once."""

    def __init__(self) -> None:
        self.n = 0
        self.abs_sum, self.sq_sum, self.max = np.zeros(4), np.zeros(4), np.full(4, -np.inf)

    def add(self, error: np.ndarray, mask: np.ndarray) -> None:
        """error (M, 3) N, mask (M,) bool: the samples that count."""
        self.add_columns(error_columns(error), mask)

    def add_columns(self, columns: np.ndarray, mask: np.ndarray) -> None:
        """:meth:`add` of the error's :func:`error_columns` (4, M) (one evaluation for several masks)."""
        cols = np.ascontiguousarray(columns[:, mask])
        if cols.shape[1] == 0:
            return
        # each of |e_x|, |e_y|, |e_z|, |ΔF| summed along its contiguous row (numpy's pairwise sum, as np.mean)
        self.n += cols.shape[1]
        self.abs_sum += cols.sum(axis=1)
        self.sq_sum += (cols * cols).sum(axis=1)
        self.max = np.maximum(self.max, cols.max(axis=1))

    def add_sums(self, count: int, abs_sum: np.ndarray, sq_sum: np.ndarray, peak: np.ndarray) -> None:
        """:meth:`add_columns` from the masked columns' sums (:func:`segment_errors`): ``count`` samples,
        Σ|·| (4,), Σ|·|² (4,) and the maxima (4,) of |e_x|, |e_y|, |e_z|, |ΔF|."""
        if count == 0:
            return
        self.n += count
        self.abs_sum += abs_sum
        self.sq_sum += sq_sum
        self.max = np.maximum(self.max, peak)

    def statistics(self) -> dict[str, dict[str, float]] | None:
        """{"mae" | "rms" | "max": {"x", "y", "z", "norm"}} N, or None if nothing was added."""
        if self.n == 0:
            return None
        keys = (*AXES, "norm")
        return {"mae": {k: float(v) for k, v in zip(keys, self.abs_sum / self.n)},
                "rms": {k: float(v) for k, v in zip(keys, np.sqrt(self.sq_sum / self.n))},
                "max": {k: float(v) for k, v in zip(keys, self.max)}}


def error_columns(error: np.ndarray) -> np.ndarray:
    """(4, M) |e_x|, |e_y|, |e_z|, |ΔF| N of the error (M, 3) N, each row contiguous."""
    cols = np.empty((4, error.shape[0]))
    np.abs(error.T, out=cols[:3])
    cols[3] = np.linalg.norm(error, axis=1)
    return cols


def segment_errors(wrench: np.ndarray, true_force: np.ndarray, masks: np.ndarray) -> tuple:
    """One segment's error e = wrench[:, :3] − true_force (n, 3) N, its :func:`error_columns` (4, n)
    and, per row of ``masks`` (k, n) bool, (count, Σ|·| (4,), Σ|·|² (4,), max (4,)) for
    :meth:`ErrorStats.add_sums`: the numbers of ``error_columns`` and ``add_columns`` (one compiled
    pass, ``scenarios.experiments._error_kernel``)."""
    n, k = true_force.shape[0], masks.shape[0]
    err, cols = np.empty((n, 3)), np.empty((4, n))
    abs_sum, sq_sum, peak, count = np.empty((k, 4)), np.empty((k, 4)), np.empty((k, 4)), np.empty(k, dtype=np.int64)
    error_sums(np.ascontiguousarray(wrench, dtype=float), true_force, masks, err, cols, abs_sum, sq_sum, peak, count)
    return err, cols, [(int(c), a, q, p) for c, a, q, p in zip(count, abs_sum, sq_sum, peak)]


class CovarianceStats:
    """Running ``score_covariance``: mean predicted σ, error std and RMS per free axis, mean NEES.

    A free axis has a predicted variance > 0; which axes are free is fixed by the observer's
    prior, and a segment disagreeing with the earlier ones is an error."""

    def __init__(self) -> None:
        self.n, self.free = 0, None
        self.sigma_sum, self.mean, self.m2, self.sq_sum = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
        self.nees_sum = 0.0

    def add(self, covariance: np.ndarray, error: np.ndarray, mask: np.ndarray) -> None:
        """covariance (M, 6, 6), error (M, 3) N, mask (M,) bool."""
        p, e = covariance[mask][:, :3, :3], error[mask]
        m = e.shape[0]
        if m == 0:
            return
        var = np.diagonal(p, axis1=1, axis2=2)
        free = tuple(a for a in range(3) if np.max(var[:, a]) > 0.0)
        if self.free is None:
            self.free = free
        elif free != self.free:
            raise ValueError(f"the estimate's free force axes changed from {self.free} to {free} within the window")
        ef, pf = e[:, free], p[:, free][:, :, free]
        self.nees_sum += float(np.einsum("ni,ni->n", ef, np.linalg.solve(pf, ef[..., None])[..., 0]).sum())
        self.sigma_sum += np.sqrt(np.maximum(var, 0.0)).sum(axis=0)
        mean = e.mean(axis=0)  # Chan et al.: merge (n, mean, M2) of the segment into the running ones
        delta, total = mean - self.mean, self.n + m
        self.m2 += ((e - mean) ** 2).sum(axis=0) + delta ** 2 * (self.n * m / total)
        self.mean += delta * (m / total)
        self.sq_sum += (e ** 2).sum(axis=0)
        self.n = total

    def result(self) -> dict | None:
        """As ``score_covariance``: {"sigma_mean_N", "error_std_N", "error_rms_N": {axis: N},
        "nees_mean", "nees_dof"}; None if nothing was added."""
        if self.n == 0:
            return None
        per_axis = {"sigma_mean_N": self.sigma_sum / self.n, "error_std_N": np.sqrt(self.m2 / self.n),
                    "error_rms_N": np.sqrt(self.sq_sum / self.n)}
        out = {k: {AXES[a]: float(v[a]) for a in self.free} for k, v in per_axis.items()}
        return {**out, "nees_mean": self.nees_sum / self.n, "nees_dof": len(self.free)}


@dataclass
class Streamed:
    """The estimate and score stages' output.

    Attributes:
        scores: {ObserverKey: ForceScore} (``error`` None: it is not kept).
        covariance: {ObserverKey: score_covariance dict} for the observers reporting one.
        series: the lab's series (held, views of the log) then every estimated one (spooled).
    """

    scores: dict
    covariance: dict
    series: SeriesSpool


def lab_series(log, q_measured: np.ndarray) -> dict[str, np.ndarray]:
    """The log's series (views, not copies): q true / measured, tensions true / measured, true force."""
    series = {}
    for k in range(3):
        series[names.q(k, "true")] = log.true_q[:, k]
        series[names.q(k, "measured")] = q_measured[:, k]
    for j in range(3):
        series[names.tension(j + 1, "true")] = log.true_tensions[:, j]
        series[names.tension(j + 1, "measured")] = log.tensions[:, j]
    for a, ax in enumerate(AXES):
        series[names.force(ax, "true")] = log.true_wrench[:, a]
    return series


def _frame_samples(t: np.ndarray, frames: list) -> np.ndarray:
    """(F,) index of the sample nearest each frame's time (the first of equally near ones)."""
    ft = np.array([fr.time for fr in frames], dtype=float)
    hi = np.clip(np.searchsorted(t, ft), 0, t.size - 1)
    lo = np.clip(hi - 1, 0, t.size - 1)
    return np.where(np.abs(t[hi] - ft) < np.abs(t[lo] - ft), hi, lo)


def estimate_and_score(run, log, observers: dict, *, q_measured: np.ndarray, lc_series_from: str,
                       segment: int = SEGMENT, report=None) -> Streamed:
    """Every observer over ``log`` (the lab log as the estimators see it) in segments.

    Args:
        run: the simulate stage's ``PushRun`` (window, phases, frames, time base).
        q_measured: (N, 3) the measured q written as ``q/*/measured``.
        lc_series_from: the estimator whose Lc per mode is written as ``q/Lc/<mode>``.
        report: optional collector, ``report.add(key, start, error (n, 3), output)`` per segment
            (:class:`scenarios.experiments.push_report.Collector`).
    The frames get the estimated force arrows (all but the measured-Lc modes, ~100 N off).
    """
    n, true_f = len(log), log.true_wrench[:, :3]
    masks = {"all": run.window, **run.phases}
    spool = SeriesSpool()
    for key, values in lab_series(log, q_measured).items():
        spool.put(key, values)
    errors = {key: {m: ErrorStats() for m in masks} for key in observers}
    consistency: dict = {}
    frame_at = _frame_samples(run.t, run.frames) if run.frames else np.zeros(0, dtype=int)
    for start, stop in _segments(n, segment):
        seg, err_f = log.segment(start, stop), true_f[start:stop]
        seg_masks = np.stack([mask[start:stop] for mask in masks.values()])
        in_seg = np.flatnonzero((frame_at >= start) & (frame_at < stop))
        seg_frames = [(run.frames[i].forces, run.frames[i].tip_position) for i in in_seg.tolist()]
        rows = frame_at[in_seg] - start
        for key, obs in observers.items():
            label = key.label
            with stage(f"estimate: {label}"):
                out = obs.batch(seg, reset=start == 0)
            err, cols, sums = segment_errors(out.wrench, err_f, seg_masks)
            for acc, part in zip(errors[key].values(), sums):
                acc.add_sums(*part)
            if report is not None:
                report.add(key, start, err, out)
            for a, ax in enumerate(AXES):
                spool.append(names.force(ax, label), out.wrench[:, a])  # error = this − force/<ax>/true
            spool.append(names.error_norm(key.estimator, key.lc_mode), cols[3])   # |ΔF|
            cov = getattr(out, "covariance", None)
            if cov is not None:  # an observer reporting its covariance (SAFE)
                consistency.setdefault(key, CovarianceStats()).add(cov, err, run.window[start:stop])
                for a, ax in enumerate(AXES):
                    spool.append(names.force_sigma(ax, label), np.sqrt(np.maximum(cov[:, a, a], 0.0)))
            if key.estimator == lc_series_from:
                spool.append(names.q("Lc", key.lc_mode), out.q[:, 2])
            if key.lc_mode != "measured" and seg_frames:  # ~100 N of mocap-Lc noise: it would swamp the 3D view
                arrows = out.wrench[rows, :3]   # (F, 3) N, one copy for the segment's frames
                for (forces, tip), arrow in zip(seg_frames, arrows):
                    forces[label] = (tip, arrow)
    return Streamed(scores=_scores(errors), covariance={key: r for key, c in consistency.items()
                                                       if (r := c.result()) is not None}, series=spool)


def stream_scores(run, log, observers: dict, segment: int = SEGMENT) -> dict:
    """{ObserverKey: ForceScore} of ``observers`` over ``log`` in segments (scores only, no series)."""
    n, true_f = len(log), log.true_wrench[:, :3]
    masks = {"all": run.window, **run.phases}
    errors = {key: {m: ErrorStats() for m in masks} for key in observers}
    for start, stop in _segments(n, segment):
        seg, seg_masks = log.segment(start, stop), np.stack([mask[start:stop] for mask in masks.values()])
        for key, obs in observers.items():
            _, _, sums = segment_errors(obs.batch(seg, reset=start == 0).wrench, true_f[start:stop], seg_masks)
            for acc, part in zip(errors[key].values(), sums):
                acc.add_sums(*part)
    return _scores(errors)


def _segments(n: int, segment: int):
    """(start, stop) of each segment, inside :func:`estimators.lc_simulated.shared_batches`: the
    simulated Lc is integrated once per segment for the observers sharing a model."""
    with shared_batches():
        for start in range(0, n, segment):
            yield start, min(n, start + segment)


def _scores(errors: dict) -> dict:
    scores = {}
    for key, acc in errors.items():
        stats = {m: a.statistics() for m, a in acc.items()}
        mae = stats["all"]["mae"]
        scores[key] = ForceScore(error=None, mae=np.array([mae[ax] for ax in AXES]), mae_norm=mae["norm"],
                                 statistics=stats)
    return scores


def summary(config, *, robot, run, law: str, mae: dict, scores: dict, covariance: dict, params,
            attribution: dict | None = None) -> dict:
    """The push experiment's summary.json body (headline numbers, MAE, statistics, covariance)."""
    t, window, true_f = run.t, run.window, run.log.true_wrench[:, :3]
    out = {"robot": robot.name, "direction": run.direction.tolist(), "twin_material": run.material,
           "estimator_modulus": law, "routing": config.routing, "q_source": config.q_source,
           "prior": config.prior, "n_samples": len(t), "n_samples_mae": int(window.sum()),
           "mae_window_s": [float(t[window][0]), float(t[window][-1])],
           "duration_s": float(t[-1] - t[0]), "peak_force_N": float(np.max(np.linalg.norm(true_f, axis=1))),
           "mae_N": mae, "error_statistics_N": {e: {m: scores[ObserverKey(e, m)].statistics for m in modes}
                                                for e, modes in mae.items()},
           "lc_modes_using_known_push": [m for m in config.lc_modes if m in USES_KNOWN_PUSH],
           "covariance": covariance, "as_built": run.as_built}
    if params is not None:
        out["estimator_params"] = params
    if attribution is not None:  # scenarios.experiments.attribution
        out["mae_attribution_N"] = attribution
    return out


def to_result(config, *, robot, seed: int, name: str, run, law: str, streamed: Streamed,
              q_model: np.ndarray | None, params: dict | None = None,
              attribution: dict | None = None) -> ScenarioResult:
    """As ``push_pipeline.to_result``, from the streamed stages (series on disk)."""
    mae, covariance = {}, {}
    for key, sc in streamed.scores.items():
        mae.setdefault(key.estimator, {})[key.lc_mode] = sc.as_dict()
        if key in streamed.covariance:
            covariance.setdefault(key.estimator, {})[key.lc_mode] = streamed.covariance[key]
    if q_model is not None:
        for k in range(3):
            streamed.series.put(names.q(k, "analytic"), q_model[:, k])
    body = summary(config, robot=robot, run=run, law=law, mae=mae, scores=streamed.scores, covariance=covariance,
                   params=params, attribution=attribution)
    header = ["estimator", "lc_mode", "mae_x_N", "mae_y_N", "mae_z_N", "mae_norm_N"]
    rows = [[e, m, v["x"], v["y"], v["z"], v["norm"]] for e, modes in mae.items() for m, v in modes.items()]
    return ScenarioResult(name=name, config={"scenario": config_to_dict(config), "robot": robot.name, "seed": seed},
                          time=run.t, series=streamed.series, frames=run.frames, summary=body,
                          tables={"mae": (header, rows)}, lab_log=run.log,
                          warnings=validity_warnings(robot, run.log.true_q[:, 0]))
