"""The simulate stage's hand-over: the twin's lab samples become the estimators' log.

The twin gives raw sensor readings plus its truth (``twin.sensors.LabSample``); the
estimators take :class:`estimators.measurement.Measurement` / ``MeasurementLog``, which
derive q from the raw pose on their own side. This module is the only place the two
types meet.
"""

from __future__ import annotations

from estimators.measurement import Measurement, MeasurementLog, Truth
from twin.sensors import LabRecord, LabSample, TwinTruth

__all__ = ["to_truth", "to_measurement", "to_log"]


def to_truth(truth: TwinTruth) -> Truth:
    """The twin's full truth as the estimators' (here complete) :class:`Truth`."""
    return Truth(q=truth.q, wrench=truth.wrench, tensions=truth.tensions,
                 tip_position=truth.tip_position, tip_rotation=truth.tip_rotation)


def to_measurement(sample: LabSample) -> Measurement:
    """One lab sample (raw pose, tensions) with its truth, as an estimator-side measurement."""
    return Measurement(time=sample.time, tip_position=sample.tip_position, tip_rotation=sample.tip_rotation,
                       tensions=sample.tensions, truth=to_truth(sample.truth))


def to_log(samples) -> MeasurementLog:
    """A :class:`LabRecord` or any sequence of :class:`LabSample` as a :class:`MeasurementLog`
    with full truth. A record is taken column by column and its buffers are adopted, not
    copied (the log and the record then share them: a long run's samples are held once)."""
    if isinstance(samples, LabRecord):
        return MeasurementLog(time=samples.time, tip_position=samples.tip_position, tip_rotation=samples.tip_rotation,
                              tensions=samples.tensions, true_q=samples.true_q, true_wrench=samples.true_wrench,
                              true_tensions=samples.true_tensions, true_tip_position=samples.true_tip_position,
                              true_tip_rotation=samples.true_tip_rotation, copy=False)
    return MeasurementLog.from_measurements(to_measurement(s) for s in samples)
