"""CI comparison: x-push on the twin, estimated vs true tip force.

Paper-reproduction configuration: twin with the paper's eq 46 NiTi law (``material = "eq46"``;
the default twin material is the superelastic fibre law, docs/twin.md §3), hole-by-hole
capstan friction and slack ropes (§4), lab noise, estimators on orientation-based q, arc
routing as the paper; 5 s ramp, MAE over the push window (pre-roll excluded), |ΔF| in N,
measured on seeds 0/1/2:
    IFS (every Lc mode)  0.0458 / 0.0459 / 0.0464
    EIFS   constant 0.366 / 0.349 / 0.351   model 0.283 / 0.284 / 0.284   oracle 0.147 / 0.147 / 0.148
    EFOGM  constant 0.429 / 0.408 / 0.407   model 0.351 / 0.348 / 0.345   oracle 0.070 / 0.066 / 0.062
Seed-to-seed spread is ≤ 12 %; each threshold is the largest measurement × 1.25, rounded
up, so a regression of more than ~20 % fails while noise and float-level platform
changes do not.
"""

import numpy as np
import pytest

from models import load_robot
from scenarios.experiments import x_push
from scenarios.io.config import load_config

pytestmark = pytest.mark.slow  # a 27 s simulated push with the analytic simulation

# (estimator, lc mode) -> |ΔF| MAE threshold, N
THRESHOLD_NORM = {("IFS", "constant"): 0.058, ("IFS", "oracle"): 0.058,
                  ("EIFS", "constant"): 0.46, ("EIFS", "model"): 0.36, ("EIFS", "oracle"): 0.19,
                  ("EFOGM", "constant"): 0.54, ("EFOGM", "model"): 0.44, ("EFOGM", "oracle"): 0.087}


@pytest.fixture(scope="module")
def result():
    config = load_config(x_push.CONFIG, None, {"ramp_s": 5.0, "material": "eq46"})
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
