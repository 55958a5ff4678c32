"""CI comparison: x-push on the twin, estimated vs true tip force.

The default pipeline: an as-built robot (``as_built = 0``, models/as_built.py) with the
superelastic NiTi fibre law (``material = "auto"`` → "niti", docs/twin.md §3), hole-by-hole
capstan friction and slack ropes (§4), lab noise; estimators on calibrated parameters
(``estimator_params = "calibrated"``: E(β), μ and the gauge correction identified by the
separate hanging-weight run of the same as-built robot, noise seed 1000 + seed, identified
once per test session into a temporary cache), orientation-based q, arc routing as the paper;
5 s ramp, MAE over the push window (pre-roll excluded), |ΔF| in N, measured on seeds 0/1/2:
    IFS (every Lc mode)  0.0588 / 0.0578 / 0.0577
    EIFS   constant 0.2705 / 0.2540 / 0.2559   model 0.2184 / 0.2184 / 0.2187
           oracle 0.1967 / 0.1319 / 0.1631     simulated 0.0731 / 0.0720 / 0.0733
    EFOGM  constant 0.2854 / 0.2680 / 0.2702   model 0.2353 / 0.2347 / 0.2347
           oracle 0.1815 / 0.1206 / 0.1500     simulated 0.0733 / 0.0728 / 0.0729
(the calibration includes its step response: EFOGM's model carries the identified bending
inertia and damping, docs/calibration.md).
Each threshold is the largest measurement × 1.25, rounded up, so a regression of more than
~20 % fails while noise and float-level platform changes do not. The seed-to-seed spread is
≤ 7 % except with the twin's own Lc (``oracle``, up to 50 %): there the Fz error comes from the
axial row E·A/L0, whose E is the calibrated E(0) (46.08 / 46.77 / 46.44 GPa on the three
calibration runs). The paper's real-time Lc (its dynamic model fed the measured forces and
the known push) is the ``simulated`` mode; ``oracle`` is the twin's own Lc (attribution).
"""

import numpy as np
import pytest

from models import load_robot
from scenarios.experiments import x_push
from scenarios.experiments.estimator_params import separate_calibration
from scenarios.io.config import load_config

pytestmark = pytest.mark.slow  # a 7 s simulated push with the analytic simulation, after a calibration run

# (estimator, lc mode) -> |ΔF| MAE threshold, N
THRESHOLD_NORM = {("IFS", "constant"): 0.074, ("IFS", "oracle"): 0.074,
                  ("EIFS", "constant"): 0.34, ("EIFS", "model"): 0.28, ("EIFS", "oracle"): 0.25,
                  ("EIFS", "simulated"): 0.093,
                  ("EFOGM", "constant"): 0.36, ("EFOGM", "model"): 0.30, ("EFOGM", "oracle"): 0.23,
                  ("EFOGM", "simulated"): 0.092}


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


def test_efogm_ties_eifs_with_real_time_lc(result):
    """Paper: EFOGM beats EIFS with real-time Lc (0.0293 vs 0.0866 N). NOT reproduced with the
    calibrated parameters: with the paper's real-time Lc (``simulated``) the two tie on |ΔF|
    (EFOGM 0.0733 / 0.0728 / 0.0729 vs EIFS 0.0731 / 0.0720 / 0.0733 N on seeds 0–2, within
    1.1 %), and on Fx EFOGM is worse (0.055–0.056 vs 0.036–0.037 N). With the nominal parameters
    EFOGM was ahead (|ΔF| 0.060 vs 0.072 N, docs/estimators.md). Asserted: the tie, within 3 %,
    so that a change that separates them (either way) is noticed."""
    mae = result.summary["mae_N"]
    ratio = mae["EFOGM"]["simulated"]["norm"] / mae["EIFS"]["simulated"]["norm"]
    assert abs(ratio - 1.0) < 0.03, ratio


def test_mocap_lc_is_unusable(result):
    """Paper §4.2: Lc from the motion capture 'did not meet the requirements'. σ = 0.2 mm
    on Lc times E·A/L0 ≈ 9e5 N/m is ~180 N of axial generalized-force noise: orders of
    magnitude worse than the true Lc (measured ratio ≈ 400–1200)."""
    mae = result.summary["mae_N"]
    for est in ("EIFS", "EFOGM"):
        assert mae[est]["measured"]["norm"] > 50 * mae[est]["oracle"]["norm"]


def test_truth_and_series_are_consistent(result):
    summary = result.summary
    assert summary["twin_material"] == "niti" and summary["estimator_modulus"] == "calibrated piecewise"
    assert summary["as_built"]["seed"] == 0 and summary["estimator_params"]["source"] == "calibrated"
    assert summary["mae_attribution_N"]["params"] == "true"
    s = result.series
    f = s["force/x/true"]
    assert f[0] == 0.0 and np.isclose(f.max(), 1.5, atol=1e-2)
    # the analytic simulation (calibrated parameters) starts at their static β under the 500 g weight ...
    robot = load_robot("paper-7disc")
    cal = separate_calibration(robot, seed=0, material="niti", friction=True, routing="arc")
    assert summary["estimator_params"]["friction_coefficient"] == cal.friction_coefficient
    model = cal.model(robot, friction=True, routing="arc", hanging_masses=(0.5, 0, 0))
    assert s["q/beta/analytic"][0] == pytest.approx(model.solve_static(np.zeros(3))[0], rel=1e-9)
    assert np.all(np.isfinite(s["q/beta/analytic"]))
    # ... and ends, under the full push, where the analytic statics put it (slow ramp: quasi-static)
    q_end = model.solve_static(np.zeros(3), wrench=[f[-1], 0, 0, 0, 0, 0])
    assert s["q/beta/analytic"][-1] == pytest.approx(q_end[0], rel=0.02)
    assert set(result.summary["paper_mae_N"]) == {"EIFS", "EFOGM"}
