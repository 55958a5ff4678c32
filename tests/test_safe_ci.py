"""CI comparison for the shape-aware SAFE: short x-push on the twin, estimated vs true tip force.

Thresholds come from the measurement on seeds 0 / 1 / 2 (x-push with a 5 s ramp, otherwise the
default config: 7 discs, twin eq 46 NiTi law + capstan friction + lab noise 0.2 mm / 5 mrad /
0.01 N fed to SAFE as its measurement noise; observers IFS, SAFE, SAFE-Fz0, no analytic
simulation), MAE over the push window (pre-roll excluded), N:
    SAFE      (Fz free)   Fx 0.0376 / 0.0434 / 0.0377   |ΔF| 0.1059 / 0.1165 / 0.0986
    SAFE-Fz0  (Fz = 0)    Fx 0.0116 / 0.0135 / 0.0143   |ΔF| 0.0121 / 0.0140 / 0.0148
    IFS       (Fz = 0)    Fx 0.0269 / 0.0274 / 0.0281   |ΔF| 0.0325 / 0.0325 / 0.0331
Each threshold is the largest measurement × 1.25, rounded up. With the same information
(Fz = 0) SAFE-Fz0 beat IFS on Fx on every seed (largest 0.0143 against smallest 0.0269 N),
so that ordering is asserted too. Recorded in docs/estimators.md.
"""

import numpy as np
import pytest

from models import load_robot
from scenarios.experiments import x_push
from scenarios.io.config import load_config

pytestmark = pytest.mark.slow  # a 7 s simulated push

# estimator -> (Fx, |ΔF|) MAE thresholds, N
THRESHOLD = {"SAFE": (0.055, 0.146), "SAFE-Fz0": (0.018, 0.019)}


@pytest.fixture(scope="module")
def result():
    config = load_config(x_push.CONFIG, None, {"ramp_s": 5.0, "simulate_model": False,
                                               "estimators": ["IFS", "SAFE", "SAFE-Fz0"],
                                               "lc_modes": ["constant", "oracle"]})
    return x_push.run(config, robot=load_robot("paper-7disc"), seed=0)


@pytest.mark.parametrize("est", sorted(THRESHOLD))
def test_safe_mae_below_threshold(result, est):
    mae = result.summary["mae_N"][est]["shape"]
    fx, norm = THRESHOLD[est]
    print(f"{est}: Fx MAE {mae['x']:.4f} N (threshold {fx}), |dF| MAE {mae['norm']:.4f} N (threshold {norm})")
    assert mae["x"] < fx and mae["norm"] < norm


def test_safe_with_the_fz0_prior_beats_ifs_on_fx(result):
    mae = result.summary["mae_N"]
    assert mae["SAFE-Fz0"]["shape"]["x"] < min(mae["IFS"][m]["x"] for m in ("constant", "oracle"))


def test_covariance_summary_matches_the_series(result):
    """summary.json's predicted σ is the window mean of the recorded 1σ series."""
    s, window = result.series, result.time >= 1.0 - 1e-9
    for est, dof in (("SAFE", 3), ("SAFE-Fz0", 2)):
        c = result.summary["covariance"][est]["shape"]
        assert c["nees_dof"] == dof and np.isfinite(c["nees_mean"]) and c["nees_mean"] > 0
        for ax, sigma in c["sigma_mean_N"].items():
            assert sigma == pytest.approx(np.mean(s[f"sigma/{ax}/{est}/shape"][window]), rel=1e-12)
            err = s[f"error/{ax}/{est}/shape"][window]
            assert c["error_std_N"][ax] == pytest.approx(np.std(err), rel=1e-12)
