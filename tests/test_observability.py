"""Predicted wrench covariance: exact for a linear map, equal to Monte Carlo through EIFS."""

import numpy as np
import pytest

from estimators import AnalyticModel, Measurement
from estimators.observability import _rotvec_matrix, observability, predicted_wrench_covariance
from estimators.observers import EIFS
from models import load_robot

ROBOT = load_robot("paper-7disc")
NOISE = {"position_noise": 2e-4, "orientation_noise": 5e-3, "tension_noise": 0.01}


def eifs_fn(lc_mode):
    est = EIFS(AnalyticModel(ROBOT), lc_mode=lc_mode, q_source="orientation", nominal_lc=ROBOT.length)

    def fn(p, r, f):
        est.reset()
        return est.update(Measurement(time=0.0, tip_position=p, tip_rotation=r, tensions=f)).wrench
    return fn


def pose():
    model = AnalyticModel(ROBOT)
    q = np.array([0.6, 0.2, ROBOT.length - 2e-5])
    f = model.static_tensions(q, np.array([1.0, 0, 0, 0, 0, 0]))
    return model.tip_position(q), model.tip_rotation(q), f


def test_linear_map_is_exact():
    a = np.random.default_rng(0).normal(size=(6, 9))

    def fn(p, r, f):
        w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2   # ≈ rotation vector
        return a @ np.concatenate([p, w, f])
    cov = predicted_wrench_covariance(fn, np.zeros(3), np.eye(3), np.zeros(3), **NOISE)
    var = np.repeat([2e-4**2, 5e-3**2, 0.01**2], 3)
    assert np.allclose(cov, (a * var) @ a.T, rtol=1e-6, atol=0)


@pytest.mark.parametrize("lc_mode", ["constant", "measured"])
def test_eifs_covariance_matches_monte_carlo(lc_mode):
    p, r, f = pose()
    fn = eifs_fn(lc_mode)
    cov = predicted_wrench_covariance(fn, p, r, f, **NOISE)
    rng = np.random.default_rng(1)
    w0 = fn(p, r, f)
    samples = np.array([fn(p + rng.normal(0, 2e-4, 3), r @ _rotvec_matrix(rng.normal(0, 5e-3, 3)),
                           f + rng.normal(0, 0.01, 3)) - w0 for _ in range(2000)])
    mc = np.std(samples[:, :3], axis=0)
    pred = np.sqrt(np.diag(cov)[:3])
    # 2000 samples: σ known to ~1.6 %; 10 % leaves room for the map's curvature at 5 mrad
    assert np.allclose(pred, mc, rtol=0.10), (pred, mc)
    rep = observability(cov)
    if lc_mode == "measured":   # Lc from mocap: the axial row E·A/L0 ≈ 9e5 N/m turns 0.2 mm into ~10² N
        assert rep.weakest_sigma > 10.0
        assert abs(rep.weakest_direction @ r[:, 2]) > 0.95   # along the end disc's axis


def test_bad_input():
    with pytest.raises(ValueError, match="position_noise = -1 is out of range"):
        predicted_wrench_covariance(lambda p, r, f: np.zeros(6), np.zeros(3), np.eye(3), np.zeros(3),
                                    position_noise=-1, orientation_noise=0, tension_noise=0)
    with pytest.raises(ValueError, match="rotation must have shape"):
        predicted_wrench_covariance(lambda p, r, f: np.zeros(6), np.zeros(3), np.eye(2), np.zeros(3), **NOISE)
