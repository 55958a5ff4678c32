"""CI comparison for the shape-aware SAFE: short x-push on the twin, estimated vs true tip force.

Thresholds come from the measurement on seeds 0 / 1 / 2 (x-push with a 5 s ramp, otherwise the
default config: 7 discs, as-built robot 0, twin NiTi fibre law + hole-by-hole friction + lab
noise 0.2 mm / 5 mrad / 0.01 N fed to SAFE as its measurement noise; SAFE on the calibrated
parameters of the separate hanging-weight run, seed 1000 + seed), MAE over the push window
(pre-roll excluded), N:
    SAFE      (Fz free)   Fx 0.1082 / 0.0982 / 0.0935   |ΔF| 0.4697 / 0.4484 / 0.4167
    SAFE-Fz0  (Fz = 0)    Fx 0.0332 / 0.0339 / 0.0338   |ΔF| 0.0334 / 0.0340 / 0.0340
    IFS       (Fz = 0)    Fx 0.0540 / 0.0533 / 0.0536   |ΔF| 0.0588 / 0.0578 / 0.0577
Each threshold is the largest measurement × 1.25, rounded up. With the nominal parameters
(the earlier default) SAFE was at Fx 0.025–0.036, |ΔF| 0.22–0.24 N: the calibrated E(0),
2–4 % below the preset's, also sets SAFE's axial stiffness, and its Fz error doubles. SAFE-Fz0
beats IFS on Fx here (0.033 against 0.054 N) but not with the nominal parameters (0.046 against
0.024 N), so no ordering is asserted (docs/estimators.md).
"""

import numpy as np
import pytest

from models import load_robot
from scenarios.experiments import x_push
from scenarios.io.config import load_config

pytestmark = pytest.mark.slow  # a 7 s simulated push

# estimator -> (Fx, |ΔF|) MAE thresholds, N
THRESHOLD = {"SAFE": (0.14, 0.59), "SAFE-Fz0": (0.043, 0.043)}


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


def test_covariance_summary_matches_the_series(result):
    """summary.json's predicted σ is the window mean of the recorded 1σ series."""
    s, window = result.series, result.time >= 1.0 - 1e-9
    for est, dof in (("SAFE", 3), ("SAFE-Fz0", 2)):
        c = result.summary["covariance"][est]["shape"]
        assert c["nees_dof"] == dof and np.isfinite(c["nees_mean"]) and c["nees_mean"] > 0
        for ax, sigma in c["sigma_mean_N"].items():
            assert sigma == pytest.approx(np.mean(s[f"sigma/{ax}/{est}/shape"][window]), rel=1e-12)
            err = (s[f"force/{ax}/{est}/shape"] - s[f"force/{ax}/true"])[window]  # only |ΔF| is kept as a series
            assert c["error_std_N"][ax] == pytest.approx(np.std(err), rel=1e-12)
