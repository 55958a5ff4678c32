"""CI comparison: x-push on the twin, estimated vs true tip force.

Thresholds come from the first honest measurement (seeds 0/1/2, 5 s ramp, default config:
twin eq 46 NiTi law + capstan friction + lab noise, estimators on orientation-based q,
arc routing as the paper), MAE over the push window (pre-roll excluded), |ΔF| in N:
    IFS (every Lc mode)  0.0325 / 0.0325 / 0.0331
    EIFS   constant 0.367 / 0.351 / 0.353   model 0.280 / 0.280 / 0.280   oracle 0.240 / 0.239 / 0.241
    EFOGM  constant 0.430 / 0.411 / 0.408   model 0.348 / 0.347 / 0.342   oracle 0.154 / 0.155 / 0.161
Seed-to-seed spread is ≤ 5 %; each threshold is the largest measurement × 1.25, rounded
up, so a regression of more than ~20 % fails while noise and float-level platform
changes do not. Recorded in docs/estimators.md.
"""

import numpy as np
import pytest

from models import load_robot
from scenarios.experiments import x_push
from scenarios.io.config import load_config

pytestmark = pytest.mark.slow  # a 27 s simulated push with the analytic simulation

# (estimator, lc mode) -> |ΔF| MAE threshold, N
THRESHOLD_NORM = {("IFS", "constant"): 0.042, ("IFS", "oracle"): 0.042,
                  ("EIFS", "constant"): 0.46, ("EIFS", "model"): 0.36, ("EIFS", "oracle"): 0.31,
                  ("EFOGM", "constant"): 0.54, ("EFOGM", "model"): 0.44, ("EFOGM", "oracle"): 0.21}


@pytest.fixture(scope="module")
def result():
    config = load_config(x_push.CONFIG, None, {"ramp_s": 5.0})
    return x_push.run(config, robot=load_robot("paper-7disc"), seed=0)


@pytest.mark.parametrize("key", sorted(THRESHOLD_NORM))
def test_mae_below_threshold(result, key):
    est, mode = key
    mae = result.summary["mae_N"][est][mode]["norm"]
    print(f"{est}/{mode}: |dF| MAE {mae:.4f} N (threshold {THRESHOLD_NORM[key]})")
    assert mae < THRESHOLD_NORM[key]


def test_ignoring_axial_compression_hurts(result):
    """Paper §4.2: constant Lc is a main error source (EIFS 0.1903 vs 0.0866 N, EFOGM 0.1908 vs 0.0293 N)."""
    mae = result.summary["mae_N"]
    for est in ("EIFS", "EFOGM"):
        assert mae[est]["constant"]["norm"] > 1.3 * mae[est]["oracle"]["norm"]


def test_efogm_no_worse_than_eifs_with_true_lc(result):
    """Paper: EFOGM beats EIFS with real-time Lc. With constant Lc the twin does NOT reproduce
    the paper's tie (docs/estimators.md): only the real-time (oracle) case is asserted."""
    mae = result.summary["mae_N"]
    assert mae["EFOGM"]["oracle"]["norm"] <= mae["EIFS"]["oracle"]["norm"]


def test_mocap_lc_is_unusable(result):
    """Paper §4.2: Lc from the motion capture 'did not meet the requirements'. σ = 0.2 mm
    on Lc times E·A/L0 ≈ 9e5 N/m is ~180 N of axial generalized-force noise: orders of
    magnitude worse than the true Lc (measured ratio ≈ 600–850)."""
    mae = result.summary["mae_N"]
    for est in ("EIFS", "EFOGM"):
        assert mae[est]["measured"]["norm"] > 50 * mae[est]["oracle"]["norm"]


def test_truth_and_series_are_consistent(result):
    s = result.series
    f = s["force/x/true"]
    assert f[0] == 0.0 and np.isclose(f.max(), 1.5, atol=1e-2)
    # the analytic simulation starts at the analytic static β under the 500 g weight ...
    from estimators import AnalyticModel

    model = AnalyticModel(load_robot("paper-7disc"), modulus="eq46", hanging_masses=(0.5, 0, 0))
    assert s["q/beta/analytic"][0] == pytest.approx(model.solve_static(np.zeros(3))[0], rel=1e-9)
    assert np.all(np.isfinite(s["q/beta/analytic"]))
    # ... and ends, under the full push, where the analytic statics put it (slow ramp: quasi-static)
    q_end = model.solve_static(np.zeros(3), wrench=[f[-1], 0, 0, 0, 0, 0])
    assert s["q/beta/analytic"][-1] == pytest.approx(q_end[0], rel=0.02)
    assert set(result.summary["paper_mae_N"]) == {"EIFS", "EFOGM"}
