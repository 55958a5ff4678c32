"""The separate calibration run: its on-disk cache, and the cheaper protocol it uses by default."""

import dataclasses
import math

import numpy as np
import pytest

from estimators.calibration import Calibration, GaugeCalibration
from estimators.modulus import PiecewiseLinearModulus
from scenarios.experiments import calibrate, calibration_cache, estimator_params, push_pipeline


def _calibration(robot, mu=0.05) -> Calibration:
    e = robot.backbone_youngs_modulus
    law = PiecewiseLinearModulus("calibrated", (0.0, 0.3, 0.9), (0.95 * e, 0.9 * e, 0.85 * e), (0.0, -1e8, 0.0))
    return Calibration(robot=robot.name, gauges=GaugeCalibration(np.array([0.01, -0.02, 0.0]), np.array([1.01, 0.99, 1.0]),
                                                                  np.full(3, 1e-4), np.full(3, 1e-5)),
                       modulus=law, modulus_se=(1e8, 2e8, 3e8, 0.0, 4e8, 0.0), smooth=(0.95 * e, 0.85 * e, 0.4, 3.0),
                       smooth_se=(1e8, 1e8, 0.01, 0.1), friction_coefficient=mu, friction_coefficient_se=0.002,
                       rms_residual=1e-5, n_points=87, beta_range=(0.03, 0.56), source="test data")


def _key(robot, **kw):
    args = {"as_built": 0, "seed": 1000, "config": calibrate.CalibrateConfig()} | kw
    return calibration_cache.calibration_key(robot, **args)


def test_cache_dir_precedence(monkeypatch, tmp_path):
    monkeypatch.setenv(calibration_cache.CACHE_ENV, str(tmp_path / "a"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert calibration_cache.cache_dir() == tmp_path / "a"
    monkeypatch.delenv(calibration_cache.CACHE_ENV)
    assert calibration_cache.cache_dir() == tmp_path / "xdg" / "continuum-twin"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert calibration_cache.cache_dir() == tmp_path / "home" / ".cache" / "continuum-twin"


def test_key_changes_with_robot_seeds_protocol_and_source(monkeypatch, robot7):
    base = _key(robot7)
    assert base == _key(robot7) and len(base) == 64
    others = [_key(dataclasses.replace(robot7, friction_coefficient=0.11)), _key(robot7, as_built=1),
              _key(robot7, as_built=-1), _key(robot7, seed=1001),
              _key(robot7, config=calibrate.CalibrateConfig(measure_s=0.3))]
    assert len(set(others + [base])) == len(others) + 1
    monkeypatch.setattr(calibration_cache, "source_digest", lambda: "a physics change")
    assert _key(robot7) != base


def test_source_digest_covers_the_twin_models_and_estimators():
    digest = calibration_cache.source_digest()
    assert len(digest) == 64
    root = calibration_cache._ROOT
    for entry in calibration_cache._SOURCES:
        assert (root / entry).exists(), entry


def test_store_is_atomic_and_load_round_trips(tmp_path, robot7):
    cal = _calibration(robot7)
    path = calibration_cache.store(tmp_path / "sub" / "c.toml", cal)
    assert path == tmp_path / "sub" / "c.toml" and [p.name for p in path.parent.iterdir()] == ["c.toml"]
    back = calibration_cache.load(path)
    assert back.to_toml() == cal.to_toml()
    q = np.array([0.4, 0.1, robot7.length])
    assert np.array_equal(back.model(robot7).stiffness_force(q), cal.model(robot7).stiffness_force(q))
    path.write_text("robot = 'paper-7disc'\n[gauges", encoding="utf-8")   # a truncated or foreign file
    assert calibration_cache.load(path) is None and calibration_cache.load(tmp_path / "none.toml") is None


def _fake_identify(calls):
    def identify(config, *, robot, seed, progress=None):
        calls.append((seed, config.as_built, config.measure_s, config.settle_tol))
        return "niti", None, _calibration(robot), None
    return identify


def _resolve(robot, **kw):
    config = push_pipeline.PushConfig(**kw)
    return push_pipeline.estimator_parameters(config, robot, "niti", seed=2)


def test_calibrated_is_the_default_and_identified_once_then_read_from_disk(monkeypatch, tmp_path, robot7):
    monkeypatch.setenv(calibration_cache.CACHE_ENV, str(tmp_path))
    calls = []
    monkeypatch.setattr(calibrate, "identify", _fake_identify(calls))
    monkeypatch.setattr(estimator_params, "_CACHE", {})
    first = _resolve(robot7, as_built=3)
    assert push_pipeline.PushConfig().estimator_params == "calibrated" and first.source == "calibrated"
    protocol = estimator_params.SEPARATE_PROTOCOL
    assert calls == [(1002, 3, protocol["measure_s"], protocol["settle_tol"])]   # the push's own as-built robot
    assert first.status.startswith("identified, separate run seed 1002")
    path = calibration_cache.cache_path(robot7.name, first.calibration_key)
    assert path.is_file() and str(path) in first.status
    monkeypatch.setattr(estimator_params, "_CACHE", {})                          # a new process
    again = _resolve(robot7, as_built=3)
    assert calls == [calls[0]] and again.status == f"cached {path}"
    assert again.summary() == first.summary()                                     # replays bit for bit
    assert again.calibration.to_toml() == first.calibration.to_toml()


def test_no_cache_neither_reads_nor_writes(monkeypatch, tmp_path, robot7):
    monkeypatch.setenv(calibration_cache.CACHE_ENV, str(tmp_path))
    calls = []
    monkeypatch.setattr(calibrate, "identify", _fake_identify(calls))
    monkeypatch.setattr(estimator_params, "_CACHE", {})
    p = _resolve(robot7, calibration_cache=False)
    assert len(calls) == 1 and not any(tmp_path.rglob("*.toml")) and "cached" not in p.status
    calibration_cache.store(calibration_cache.cache_path(robot7.name, p.calibration_key), _calibration(robot7, 0.2))
    monkeypatch.setattr(estimator_params, "_CACHE", {})
    assert _resolve(robot7, calibration_cache=False).calibration.friction_coefficient == 0.05
    assert len(calls) == 2


def test_attribution_params_are_checked():
    with pytest.raises(ValueError, match="attribution_params"):
        from scenarios.io.config import load_config
        load_config(push_pipeline.PushConfig, None, {"attribution_params": "calibrated"})


def _z(a, sa, b, sb) -> float:
    return abs(a - b) / math.hypot(sa, sb)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1000, 1001, 1002])
def test_separate_protocol_identifies_the_full_protocols_parameters(robot7, seed):
    """The separate run's protocol (0.25 s windows, settle to 1e-5 m/s) against the calibrate defaults
    (0.5 s, 1e-7 m/s) on the same as-built twin and noise seed: E(0), μ and every gauge offset and
    gain agree within 2 combined standard errors, E(β) over the data's β to 1 %. (Halving the
    number of levels does not: μ drops from 0.034 to 0.019, docs/calibration.md.)"""
    quick = estimator_params.separate_calibration(robot7, seed=seed - estimator_params.CALIBRATION_SEED_OFFSET,
                                                  material="niti", friction=True, routing="arc")
    full = calibrate.identify(calibrate.CalibrateConfig(material="niti"), robot=robot7, seed=seed)[2]
    assert _z(float(quick.modulus(0.0)), quick.modulus_se[0], float(full.modulus(0.0)), full.modulus_se[0]) < 2
    assert _z(quick.friction_coefficient, quick.friction_coefficient_se,
              full.friction_coefficient, full.friction_coefficient_se) < 2
    for k in range(3):
        assert _z(quick.gauges.offset[k], quick.gauges.offset_se[k], full.gauges.offset[k], full.gauges.offset_se[k]) < 2
        assert _z(quick.gauges.gain[k], quick.gauges.gain_se[k], full.gauges.gain[k], full.gauges.gain_se[k]) < 2
    beta = np.linspace(*full.beta_range, 20)
    assert np.allclose(quick.modulus(beta), full.modulus(beta), rtol=0.01, atol=0)
