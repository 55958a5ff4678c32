"""Runs beyond the model's validity (β > 0.2 n) warn in the output and in summary.json."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from models import load_robot
from scenarios.experiments.pipeline import validity_warnings
from scenarios.io.results import ScenarioResult, write_outputs

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("robot, peak, warns", [
    ("paper-7disc", 1.19, False), ("paper-7disc", 1.21, True), ("paper-3disc", 0.39, False),
    ("paper-3disc", -0.41, True),
])
def test_warning_iff_beta_beyond_0p2n(robot, peak, warns):
    r = load_robot(robot)
    out = validity_warnings(r, np.linspace(0.0, peak, 50))
    assert bool(out) == warns
    if warns:
        assert f"{abs(peak):.3g} rad" in out[0] and f"{0.2 * r.n_sections:.3g} rad" in out[0]


def test_summary_has_warnings_key_only_when_warned(tmp_path):
    base = dict(name="demo", config={}, time=np.arange(3.0), series={"q/beta/true": np.zeros(3)})
    write_outputs(ScenarioResult(**base), tmp_path / "a")
    write_outputs(ScenarioResult(**base, warnings=["beta beyond"]), tmp_path / "b")
    assert "warnings" not in json.loads((tmp_path / "a" / "summary.json").read_text())
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["warnings"] == ["beta beyond"]


def test_cli_run_beyond_validity_warns_and_records_it(tmp_path):
    p = subprocess.run([sys.executable, "-m", "scenarios.cli", "hanging-weights", "--robot", "paper-3disc",
                        "--set", "weights_g=[1500]", "--set", "measure_s=0.1", "--quiet", "--out", str(tmp_path)],
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "WARNING: the twin's beta reached" in p.stderr and "WARNING:" in p.stdout
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert len(doc["warnings"]) == 1 and "validity limit 0.2 n = 0.4 rad" in doc["warnings"][0]
