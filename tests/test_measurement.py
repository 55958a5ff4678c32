"""Raw measurements: q derived from the pose on the estimators' side, partial truth."""

import numpy as np
import pytest

from estimators import Measurement, MeasurementLog, Truth
from estimators.kinematics import tip_position, tip_rotation
from estimators.observers import EIFS


def _poses(n=20, seed=0):
    rng = np.random.default_rng(seed)
    q = np.column_stack([rng.uniform(0.05, 0.6, n), rng.uniform(-3.0, 3.0, n), rng.uniform(0.36, 0.37, n)])
    return q, tip_position(q), tip_rotation(q)


def test_q_from_the_raw_pose_inverts_the_forward_kinematics():
    """Closed-form forward map q -> (p, R), then the measurement's inverse: q back (both sources)."""
    q, p, r = _poses()
    log = MeasurementLog(time=np.arange(len(q)) * 0.01, tip_position=p, tip_rotation=r, tensions=np.ones((len(q), 3)))
    assert log.q_position == pytest.approx(q, abs=1e-12)
    assert log.q_orientation == pytest.approx(q, abs=1e-12)
    for i in (0, 7, len(q) - 1):
        single = Measurement(time=0.0, tip_position=p[i], tip_rotation=r[i], tensions=np.ones(3))
        assert np.array_equal(single.q_position, log.q_position[i])
        assert np.array_equal(single.q_orientation, log.q_orientation[i])
        assert np.array_equal(log[i].q_orientation, log.q_orientation[i])


def test_a_log_with_a_reference_wrench_alone(model7):
    """An F/T sensor gives the wrench and nothing else: accepted, kept by stacking and indexing."""
    q, p, r = _poses(5)
    wrench = np.tile([0.3, 0.0, 0.1, 0.0, 0.0, 0.0], (5, 1))
    ms = [Measurement(time=0.01 * i, tip_position=p[i], tip_rotation=r[i], tensions=np.ones(3),
                      truth=Truth(wrench=wrench[i])) for i in range(5)]
    log = MeasurementLog.from_measurements(ms)
    assert log.has_truth and log.true_q is None and np.array_equal(log.true_wrench, wrench)
    assert log[2].truth.wrench.tolist() == wrench[2].tolist() and log[2].truth.q is None
    model = model7
    assert EIFS(model, lc_mode="measured").batch(log).wrench.shape == (5, 6)
    with pytest.raises(ValueError, match="truth"):
        EIFS(model, lc_mode="oracle").batch(log)
    with pytest.raises(ValueError, match="truth"):
        EIFS(model, lc_mode="oracle").update(ms[0])


def test_a_plain_lab_log_has_no_truth_and_bad_shapes_name_the_field():
    q, p, r = _poses(3)
    log = MeasurementLog(time=[0.0, 0.1, 0.2], tip_position=p, tip_rotation=r, tensions=np.zeros((3, 3)))
    assert not log.has_truth and len(log) == 3
    with pytest.raises(ValueError, match="true_wrench"):
        MeasurementLog(time=[0.0, 0.1, 0.2], tip_position=p, tip_rotation=r, tensions=np.zeros((3, 3)),
                       true_wrench=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="truth.wrench"):
        Truth(wrench=np.zeros(3))
