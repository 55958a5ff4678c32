"""The CLI error boundary: each anticipated failure class -> one stderr line, its own exit code."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from estimators.errors import NoEquilibrium
from scenarios.cli.errors import EXIT_CODES, EXIT_TABLE, classify, guarded, report
from twin.errors import SettleTimeout, SimulationDiverged

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _raiser(err):
    def fn():
        raise err
    return fn


@pytest.mark.parametrize("err, kind, needle", [
    (ValueError("ramp_s = -1 is out of range"), "input", "ramp_s = -1"),
    (SimulationDiverged(1.25, "e3_ball", "mjWARN_BADQACC"), "diverged", "t = 1.250000 s"),
    (SettleTimeout(20.02, 20.0, 0.14), "settle", "not at rest after 20 s"),
    (NoEquilibrium("no static equilibrium found", "total tensions [1e6 0 0] N"), "equilibrium", "1e6"),
    (PermissionError(13, "Permission denied", "/root/x.rrd"), "output", "cannot write '/root/x.rrd'"),
    (ConnectionRefusedError("viewer at 127.0.0.1:9 refused"), "output", "127.0.0.1:9"),
    (KeyboardInterrupt(), "interrupted", "interrupted"),
])
def test_each_class_is_one_line_and_its_code(err, kind, needle, capsys):
    assert classify(err) == kind
    code = guarded("x-push", _raiser(err))
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == EXIT_CODES[kind] and len(lines) == 1
    assert lines[0].startswith("ctwin x-push: ") and needle in lines[0]


def test_codes_are_distinct_and_documented():
    codes = list(EXIT_CODES.values())
    assert len(set(codes)) == len(codes)
    readme = (ROOT / "README.md").read_text()
    for code in codes:
        assert f"\n  {code} " in EXIT_TABLE and f"| {code} |" in readme


def test_unexpected_error_traceback_and_hint():
    buf = io.StringIO()
    try:
        raise ZeroDivisionError("boom")
    except ZeroDivisionError as err:
        code = report("sweep", err, stream=buf)
    text = buf.getvalue()
    assert code == 1 and "Traceback" in text and "ZeroDivisionError: boom" in text
    assert "please report it" in text.splitlines()[-1]


def test_debug_shows_traceback_of_anticipated_failure():
    buf = io.StringIO()
    try:
        raise ValueError("bad")
    except ValueError as err:
        code = report("model", err, debug=True, stream=buf)
    assert code == 2 and "Traceback" in buf.getvalue()
    assert buf.getvalue().strip().splitlines()[-1] == "ctwin model: error: bad"


def test_divergence_names_time_and_joint():
    err = SimulationDiverged(0.5, "e2_axial", "mjWARN_BADQACC")
    assert "0.500000 s" in str(err) and "'e2_axial'" in str(err)


@pytest.mark.parametrize("args, code", [
    (["x-push", "--set", "ramp_s=-1"], 2),
    (["model", "--robot", "nope"], 2),
])
def test_cli_input_errors_exit_2_without_traceback(args, code):
    p = subprocess.run([sys.executable, "-m", "scenarios.cli", *args], capture_output=True, text=True,
                       env=ENV, timeout=120)
    assert p.returncode == code, p.stderr
    assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("delay", [0.3, 1.0, 2.5])
def test_sigint_at_start_up_is_one_line_and_130(delay):
    """Ctrl-C while ctwin imports its command (or just after): no traceback, exit code 130."""
    p = subprocess.Popen([sys.executable, "-m", "scenarios.cli", "x-push", "--quiet", "--set", "ramp_s=5"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, cwd=ROOT)
    time.sleep(delay)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert "Traceback" not in err and err.strip().splitlines() == ["ctwin x-push: interrupted"]


@pytest.mark.parametrize("pull", [1e4, 1e6])
def test_solve_static_rejects_results_outside_the_physical_domain(pull):
    from estimators import AnalyticModel
    from models import load_robot

    with pytest.raises(NoEquilibrium, match="outside the physical domain"):
        AnalyticModel(load_robot("paper-7disc")).solve_static([pull, 0.0, 0.0])
