"""monte-carlo: seeded bootstrap statistics, determinism per seed, per-robot calibration."""

import numpy as np
import pytest

from models import load_robot
from scenarios.experiments import monte_carlo
from scenarios.io.config import load_config

ROBOT = load_robot("paper-7disc")
_TINY = {"robots": 2, "ramp_s": 0.3, "hold_s": 0.1, "preroll_s": 0.1, "estimators": ["IFS", "EIFS"],
         "lc_modes": ["constant", "model"], "bootstrap": 500, "workers": 2}


def test_bootstrap_ci_of_a_normal_mean_matches_the_closed_form():
    """For N normal values the 95 % CI of the mean is ≈ mean ± 1.96 s/√N (s the population σ the
    bootstrap resamples from); 400 values, 4000 resamples: the bound is known to a few %."""
    v = np.random.default_rng(3).normal(1.0, 0.2, 400)
    d = monte_carlo.distribution(v, resamples=4000, rng=np.random.default_rng(0))
    half = 1.96 * v.std() / np.sqrt(len(v))
    assert d["ci95_low"] == pytest.approx(v.mean() - half, abs=0.1 * half)
    assert d["ci95_high"] == pytest.approx(v.mean() + half, abs=0.1 * half)
    assert d["p5"] == pytest.approx(np.percentile(v, 5)) and d["median"] == pytest.approx(np.median(v))
    again = monte_carlo.distribution(v, resamples=4000, rng=np.random.default_rng(0))
    assert again == d


def test_bad_config():
    with pytest.raises(ValueError, match="robots"):
        load_config(monte_carlo.CONFIG, None, {"robots": monte_carlo.MAX_ROBOTS + 1})
    with pytest.raises(ValueError, match="calibration"):
        load_config(monte_carlo.CONFIG, None, {"calibration": "cal.toml"})
    with pytest.raises(ValueError, match="calibration_weights_g"):
        load_config(monte_carlo.CONFIG, None, {"calibration_weights_g": [100.0, 200.0]})


@pytest.fixture(scope="module")
def tiny():
    config = load_config(monte_carlo.CONFIG, None, {**_TINY, "estimator_params": "nominal"})
    return config, monte_carlo.run(config, robot=ROBOT, seed=5)


def test_same_seed_same_result_and_ci_contains_the_mean(tiny):
    config, first = tiny
    again = monte_carlo.run(config, robot=ROBOT, seed=5)
    assert again.summary == first.summary
    robots = first.summary["per_robot"]
    assert [r["as_built_seed"] for r in robots] == [0, 1] and [r["seed"] for r in robots] == [5, 6]
    for est, modes in first.summary["mae_distribution_N"].items():
        for mode, metrics in modes.items():
            for metric, d in metrics.items():
                values = [r["mae_N"][est][mode][metric] for r in robots]
                assert d["mean"] == pytest.approx(np.mean(values))
                assert d["ci95_low"] <= d["mean"] <= d["ci95_high"]
                assert min(values) <= d["p5"] <= d["median"] <= d["p95"] <= max(values)
    # two as-built robots with their own noise: not the same MAE
    assert robots[0]["mae_N"]["EIFS"]["constant"]["x"] != robots[1]["mae_N"]["EIFS"]["constant"]["x"]
    # robot i is (as_built + i, seed + i): robot 1 alone replays
    alone = load_config(monte_carlo.CONFIG, None, {**_TINY, "estimator_params": "nominal", "robots": 1, "as_built": 1})
    assert monte_carlo.run(alone, robot=ROBOT, seed=6).summary["per_robot"][0]["mae_N"] == robots[1]["mae_N"]


@pytest.mark.slow
def test_each_robot_is_calibrated_on_its_own_as_built_twin():
    """Calibrated mode: a calibration TOML per robot, identified on that robot's as-built twin
    (its E(0) within 5 % of that robot's true modulus, the NiTi twin's law fitted), and used."""
    config = load_config(monte_carlo.CONFIG, None, {**_TINY, "calibration_weights_g": [200.0 * k for k in range(1, 8)]})
    result = monte_carlo.run(config, robot=ROBOT, seed=0)
    assert set(result.attachments) == {"calibration-robot-0.toml", "calibration-robot-1.toml"}
    for r in result.summary["per_robot"]:
        assert r["calibrated"]["youngs_modulus_Pa"] == pytest.approx(r["true"]["youngs_modulus_Pa"], rel=0.05)
    assert result.attachments["calibration-robot-0.toml"] != result.attachments["calibration-robot-1.toml"]
