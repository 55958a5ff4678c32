"""``ctwin model``: JSON content against the analytic model and the paper's numbers; bad input."""

import json

import numpy as np
import pytest

from estimators import AnalyticModel
from models import load_robot
from scenarios.cli.main import main


def _run(capsys, argv):
    rc = main(argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.parametrize("robot, law, n_beyond", [("paper-7disc", "eq46", 0), ("paper-3disc", "eq44", 5)])
def test_model_json(capsys, robot, law, n_beyond):
    rc, out, _ = _run(capsys, ["model", "--robot", robot, "--json"])
    assert rc == 0
    rep = json.loads(out)
    rows = rep["rows"]
    assert [r["mass_kg"] for r in rows] == pytest.approx(np.arange(1, 16) * 0.1)
    assert rep["correction"] == law and rep["validity_limit_beta"] == pytest.approx(0.2 * (rep["n_discs"] - 1))
    # the paper's eq 42/43 DC gains are both ≈ 0.0345 rad/N
    assert rep["identified_gain_rad_per_N"] == pytest.approx(0.0345, rel=2e-3)
    for r in rows:
        assert r["force_N"] == pytest.approx(9.81 * r["mass_kg"])
        assert r["beta_identified"] == pytest.approx(rep["identified_gain_rad_per_N"] * r["force_N"])
        assert r["beyond_validity"] == (max(r["beta_constant_E"], r["beta_corrected_E"]) > rep["validity_limit_beta"])
    assert sum(r["beyond_validity"] for r in rows) == n_beyond
    # the table is the analytic model's static solution (independent re-solve without continuation)
    params = load_robot(robot)
    for r in rows[::7]:
        f = [r["force_N"], 0.0, 0.0]
        assert r["beta_constant_E"] == pytest.approx(AnalyticModel(params).solve_static(f)[0], rel=1e-9)
    assert rows[-1]["beta_corrected_E"] > rows[-1]["beta_constant_E"]  # the corrections soften
    assert rep["fitted_slope_constant_E_rad_per_N"] == pytest.approx(0.0345, rel=0.10)


def test_model_table(capsys):
    rc, out, _ = _run(capsys, ["model", "--robot", "paper-3disc"])
    assert rc == 0
    lines = out.strip().splitlines()
    assert "eq 44" in out and "eq 42" in out
    assert sum(line.endswith("*") for line in lines) == 5


def test_unknown_robot_is_one_line_error(capsys):
    rc, out, err = _run(capsys, ["model", "--robot", "no-such-robot"])
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "no-such-robot" in err


def test_only_the_console_script_freezes_the_startup_objects(monkeypatch):
    import gc

    from scenarios.cli import main as cli
    calls = []
    monkeypatch.setattr(gc, "freeze", lambda: calls.append(1))
    assert cli.main(["list"]) == 0 and calls == []
    assert cli.main(["list"], freeze_startup=True) == 0 and calls == [1]
