"""Step-response calibration: ωn, ζ, G(0) with standard errors, effective inertia and damping,
their TOML fields, and the bending damping in the analytic model's dynamics."""

import dataclasses
import math

import numpy as np
import pytest

from estimators import AnalyticModel
from estimators.calibration import calibrate_hanging_weights, load_calibration
from estimators.step_fit import effective_dynamics, fft_peak_omega, fit_step_response
from tests.test_calibration import ROBOT, synthetic

WN, ZETA, GAIN, DF, Y0 = 40.0, 0.02, 0.03, 2.0, 0.2     # rad/s, -, rad/N, N, rad
T = np.arange(0.0, 3.0, 1 / 120)                         # s, 120 Hz mocap


def _response(t, wn=WN, zeta=ZETA, gain=GAIN):
    """Closed form: y = y0 + G(0) ΔF (1 − e^{−ζωn t}(cos ω_d t + ζωn/ω_d sin ω_d t))."""
    s, wd = zeta * wn, wn * math.sqrt(1 - zeta**2)
    return Y0 + gain * DF * (1 - np.exp(-s * t) * (np.cos(wd * t) + s / wd * np.sin(wd * t)))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recovers_omega_zeta_gain_within_reported_errors(seed):
    rng = np.random.default_rng(seed)
    y = _response(T) + rng.normal(0.0, 1e-3, T.size)     # 1 mrad: the mocap bend's noise (position)
    fit = fit_step_response(T, y, t0=0.0, y0=Y0, delta_f=DF)
    for value, se, true in ((fit.omega_n, fit.omega_n_se, WN), (fit.zeta, fit.zeta_se, ZETA),
                            (fit.dc_gain, fit.dc_gain_se, GAIN)):
        assert 0 < se < 0.05 * true
        assert abs(value - true) < 3 * se, (value, se, true)


def test_noise_free_fit_is_exact_and_fft_peak_agrees():
    fit = fit_step_response(T, _response(T), t0=0.0, y0=Y0, delta_f=DF)
    np.testing.assert_allclose([fit.omega_n, fit.zeta, fit.dc_gain], [WN, ZETA, GAIN], rtol=1e-8)
    assert fit.rms_residual < 1e-12
    assert abs(fft_peak_omega(T, _response(T)) - WN * math.sqrt(1 - ZETA**2)) < 0.01 * WN


def test_effective_inertia_and_damping_of_a_known_linear_system(model7):
    """M ÿ + c ẏ + k y = D ΔF with known M, c, k: ωn² = k/M, 2ζωn = c/M, G(0) = D/k."""
    q = np.array([0.2, 0.0, model7.params.length])
    arm = float(model7.actuation_matrix(q)[0, 0])
    m, c, k = 7e-4, 2e-3, 0.6
    wn, zeta = math.sqrt(k / m), c / (2 * math.sqrt(k * m))
    fit = fit_step_response(T, _response(T, wn, zeta, arm / k), t0=0.0, y0=Y0, delta_f=DF)
    step = effective_dynamics(model7, fit, cable=1, weight_kg=0.5, step_n=DF, q_eq=q)
    np.testing.assert_allclose([step.inertia, step.damping, step.weight_inertia], [m, c, 0.5 * arm**2], rtol=1e-7)


def _calibration_with_step(model):
    q = np.array([0.2, 0.0, model.params.length])
    fit = fit_step_response(T, _response(T), t0=0.0, y0=Y0, delta_f=DF)
    step = effective_dynamics(model, fit, cable=1, weight_kg=0.1, step_n=DF, q_eq=q, source="synthetic")
    return dataclasses.replace(calibrate_hanging_weights(ROBOT, synthetic(1)), step=step)


def test_toml_round_trip_with_and_without_step(tmp_path):
    cal = _calibration_with_step(AnalyticModel(ROBOT))
    back = load_calibration(cal.save(tmp_path / "cal.toml"))
    assert back.step == cal.step
    old = dataclasses.replace(cal, step=None)          # a calibration file without [step_response]
    assert "step_response" not in old.to_toml()
    assert load_calibration(old.save(tmp_path / "old.toml")).step is None
    text = cal.to_toml().replace("inertia_kg_m2 = ", "inertia_kg_m2 = -")
    (tmp_path / "bad.toml").write_text(text, encoding="utf-8")
    with pytest.raises(ValueError, match="step_response.inertia"):
        load_calibration(tmp_path / "bad.toml")


def test_calibrated_model_has_the_identified_inertia_and_damping():
    cal = _calibration_with_step(AnalyticModel(ROBOT))
    for kwargs in ({}, {"include_disc_mass": True, "routing": "chord"}):
        model = cal.model(ROBOT, **kwargs)
        m_bb = float(model.mass_matrix(np.asarray(cal.step.q_eq))[0, 0])
        assert m_bb == pytest.approx(cal.step.robot_inertia, rel=1e-12)
        assert model.bending_damping == cal.step.damping
    assert dataclasses.replace(cal, step=None).model(ROBOT).bending_damping == 0.0


def test_bending_damping_dissipates_its_rayleigh_power(model7):
    """E = T + V − F·ΔL with constant tensions, no friction: E(t1) − E(t0) = −∫ c (β̇² + β²γ̇²) dt."""
    c = 3e-3
    model = AnalyticModel(model7.params, friction=False, bending_damping=c)
    t = np.linspace(0.0, 0.3, 3001)
    traj = model.simulate(t, [0.3, 0.4, model.params.length], [2.0, 5.0, 0.0], [1.0, 0.5, 0.2],
                          rtol=1e-11, atol=1e-13)
    energy = model.total_energy(traj.q, traj.qd, [1.0, 0.5, 0.2])
    power = c * (traj.qd[:, 0] ** 2 + traj.q[:, 0] ** 2 * traj.qd[:, 1] ** 2)
    dissipated = np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t))
    assert energy[0] - energy[-1] > 0.5 * dissipated > 0
    assert energy[-1] - energy[0] == pytest.approx(-dissipated, rel=1e-3)
    with pytest.raises(ValueError, match="bending_damping"):
        AnalyticModel(model7.params, bending_damping=-1.0)


def test_bad_input_names_the_problem():
    with pytest.raises(ValueError, match="delta_f"):
        fit_step_response(T, _response(T), t0=0.0, y0=Y0, delta_f=0.0)
    with pytest.raises(ValueError, match="samples after t0"):
        fit_step_response(T, _response(T), t0=10.0, y0=Y0, delta_f=DF)
    with pytest.raises(ValueError, match="equal length"):
        fit_step_response(T, _response(T)[:-1], t0=0.0, y0=Y0, delta_f=DF)


@pytest.mark.slow
def test_twin_step_omega_agrees_with_the_fft_of_the_true_bend(robot7):
    """As-built twin (NiTi, per-hole friction, lab noise): ωn from the mocap fit vs the FFT peak of
    the twin's noise-free bend, within 3 % (FFT bin 2π/3 s ≈ 2.1 rad/s, refined by a parabola;
    measured seed 1000: 25.62 vs 25.83 rad/s, 0.8 %). The fit's own standard error (0.02 rad/s)
    is far below this: the twin's response is not exactly second order (friction, NiTi)."""
    from scenarios.experiments import calibrate
    from twin import Twin
    config = calibrate.CalibrateConfig()
    twin = Twin.from_robot(robot7, as_built=0, material="niti", friction=True, seed=1000)
    step, truth = calibrate.step_response(twin, config, robot7)
    print(step, truth)
    assert abs(step.omega_n - truth["omega_n_fft_rad_s"]) < 0.03 * truth["omega_n_fft_rad_s"]
    assert abs(step.omega_n - truth["omega_n_fit_rad_s"]) < 0.03 * truth["omega_n_fit_rad_s"]
    assert step.robot_inertia > 0 and 0 < step.zeta < 0.2
