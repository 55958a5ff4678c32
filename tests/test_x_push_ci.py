"""CI comparison: x-push on the twin, estimated vs true tip force.

The default pipeline: an as-built robot (``as_built = 0``, models/as_built.py) with the
superelastic NiTi fibre law (``material = "auto"`` → "niti", docs/twin.md §3), hole-by-hole
capstan friction and slack ropes (§4), lab noise; estimators on the nominal preset
(``estimator_params = "nominal"``, constant modulus, the preset's Ea), orientation-based q, arc
routing as the paper; 5 s ramp, MAE over the push window (pre-roll excluded), |ΔF| in N,
measured on seeds 0/1/2:
    IFS (every Lc mode)  0.0316 / 0.0310 / 0.0311
    EIFS   constant 0.2585 / 0.2471 / 0.2488   model 0.2104 / 0.2106 / 0.2105
           oracle 0.0469 / 0.0462 / 0.0473     simulated 0.1374 / 0.1376 / 0.1376
    EFOGM  constant 0.2885 / 0.2736 / 0.2751   model 0.2405 / 0.2385 / 0.2375
           oracle 0.0603 / 0.0596 / 0.0657     simulated 0.0961 / 0.0985 / 0.0977
Seed-to-seed spread is ≤ 10 %; each threshold is the largest measurement × 1.25, rounded
up, so a regression of more than ~20 % fails while noise and float-level platform
changes do not. The paper's real-time Lc (its dynamic model fed the measured forces and
the known push) is the ``simulated`` mode; ``oracle`` is the twin's own Lc (attribution).
"""

import numpy as np
import pytest

from models import load_robot
from scenarios.experiments import x_push
from scenarios.io.config import load_config

pytestmark = pytest.mark.slow  # a 27 s simulated push with the analytic simulation

# (estimator, lc mode) -> |ΔF| MAE threshold, N
THRESHOLD_NORM = {("IFS", "constant"): 0.040, ("IFS", "oracle"): 0.040,
                  ("EIFS", "constant"): 0.33, ("EIFS", "model"): 0.27, ("EIFS", "oracle"): 0.060,
                  ("EIFS", "simulated"): 0.18,
                  ("EFOGM", "constant"): 0.37, ("EFOGM", "model"): 0.31, ("EFOGM", "oracle"): 0.083,
                  ("EFOGM", "simulated"): 0.13}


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
    """Paper §4.2: constant Lc is a main error source (EIFS 0.1903 vs 0.0866 N, EFOGM 0.1908 vs 0.0293 N),
    against the paper's real-time Lc (``simulated``) and against the twin's own Lc."""
    mae = result.summary["mae_N"]
    for est in ("EIFS", "EFOGM"):
        for tracked in ("simulated", "oracle"):
            assert mae[est]["constant"]["norm"] > 1.3 * mae[est][tracked]["norm"]


def test_efogm_beats_eifs_with_real_time_lc(result):
    """Paper: EFOGM beats EIFS with real-time Lc (0.0293 vs 0.0866 N). Reproduced with the paper's
    real-time Lc (``simulated``) on every seed. NOT reproduced, and not asserted: the paper's tie
    with constant Lc (EFOGM ~12 % worse here), and the ordering with the twin's own Lc on the
    as-built robot (EFOGM 0.060–0.066 vs EIFS 0.046–0.047 N)."""
    mae = result.summary["mae_N"]
    assert mae["EFOGM"]["simulated"]["norm"] < mae["EIFS"]["simulated"]["norm"]


def test_mocap_lc_is_unusable(result):
    """Paper §4.2: Lc from the motion capture 'did not meet the requirements'. σ = 0.2 mm
    on Lc times E·A/L0 ≈ 9e5 N/m is ~180 N of axial generalized-force noise: orders of
    magnitude worse than the true Lc (measured ratio ≈ 1400–1900)."""
    mae = result.summary["mae_N"]
    for est in ("EIFS", "EFOGM"):
        assert mae[est]["measured"]["norm"] > 50 * mae[est]["oracle"]["norm"]


def test_truth_and_series_are_consistent(result):
    assert result.summary["twin_material"] == "niti" and result.summary["estimator_modulus"] == "constant"
    assert result.summary["as_built"]["seed"] == 0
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
