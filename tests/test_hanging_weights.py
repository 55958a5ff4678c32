"""hanging-weights (paper Fig 2) end to end, checked against statics and the paper's findings."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from models import load_robot
from scenarios.cli.main import main as cli_main
from scenarios.io.config import config_from_dict
from scenarios.experiments.hanging_weights import CONFIG, PAPER_DC_GAIN, format_table, run

WEIGHTS = [100.0, 500.0, 1000.0, 1500.0]


@pytest.fixture(scope="module")
def results():
    cfg = config_from_dict(CONFIG, {"weights_g": WEIGHTS, "measure_s": 0.5})
    return {name: run(cfg, robot=load_robot(name), seed=3) for name in ("paper-3disc", "paper-7disc")}


def _col(result, name):
    header, rows = result.tables["beta_vs_weight"]
    return np.array([r[header.index(name)] for r in rows])


def _windows(result):
    """Index arrays of the per-weight measurement windows (split at the settling gaps)."""
    t = result.time
    cuts = np.nonzero(np.diff(t) > 2.5 / 120.0)[0] + 1
    return np.split(np.arange(t.size), cuts)


@pytest.mark.parametrize("name", ["paper-3disc", "paper-7disc"])
def test_gauge_reads_the_weight(results, name):
    """At rest the rope carries exactly m g (Newton on the hanging mass)."""
    res = results[name]
    g = res.summary["gravity_m_s2"]
    windows = _windows(res)
    assert len(windows) == len(WEIGHTS)
    for w_g, idx in zip(WEIGHTS, windows):
        f = w_g / 1000 * g
        assert np.allclose(res.series["tension/1/true"][idx], f, rtol=1e-3)
        # gauge noise σ = 0.01 N (TwinOptions default): the window mean is within 5σ/√n
        assert abs(np.mean(res.series["tension/1/measured"][idx]) - f) < 5 * 0.01 / np.sqrt(idx.size)


@pytest.mark.parametrize("name", ["paper-3disc", "paper-7disc"])
def test_mocap_beta_is_unbiased(results, name):
    """β from the noisy tip position (as the paper) averages to the true β within 5 σ_mean."""
    res = results[name]
    n = np.array([idx.size for idx in _windows(res)])
    diff = _col(res, "beta_measured_rad") - _col(res, "beta_true_rad")
    sigma_mean = _col(res, "beta_measured_std_rad") / np.sqrt(n)
    assert np.all(np.abs(diff) < 5 * sigma_mean)


@pytest.mark.parametrize("name", ["paper-3disc", "paper-7disc"])
def test_model_column_small_load_closed_form(results, name):
    """Small β: constant-E model β = d F / (E Ip/L0 + 3 Es Is/L0) (linear beam, notes discr. 1)."""
    r = load_robot(name)
    k = (r.backbone_youngs_modulus * r.backbone_second_moment
         + 3 * r.cable_youngs_modulus * r.cable_second_moment) / r.length
    beta0 = r.pitch_radius * 0.1 * 9.81 / k
    assert _col(results[name], "beta_model_constE_rad")[0] == pytest.approx(beta0, rel=0.01)


def test_validity_flags_and_formula(results):
    for name, res in results.items():
        r = load_robot(name)
        true = _col(res, "beta_true_rad")
        assert list(_col(res, "within_validity")) == list(true <= 0.2 * r.n_sections)
        f = np.asarray(WEIGHTS) / 1000 * 9.81
        assert np.allclose(_col(res, "beta_formula_rad").astype(float), PAPER_DC_GAIN[r.n_discs] * f)
    # 3 discs: the twin bends past 0.4 rad at 1500 g only (β 0.37 at 1000 g)
    assert list(_col(results["paper-3disc"], "within_validity")) == [True, True, True, False]
    assert all(_col(results["paper-7disc"], "within_validity"))


def test_paper_findings(results):
    """Paper §4.1.1: slope ≈ 0.0345 rad/N; constant-E error grows past β = 0.2n for 3 discs
    (14 % at β = 0.5 in the lab) while the 7-disc robot stays close."""
    for res in results.values():
        # measured first run: 3 discs 0.0369, 7 discs 0.0378 rad/N (7 % and 10 % above 0.0345)
        assert res.summary["slope_rad_per_N"]["twin_true"] == pytest.approx(0.0345, rel=0.12)
    rel3 = np.abs(_col(results["paper-3disc"], "beta_true_rad") / _col(results["paper-3disc"], "beta_model_constE_rad") - 1)
    rel7 = np.abs(_col(results["paper-7disc"], "beta_true_rad") / _col(results["paper-7disc"], "beta_model_constE_rad") - 1)
    # measured: 3 discs 17 % at 1500 g (β 0.58), 7 discs 3 % at 1500 g (β 0.56)
    assert rel3[-1] > 0.10 and rel7[-1] < 0.05 and rel3[-1] > 3 * rel7[-1]


def test_table_and_frames(results):
    res = results["paper-7disc"]
    assert len(res.frames) == len(WEIGHTS)
    assert res.frames[-1].backbone.shape[1] == 3 and len(res.frames[-1].cables) == 3
    text = format_table(res)
    assert "β eq46" in text and "1500" in text and "0.03450 rad/N" in text


def test_cli_writes_summary_and_rrd(tmp_path, capsys):
    from rerun.chunk import RrdReader

    code = cli_main(["hanging-weights", "--robot", "paper-7disc", "--set", "weights_g=[300, 600]",
                     "--set", "measure_s=0.1", "--out", str(tmp_path), "--rrd", str(tmp_path / "hw.rrd"),
                     "--quiet"])
    assert code == 0
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert doc["scenario"] == "hanging-weights" and doc["config"]["scenario"]["weights_g"] == [300.0, 600.0]
    assert len(doc["tables"]["beta_vs_weight"]["rows"]) == 2
    rows = sum(c.num_rows for c in RrdReader(tmp_path / "hw.rrd").stream()
               if c.entity_path == "/q/beta" and not c.is_static)
    with open(tmp_path / "q.csv") as fh:
        n_csv = sum(1 for _ in fh) - 1
    assert 2 * 12 <= n_csv <= 2 * 13  # 0.1 s at 120 Hz per weight
    assert rows == len(range(0, n_csv, 4))  # the recording keeps every 4th: 30 Hz
    assert "β mocap" in capsys.readouterr().out




def test_bad_input_one_line():
    p = subprocess.run([sys.executable, "-m", "scenarios.experiments.hanging_weights", "--set", "cable=4"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "'cable' = 4" in p.stderr


def test_seeded_and_deterministic():
    cfg = config_from_dict(CONFIG, {"weights_g": [400.0], "measure_s": 0.1})
    robot = load_robot("paper-7disc")
    a, b, c = (run(cfg, robot=robot, seed=s) for s in (5, 5, 6))
    assert np.array_equal(a.series["q/beta/measured"], b.series["q/beta/measured"])
    assert not np.array_equal(a.series["q/beta/measured"], c.series["q/beta/measured"])
    assert np.array_equal(a.series["q/beta/true"], c.series["q/beta/true"])  # noise only
