"""error-budget: structure, exact zero contributions where the physics says so, seeds."""

import numpy as np
import pytest

from models import load_robot
from scenarios.experiments import error_budget
from scenarios.io.config import load_config


@pytest.fixture(scope="module")
def result():
    config = load_config(error_budget.CONFIG, None, {
        "sources": ["axial_compression", "hysteresis", "gauge_noise", "disc_mass_ignored"],
        "seeds": 2, "ramp_s": 0.5, "hold_s": 0.2, "workers": 2})
    return error_budget.run(config, robot=load_robot("paper-7disc"), seed=0)


def test_hysteresis_is_counted_against_the_niti_law_it_needs(result):
    """hysteresis runs on top of the eq 46 law: its baseline variant is added even when not
    selected, so its contribution is the loading/unloading part alone."""
    s = result.summary
    assert set(s["mae_norm_N"]) == {"ideal", "axial_compression", "eq46_modulus", "hysteresis", "gauge_noise",
                                    "disc_mass_ignored", "all"}
    stats = s["mae_norm_N"]
    for est, c in s["contribution_N"]["hysteresis"].items():
        assert c == pytest.approx(stats["hysteresis"][est]["mean"] - stats["eq46_modulus"][est]["mean"])
    # with an unloading ramp the residual strain makes hysteresis cost something
    assert s["contribution_N"]["hysteresis"]["EIFS"] > 0.0


def test_static_estimators_do_not_see_the_mass_matrix(result):
    """IFS and EIFS are quasi-static: the disc masses in M cannot change them at all."""
    c = result.summary["contribution_N"]["disc_mass_ignored"]
    assert c["IFS"] == 0.0 and c["EIFS"] == 0.0


def test_ifs_has_no_axial_row(result):
    """IFS drops the Lc equation: constant vs true Lc changes its estimate only through the
    kinematics (∂P/∂β ∝ Lc, a 1e-5 relative effect), EIFS/EFOGM through E·A/L0."""
    c = result.summary["contribution_N"]["axial_compression"]
    assert abs(c["IFS"]) < 1e-3
    assert c["EIFS"] > 0.05 and c["EFOGM"] > 0.05


def test_shape_aware_estimators_use_no_lc_and_no_mass_matrix(result):
    """SAFE's rod model takes only the robot's geometry, modulus law and friction coefficient:
    the constant-vs-true Lc and the disc masses of the CC model cannot change its estimate."""
    c = result.summary["contribution_N"]
    for est in ("SAFE", "SAFE-Fz0"):
        assert c["axial_compression"][est] == 0.0 and c["disc_mass_ignored"][est] == 0.0
    stats = result.summary["mae_norm_N"]
    assert stats["gauge_noise"]["SAFE"]["n"] == 2 and stats["gauge_noise"]["SAFE"]["std"] > 0.0


def test_noise_runs_over_seeds_deterministic_runs_once(result):
    stats = result.summary["mae_norm_N"]
    assert stats["ideal"]["EIFS"]["n"] == 1 and stats["ideal"]["EIFS"]["std"] == 0.0
    assert stats["gauge_noise"]["EIFS"]["n"] == 2 and stats["gauge_noise"]["EIFS"]["std"] > 0.0
    assert np.all(np.isfinite(result.series["error/norm/EIFS/all"]))
