"""Hanging-weight calibration: known gauges, E(β) and μ recovered from data of a known model.

The data are made by the analytic model's own statics with a known piecewise E(β), a known
friction coefficient (the capstan loss holding the loading branch short of, and the
unloading branch beyond, the friction-free pose), gauge offset and gain, and seeded noise.
The calibration must recover them within its reported standard errors (3σ, every seed).
"""

import dataclasses
import math

import numpy as np
import pytest

from estimators import AnalyticModel
from estimators.calibration import G, HangingWeightData, calibrate_hanging_weights, load_calibration
from estimators.modulus import PiecewiseLinearModulus
from models import load_robot

ROBOT = load_robot("paper-7disc")
EA, EM = ROBOT.backbone_youngs_modulus, ROBOT.backbone_martensite_modulus
TRUE_LAW = PiecewiseLinearModulus("truth", (0.0, 0.25, 0.9), (EA, EA + 1.2e10 * 0.25, 33e9), (0.0, -1.2e10, 0.0))
MU, OFFSET, GAIN = 0.08, np.array([0.05, -0.03, 0.02]), np.array([1.02, 0.99, 1.0])


def synthetic(seed: int, *, unload: bool = True, beta_noise: float = 2e-4) -> HangingWeightData:
    rng = np.random.default_rng(seed)
    model = AnalyticModel(dataclasses.replace(ROBOT, friction_coefficient=0.0), modulus=TRUE_LAW, friction=False)
    levels = [m / 1000 for m in range(100, 1501, 100)]
    rows = []
    for cable in (1, 2, 3):
        seq = [(m, True) for m in levels] + ([(m, False) for m in levels[-2::-1]] if unload else [])
        q = None
        for m, loading in seq:
            beta, s = 0.0, 1.0 if loading else -1.0
            for _ in range(60):   # the pose where K_β = (D F)_β ∓ F(e^{μη} − 1) D_β1
                t = np.zeros(3)
                t[cable - 1] = m * G * (1 - s * math.expm1(MU * beta * (1 - 0.5 / ROBOT.n_sections)))
                q = model.solve_static(t, q0=q)
                if abs(q[0] - beta) < 1e-14:
                    break
                beta = q[0]
            true = np.zeros(3)
            true[cable - 1] = m * G
            rows.append((cable, m, loading, q + rng.normal(0, [beta_noise, beta_noise, 1e-5]),
                         GAIN * true + OFFSET + rng.normal(0, 0.01, 3)))
    c, m, ld, q, r = zip(*rows)
    return HangingWeightData(np.array(c), np.array(m), np.array(ld), np.array(q), np.array(r), source="synthetic")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recovers_gauges_friction_and_modulus_within_reported_errors(seed):
    data = synthetic(seed)
    cal = calibrate_hanging_weights(ROBOT, data)
    assert abs(cal.friction_coefficient - MU) < 3 * cal.friction_coefficient_se
    assert np.all(np.abs(cal.gauges.offset - OFFSET) < 3 * cal.gauges.offset_se)
    assert np.all(np.abs(cal.gauges.gain - GAIN) < 3 * cal.gauges.gain_se)
    assert abs(cal.modulus.c0[0] - EA) < 3 * cal.modulus_se[0]
    # over the data's β range both identified laws follow the true one: the only error left is
    # the break position (a grid of the data's β) and noise; 0.5 % and 1 % of E
    b = np.linspace(*cal.beta_range, 200)
    assert np.max(np.abs(cal.modulus(b) / TRUE_LAW(b) - 1)) < 0.01
    smooth = cal.modulus_law("smooth")
    assert np.median(np.abs(smooth(b) / TRUE_LAW(b) - 1)) < 0.005
    assert np.max(np.abs(smooth(b) / TRUE_LAW(b) - 1)) < 0.02


def test_noise_free_data_are_fitted_to_rounding():
    cal = calibrate_hanging_weights(ROBOT, synthetic(0, beta_noise=0.0))
    assert cal.rms_residual < 1e-3 * 0.01 * ROBOT.pitch_radius * 15   # ≪ gauge noise × moment arm
    assert abs(cal.friction_coefficient - MU) < 1e-3


def test_loading_only_leaves_mu_unidentified():
    cal = calibrate_hanging_weights(ROBOT, synthetic(0, unload=False))
    assert cal.friction_coefficient == ROBOT.friction_coefficient and math.isnan(cal.friction_coefficient_se)


def test_toml_round_trip_and_model(tmp_path):
    cal = calibrate_hanging_weights(ROBOT, synthetic(1))
    back = load_calibration(cal.save(tmp_path / "cal.toml"))
    b = np.linspace(0, 1.5, 50)
    assert np.array_equal(back.modulus(b), cal.modulus(b))
    assert back.friction_coefficient == cal.friction_coefficient and back.smooth == cal.smooth
    assert np.array_equal(back.gauges.correct([1.0, 2.0, 3.0]), cal.gauges.correct([1.0, 2.0, 3.0]))
    model = back.model(ROBOT)
    assert model.friction_coefficient == cal.friction_coefficient
    with pytest.raises(ValueError, match="calibration is for robot 'paper-7disc'"):
        back.model(load_robot("paper-3disc"))


def test_bad_input_names_the_problem(tmp_path):
    with pytest.raises(ValueError, match="cable must be"):
        HangingWeightData(np.array([4, 1, 1]), np.ones(3), np.ones(3, bool), np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="mass must hold >= 3 weights"):
        HangingWeightData(np.array([1, 1, 1]), np.array([1, 0, 1]), np.ones(3, bool), np.zeros((3, 3)),
                          np.zeros((3, 3)))
    few = HangingWeightData(np.array([1, 1, 1]), np.array([.1, .2, .3]), np.ones(3, bool),
                            np.array([[.01, 0, .37], [.02, 0, .37], [.03, 0, .37]]), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="needs >= 7 distinct weight levels"):
        calibrate_hanging_weights(ROBOT, few)
    bad = tmp_path / "bad.toml"
    bad.write_text('robot = "x"\n', encoding="utf-8")
    with pytest.raises(ValueError, match="lacks key 'gauges'"):
        load_calibration(bad)
    with pytest.raises(ValueError, match="cannot be read"):
        load_calibration(tmp_path / "missing.toml")
