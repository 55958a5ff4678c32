"""The push estimators' parameters: nominal, calibrated (file or separate run) or the twin's true ones."""

import json

import numpy as np
import pytest

from estimators.calibration import Calibration, GaugeCalibration
from estimators.modulus import PiecewiseLinearModulus
from scenarios.cli.main import main as cli_main
from scenarios.experiments import calibrate, calibration_cache, estimator_params, push_pipeline
from scenarios.io.config import load_config

OFFSET, GAIN = np.array([0.05, -0.03, 0.02]), np.array([1.02, 0.99, 1.0])


def _calibration(robot, mu=0.07) -> Calibration:
    e = robot.backbone_youngs_modulus
    law = PiecewiseLinearModulus("calibrated", (0.0, 0.3, 0.9), (0.9 * e, 0.9 * e, 0.8 * e), (0.0, 0.0, 0.0))
    return Calibration(robot=robot.name, gauges=GaugeCalibration(OFFSET, GAIN, np.full(3, 1e-3), np.full(3, 1e-3)),
                       modulus=law, modulus_se=(1e8,) * 6, smooth=(0.9 * e, 0.8 * e, 0.5, 4.0),
                       smooth_se=(1e8, 1e8, 0.01, 0.1), friction_coefficient=mu, friction_coefficient_se=0.01,
                       rms_residual=1e-5, n_points=87, beta_range=(0.01, 0.8), source="test")


def _resolve(params, robot, path="", **kw):
    config = push_pipeline.PushConfig(estimator_params=params, calibration=str(path), **kw)
    return push_pipeline.estimator_parameters(config, robot, "eq46", seed=0)


def test_nominal_is_the_nominal_preset_model(robot7):
    p = _resolve("nominal", robot7)
    law, model = push_pipeline.estimator_model(push_pipeline.PushConfig(), robot7)
    q = np.array([0.4, 0.2, robot7.length])
    assert p.source == "nominal" and p.law == law and p.calibration is None
    assert np.allclose(p.model.stiffness_force(q), model.stiffness_force(q), rtol=1e-14)


def test_true_uses_the_twins_material_law_and_mu(robot7):
    p = _resolve("true", robot7)
    assert p.law == "eq46" and p.model.params.friction_coefficient == robot7.friction_coefficient


def test_calibrated_from_file_uses_the_identified_law_mu_and_gauges(tmp_path, robot7):
    path = _calibration(robot7).save(tmp_path / "cal.toml")
    p = _resolve("calibrated", robot7, path)
    assert p.source == "calibrated" and p.origin == str(path)
    assert p.model.params.friction_coefficient == pytest.approx(0.07)
    # E at β = 0.5 rad is the file's 0.9·E0: K_β = I_p/L0·E·β + (secondary backbones) scales with it
    assert float(p.model.modulus(0.5)) == pytest.approx(0.9 * robot7.backbone_youngs_modulus)
    summary = p.summary()
    assert summary["source"] == "calibrated" and summary["gauge_offset_N"] == pytest.approx(OFFSET.tolist())


def test_gauge_correction_inverts_the_gauge_model(tmp_path, short_push, robot7):
    _, run, *_ = short_push
    p = _resolve("calibrated", robot7, _calibration(robot7).save(tmp_path / "cal.toml"))
    corrected = estimator_params.corrected_log(run.log, p)
    assert np.allclose(GAIN * corrected.tensions + OFFSET, run.log.tensions, rtol=0, atol=1e-12)
    assert np.array_equal(corrected.q_orientation, run.log.q_orientation)
    assert estimator_params.corrected_log(run.log, _resolve("nominal", robot7)) is run.log


def test_separate_calibration_runs_once_per_robot_and_seed_on_another_seed(monkeypatch, tmp_path, robot7):
    monkeypatch.setenv(calibration_cache.CACHE_ENV, str(tmp_path))  # the fake must not reach the session's cache
    calls = []

    def fake_identify(config, *, robot, seed, progress=None):
        calls.append(seed)
        return "eq46", None, _calibration(robot), None

    monkeypatch.setattr(calibrate, "identify", fake_identify)
    monkeypatch.setattr(estimator_params, "_CACHE", {})
    a = _resolve("calibrated", robot7)
    b = _resolve("calibrated", robot7)
    assert calls == [estimator_params.CALIBRATION_SEED_OFFSET] and a.calibration is b.calibration
    assert "separate calibration run" in a.origin


def test_run_push_records_the_parameters_used(tmp_path, robot7):
    path = _calibration(robot7).save(tmp_path / "cal.toml")
    config = push_pipeline.PushConfig(preroll_s=0.1, ramp_s=0.2, hold_s=0.0, simulate_model=False,
                                      estimators=("IFS",), lc_modes=("constant",),
                                      estimator_params="calibrated", calibration=str(path))
    result = push_pipeline.run_push(config, robot=robot7, seed=0, name="x-push")
    assert result.summary["estimator_params"]["source"] == "calibrated"
    assert result.summary["estimator_params"]["origin"] == str(path)


def test_bad_estimator_params_names_the_key():
    with pytest.raises(ValueError, match="estimator_params"):
        load_config(push_pipeline.PushConfig, None, {"estimator_params": "exact"})


def test_unreadable_calibration_file_names_the_file(tmp_path, robot7):
    with pytest.raises(ValueError, match="missing.toml"):
        _resolve("calibrated", robot7, tmp_path / "missing.toml")


def test_cli_calibration_flag_selects_the_calibrated_parameters(tmp_path, robot7):
    path = _calibration(robot7).save(tmp_path / "cal.toml")
    out = tmp_path / "out"
    sets = ["preroll_s=0.1", "ramp_s=0.2", "hold_s=0.0", "simulate_model=false", 'estimators=["IFS"]',
            'lc_modes=["constant"]']
    argv = ["x-push", "--quiet", "--calibration", str(path), "--out", str(out)]
    for s in sets:
        argv += ["--set", s]
    assert cli_main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["estimator_params"]["source"] == "calibrated"
