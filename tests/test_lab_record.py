"""The twin's samples in fixed-size buffers: the same samples, the same log, no per-sample objects."""

from __future__ import annotations

import numpy as np
import pytest

from estimators.measurement import MeasurementLog
from scenarios.experiments.lab import to_log, to_measurement
from twin import Twin
from twin.sensors import LabRecord, LabSample


@pytest.fixture(scope="module")
def twin_pair():
    return [Twin.from_robot("paper-3disc", hanging_masses=(0.3, 0.0, 0.0), seed=4) for _ in range(2)]


def test_record_holds_exactly_what_measure_gave(twin_pair):
    """A twin sampled by hand (step, measure) and one sampled by run(): identical samples."""
    by_hand, by_run = twin_pair
    h, rate = by_hand.model.opt.timestep, by_hand.options.mocap_rate
    expected = []
    for k in range(13):  # samples at k/rate for t in [0, 0.1]
        due = int(np.ceil(k / rate / h - 1e-9))
        if due > round(by_hand.time / h):
            by_hand.step(due - round(by_hand.time / h))
        expected.append(by_hand.measure())
    record = by_run.run(12 / rate)
    assert isinstance(record, LabRecord) and len(record) == record.capacity == 13
    for a, b in zip(expected, record):
        assert isinstance(b, LabSample) and a.time == b.time
        for name in ("tip_position", "tip_rotation", "tensions"):
            assert np.array_equal(getattr(a, name), getattr(b, name))
        for name in ("q", "wrench", "tensions", "tip_position", "tip_rotation"):
            assert np.array_equal(getattr(a.truth, name), getattr(b.truth, name))
    assert record[-1].time == record[12].time and len(record[2:5]) == 3
    with pytest.raises(IndexError):
        record[13]


def test_to_log_columnar_equals_per_sample(twin_pair):
    record = twin_pair[1].run(0.05)
    a = to_log(record)
    b = MeasurementLog.from_measurements(to_measurement(s) for s in record)
    for name in ("time", "tip_position", "tip_rotation", "tensions", "true_q", "true_wrench", "true_tensions",
                 "true_tip_position", "true_tip_rotation", "q_position", "q_orientation"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_record_is_fixed_size():
    rec = LabRecord(0)
    assert len(rec) == 0 and rec.time.shape == (0,) and rec.true_tip_rotation.shape == (0, 3, 3)
    with pytest.raises(ValueError, match="full"):
        rec.append(None)
    with pytest.raises(ValueError, match="capacity"):
        LabRecord(-1)


@pytest.mark.parametrize("duration", [0.0, 1e-4, 0.5 / 120, 1 / 120, 0.1, 0.1 + 1e-4])
def test_run_sample_count_matches_schedule(duration):
    tw = Twin.from_robot("paper-3disc")
    tw.step(3)  # start off the sampling grid
    rate, h, t0 = tw.options.mocap_rate, tw.model.opt.timestep, tw.time
    first = int(np.ceil(t0 * rate - 1e-9))
    end = round((t0 + duration) / h)
    expected = sum(1 for k in range(first, first + 100) if int(np.ceil(k / rate / h - 1e-9)) <= end)
    rec = tw.run(duration)
    assert len(rec) == expected and round(tw.time / h) == end


def test_log_adopts_the_record_buffers(twin_pair):
    """The samples of a run are held once: the log shares the record's buffers."""
    record = twin_pair[1].run(0.05)
    log = to_log(record)
    assert np.shares_memory(log.tip_rotation, record.tip_rotation)
    assert np.shares_memory(log.true_q, record.true_q)
    copied = MeasurementLog(time=record.time, tip_position=record.tip_position, tip_rotation=record.tip_rotation,
                            tensions=record.tensions)
    assert not np.shares_memory(copied.tip_position, record.tip_position)  # the default still copies
