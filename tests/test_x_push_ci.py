"""CI comparison: x-push on the twin, estimated vs true tip force.

The default pipeline: twin with the superelastic NiTi fibre law (``material = "auto"`` →
"niti", docs/twin.md §3), hole-by-hole capstan friction and slack ropes (§4), lab noise;
estimators on the nominal constant modulus (``modulus = "constant"``, the preset's Ea),
orientation-based q, arc routing as the paper; 5 s ramp, MAE over the push window (pre-roll
excluded), |ΔF| in N, measured on seeds 0/1/2:
    IFS (every Lc mode)  0.0313 / 0.0299 / 0.0299
    EIFS   constant 0.260 / 0.243 / 0.245   model 0.2075 / 0.2076 / 0.2078   oracle 0.0958 / 0.0955 / 0.0965
    EFOGM  constant 0.292 / 0.273 / 0.275   model 0.2401 / 0.2392 / 0.2392   oracle 0.0626 / 0.0629 / 0.0636
Seed-to-seed spread is ≤ 7 %; each threshold is the largest measurement × 1.25, rounded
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
THRESHOLD_NORM = {("IFS", "constant"): 0.040, ("IFS", "oracle"): 0.040,
                  ("EIFS", "constant"): 0.33, ("EIFS", "model"): 0.26, ("EIFS", "oracle"): 0.121,
                  ("EFOGM", "constant"): 0.37, ("EFOGM", "model"): 0.31, ("EFOGM", "oracle"): 0.080}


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
    magnitude worse than the true Lc (measured ratio ≈ 1400–1900)."""
    mae = result.summary["mae_N"]
    for est in ("EIFS", "EFOGM"):
        assert mae[est]["measured"]["norm"] > 50 * mae[est]["oracle"]["norm"]


def test_truth_and_series_are_consistent(result):
    assert result.summary["twin_material"] == "niti" and result.summary["estimator_modulus"] == "constant"
    s = result.series
    f = s["force/x/true"]
    assert f[0] == 0.0 and np.isclose(f.max(), 1.5, atol=1e-2)
    # the analytic simulation starts at the analytic static β under the 500 g weight ...
    from estimators import AnalyticModel

    model = AnalyticModel(load_robot("paper-7disc"), modulus="constant", hanging_masses=(0.5, 0, 0))
    assert s["q/beta/analytic"][0] == pytest.approx(model.solve_static(np.zeros(3))[0], rel=1e-9)
    assert np.all(np.isfinite(s["q/beta/analytic"]))
    # ... and ends, under the full push, where the analytic statics put it (slow ramp: quasi-static)
    q_end = model.solve_static(np.zeros(3), wrench=[f[-1], 0, 0, 0, 0, 0])
    assert s["q/beta/analytic"][-1] == pytest.approx(q_end[0], rel=0.02)
    assert set(result.summary["paper_mae_N"]) == {"EIFS", "EFOGM"}
