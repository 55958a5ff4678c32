"""The CLI error boundary: each anticipated failure class -> one stderr line, its own exit code."""

from __future__ import annotations

import io
import os
import re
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


def _loaded(pid: int, library: str) -> bool:
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
@pytest.mark.parametrize("when", ["numpy loaded", "mujoco loaded", "running"])
def test_sigint_at_start_up_is_one_line_and_130(when):
    """Ctrl-C while ctwin imports its command (numpy, then MuJoCo just mapped) or once it runs:
    no traceback, exit code 130. (The interpreter's own start-up, before any project code
    runs, is Python's.)"""
    p = subprocess.Popen([sys.executable, "-m", "scenarios.cli", "x-push", "--quiet", "--set", "ramp_s=60"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, cwd=ROOT)
    library = {"numpy loaded": "_multiarray_umath", "mujoco loaded": "mujoco", "running": "mujoco"}[when]
    deadline = time.monotonic() + 60
    while not _loaded(p.pid, library) and time.monotonic() < deadline and p.poll() is None:
        time.sleep(0.002)
    if when == "running":
        time.sleep(2.0)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, (out, err)
    assert "Traceback" not in err and re.fullmatch(r"ctwin( x-push)?: interrupted\n", err), err


@pytest.mark.parametrize("pull", [1e4, 1e6])
def test_solve_static_rejects_results_outside_the_physical_domain(pull):
    from estimators import AnalyticModel
    from models import load_robot

    with pytest.raises(NoEquilibrium, match="outside the physical domain"):
        AnalyticModel(load_robot("paper-7disc")).solve_static([pull, 0.0, 0.0])


def _ctwin(*args):
    return subprocess.run([sys.executable, "-m", "scenarios.cli", *args], capture_output=True, text=True,
                          env=ENV, timeout=300, cwd=ROOT)


@pytest.mark.parametrize("args, code, needle", [
    (["hanging-weights", "--robot", "paper-3disc", "--set", "weights_g=[500]", "--set", "settle_max_s=0.1",
      "--set", "settle_tol=1e-12"], 4, "not at rest after 0.1 s"),
    # a slack rope reads 0 N + noise: noise far above the estimators' 0.1 N tolerance stops the push at once
    (["push", "--set", "tension_noise=1", "--set", "ramp_s=0.05", "--set", "hold_s=0.05", "--set", "preroll_s=0"],
     2, "tension_noise = 1 N"),
])
def test_cli_real_failures(args, code, needle):
    p = _ctwin(*args, "--quiet")
    assert p.returncode == code, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in p.stderr


@pytest.mark.parametrize("err, code", [
    (SimulationDiverged(3.5, "e4_ball", "mjWARN_BADQACC"), 3),
    (NoEquilibrium("no static equilibrium found", "total tensions [9 0 0] N"), 5),
    (OSError(28, "No space left on device", "out/q.csv"), 6),
    (RuntimeError("something nobody planned for"), 1),
])
def test_cli_boundary_in_process(monkeypatch, capsys, err, code):
    """A failure raised from inside a scenario run reaches the user as its one line and code."""
    from scenarios.cli.main import main
    from scenarios.experiments import model_report

    def boom(*_a, **_k):
        raise err

    monkeypatch.setattr(model_report, "report", boom)
    assert main(["model"]) == code
    text = capsys.readouterr().err
    assert text.strip().splitlines()[-1 if code != 1 else -2].startswith("ctwin model: ")
    assert ("Traceback" in text) == (code == 1)


def test_interrupt_turned_into_another_exception_is_still_an_interrupt(capsys):
    """numpy's import turns a KeyboardInterrupt into ImportError: still exit code 130."""
    def fn():
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as err:
            raise ImportError("C-extensions failed") from err

    assert guarded("x-push", fn) == 130
    assert capsys.readouterr().err == "ctwin x-push: interrupted\n"


def test_gauge_check_matches_the_estimators_tolerance():
    """Readings down to −0.1 N pass (the observers accept them); lower ones name the config keys."""
    import inspect

    import numpy as np

    from estimators.observers import EIFS
    from scenarios.experiments.push_pipeline import TENSION_TOLERANCE, PushConfig, _check_gauges

    config = PushConfig()
    assert TENSION_TOLERANCE == inspect.signature(EIFS.__init__).parameters["tension_tolerance"].default
    _check_gauges(config, np.array([4.9, -0.1, 0.0]), np.zeros(3), 1.0)
    with pytest.raises(ValueError, match=r"cable 2's gauge reads -0.2 N .*tension_noise = 0.01 N") as info:
        _check_gauges(config, np.array([4.9, -0.2, 0.0]), np.zeros(3), 1.0)
    assert "force_max_N" not in str(info.value)          # pushing less does not tension an unloaded cable
    with pytest.raises(ValueError, match=rf"cable {config.cable} taut: push less \(force_max_N"):
        loaded = np.zeros(3)
        loaded[config.cable - 1] = -0.3
        _check_gauges(config, loaded, np.zeros(3), 1.0)
