"""The simulate stage's hand-over: the twin's lab samples become the estimators' log.

The twin gives raw sensor readings plus its truth (``twin.sensors.LabSample``); the
estimators take :class:`estimators.measurement.Measurement` / ``MeasurementLog``, which
derive q from the raw pose on their own side. This module is the only place the two
types meet.

An as-built twin is longer or shorter than the preset by its length tolerance (up to ± 0.2 mm,
``models.as_built``). The truth handed over states Lc on the estimators' nominal length,
Lc = L0_nominal + (Lc_true − L0_built), i.e. the true axial compression: the ``oracle`` Lc mode
is an attribution device for the compression, and an Lc sensor zeroed on the unloaded robot
would not report the tolerance either (through E·A/L0 ≈ 9e5 N/m, 0.2 mm would read as ~180 N).
"""

from __future__ import annotations

import math

import numpy as np

from estimators.measurement import Measurement, MeasurementLog, Truth
from twin.lab_run import TipPush
from twin.sensors import LabRecord, LabSample, TwinTruth

__all__ = ["to_truth", "to_measurement", "to_log", "step_times", "step_time", "TENSION_TOLERANCE", "check_gauges",
           "push_samples"]


def to_truth(truth: TwinTruth, length_offset: float = 0.0) -> Truth:
    """The twin's full truth as the estimators' (here complete) :class:`Truth`.

    ``length_offset``: L0_built − L0_nominal, m, taken off the true Lc (module docstring).
    """
    q = truth.q if length_offset == 0.0 else truth.q - np.array([0.0, 0.0, length_offset])
    return Truth(q=q, wrench=truth.wrench, tensions=truth.tensions,
                 tip_position=truth.tip_position, tip_rotation=truth.tip_rotation)


def to_measurement(sample: LabSample, length_offset: float = 0.0) -> Measurement:
    """One lab sample (raw pose, tensions) with its truth, as an estimator-side measurement."""
    return Measurement(time=sample.time, tip_position=sample.tip_position, tip_rotation=sample.tip_rotation,
                       tensions=sample.tensions, truth=to_truth(sample.truth, length_offset))


def to_log(samples, *, length_offset: float = 0.0) -> MeasurementLog:
    """A :class:`LabRecord` or any sequence of :class:`LabSample` as a :class:`MeasurementLog`
    with full truth (Lc as in :func:`to_truth`). A record is taken column by column and its
    buffers are adopted, not copied (the log and the record then share them: a long run's
    samples are held once)."""
    if isinstance(samples, LabRecord):
        true_q = samples.true_q
        if length_offset != 0.0:
            true_q = true_q - np.array([0.0, 0.0, length_offset])
        return MeasurementLog(time=samples.time, tip_position=samples.tip_position, tip_rotation=samples.tip_rotation,
                              tensions=samples.tensions, true_q=true_q, true_wrench=samples.true_wrench,
                              true_tensions=samples.true_tensions, true_tip_position=samples.true_tip_position,
                              true_tip_rotation=samples.true_tip_rotation, copy=False)
    return MeasurementLog.from_measurements(to_measurement(s, length_offset) for s in samples)


def step_times(time, timestep: float, origin: float = 0.0) -> np.ndarray:
    """(N,) s: the twin's sample times ``time`` (N,) s on its step grid, n·h − origin exactly.

    The twin samples at the first step at or after k / mocap_rate; its clock sums h, so
    ``time`` drifts off the grid (0.0020000000000000018 for n = 1, h = 2 ms). n = round(t / h)
    recovers the step; its time is n / (1/h) when 1/h is a whole number of steps per second
    (the correctly rounded decimal: 0.036, not 18·0.002 = 0.036000000000000004), else n·h.
    Used for the written time bases; the estimators run on the lab's own clock.
    """
    n = np.rint(np.asarray(time, dtype=float) / timestep) - round(origin / timestep)
    per_s = round(1.0 / timestep)
    return n / per_s if abs(per_s * timestep - 1.0) < 1e-12 else n * timestep


def step_time(time: float, timestep: float, origin: float = 0.0) -> float:
    """:func:`step_times` of one finite time ``time`` s, as a float (the same number: Python's round is
    np.rint's half-to-even, the sign of a zero kept as np.rint keeps it)."""
    x = time / timestep
    n = float(round(x)) or math.copysign(0.0, x)
    n = n - round(origin / timestep)
    per_s = round(1.0 / timestep)
    return n / per_s if abs(per_s * timestep - 1.0) < 1e-12 else n * timestep


TENSION_TOLERANCE = 0.1  # N: the observers' default tension_tolerance; lower readings are rejected


def check_gauges(config, tensions: np.ndarray, true_tensions: np.ndarray, t: float) -> None:
    """Refuse a gauge reading (3,) N below −TENSION_TOLERANCE, which the estimators reject
    (``config``: the PushConfig). A slack rope is physics (the twin's true tension is then 0,
    never negative), so only the gauge noise can read below zero: stop now with the config
    keys that set it, not after the run."""
    low = float(np.asarray(tensions).min())
    if low < -TENSION_TOLERANCE:
        j = int(np.argmin(tensions))
        taut = (f"; or keep cable {j + 1} taut: push less (force_max_N = {config.force_max_N:g} N), ramp slower "
                f"(ramp_s = {config.ramp_s:g} s) or hang more (hanging_mass_kg = {config.hanging_mass_kg:g} kg)"
                if j + 1 == config.cable else "")
        raise ValueError(f"at t = {t:.3f} s cable {j + 1}'s gauge reads {low:.3g} N (true tension "
                         f"{float(true_tensions[j]):.3g} N), below the estimators' tolerance -{TENSION_TOLERANCE:g} N: "
                         f"lower tension_noise = {config.tension_noise:g} N (a slack rope reads 0 N plus this noise)"
                         + taut)


def push_samples(twin, config, *, direction: np.ndarray, t0: float, total: float, sampler, on_frame, progress,
                 push_at) -> LabRecord:
    """The push experiment's lab samples over ``total`` s from the settled twin at time ``t0`` s.

    After every sample the push for the next interval, ``push_at(config, t + Δt/2) · direction``
    (t s after t0, Δt the sample period), is set on the end disc, the gauges are checked
    (:func:`check_gauges`) and ``progress`` told; at a sample that opens a frame slot of ``sampler``
    (``FrameSampler``), ``on_frame(twin, true tip position (3,) m, true force (3,) N)``. The ramp and
    step profiles run in the twin's compiled sample blocks (``Twin.run_push``: ``TipPush`` evaluates
    ``push_at`` in the same operations, one block per frame slot), the others with a Python callback
    per sample (``Twin.run``); the same numbers either way.
    """
    half_period = 0.5 / config.mocap_rate
    if config.push_profile in TipPush.PROFILES:
        push = TipPush(direction=tuple(direction.tolist()), force_max=config.force_max_N, ramp_s=config.ramp_s,
                       hold_s=config.hold_s, unload=config.unload, profile=config.push_profile, origin=t0,
                       lead=half_period, start=config.preroll_s)

        def on_block(tw, record, start, stop):
            b = record._buf   # the block's own columns only: true_q and tip_rotation are derived on a public read
            tensions, true_tensions, times = b["tensions"], b["true_tensions"], b["time"]
            if tensions[start:stop].min() < -TENSION_TOLERANCE:
                for k in range(start, stop):
                    check_gauges(config, tensions[k], true_tensions[k], times[k] - t0)
            t = float(times[stop - 1]) - t0
            progress(t / total, f"t = {t:.1f} s")
            if sampler.due(t):
                on_frame(tw, b["true_tip_position"][stop - 1], b["true_wrench"][stop - 1, :3])

        return twin.run_push(total, push, block_end=sampler.threshold, on_block=on_block)
    wrench = np.zeros(6)   # [F, 0]: set_tip_wrench copies it

    def on_sample(tw, sample):
        t = sample.time - t0
        check_gauges(config, sample.tensions, sample.truth.tensions, t)
        progress(t / total, f"t = {t:.1f} s")
        if sampler.due(t):
            on_frame(tw, sample.truth.tip_position, sample.truth.wrench[:3])
        wrench[:3] = push_at(config, t + half_period) * direction   # the next interval, at its midpoint
        tw.set_tip_wrench(wrench)

    return twin.run(total, callback=on_sample)
