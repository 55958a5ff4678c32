"""``ctwin sweep`` through the command line: validation before anything runs, exit codes,
interrupt (Ctrl-C / kill) + --resume, and a real scenario (hanging-weights) end to end."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scenarios.cli.main import main
from scenarios.sweeps.sweep import POINTS_DIR

FAKE = "module:test_sweep"  # the fake scenario module (tests/test_sweep.py), asked for explicitly
ROOT = Path(__file__).resolve().parents[1]


def _runs(log) -> int:
    return len(list(Path(log).glob("*.run")))


def _cli(capsys, argv):
    rc = main(["sweep", *argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.parametrize("extra, match", [
    (["--param", "a=1,2,20"], "'a' = 20"),
    (["--param", "nope=1"], "'nope': unknown config key"),
    (["--param", "a=1", "--robot", "paper-9disc"], "'paper-9disc' is not a preset"),
    (["--random", "2", "--param", "a=1,2"], "needs at least one --param KEY=LO:HI"),
    (["--param", "a=1", "--workers", "0"], "--workers = 0"),
    (["--param", "a=1", "--ray-address", "x:1"], "--ray-address needs --executor ray"),
])
def test_bad_points_fail_before_anything_runs(tmp_path, capsys, extra, match):
    log = tmp_path / "log"
    log.mkdir()
    out = tmp_path / "out"
    rc, stdout, err = _cli(capsys, [FAKE, "--set", f"log_dir={str(log)!r}", "--out", str(out), *extra])
    assert rc == 2 and stdout == ""
    assert err.startswith("ctwin sweep: error: ") and err.count("\n") == 1 and match in err
    assert _runs(log) == 0 and not any(out.glob("points/*"))


def test_failed_point_sets_the_exit_code(tmp_path, capsys):
    rc, stdout, err = _cli(capsys, [FAKE, "--set", "fail_at=2.0", "--param", "a=1,2,3", "--seeds", "2",
                                    "--workers", "2", "--out", str(tmp_path), "--quiet"])
    assert rc == 7 and "sweep: 2 of 6 points failed" in err
    assert "6 points, 6 run, 0 re-used, 2 failed" in stdout and "fake failure at a=2.0" in stdout
    with open(tmp_path / "sweep.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["a"], r["seed"], r["status"]) for r in rows] == [
        (a, s, "failed" if a == "2.0" else "ok") for a in ("1.0", "2.0", "3.0") for s in ("0", "1")]
    assert {r["error_message"] for r in rows if r["status"] == "failed"} == {"fake failure at a=2.0"}
    doc = json.loads((tmp_path / "sweep.json").read_text())
    assert (doc["n_points"], doc["n_ok"], doc["n_failed"], doc["params"]) == (6, 4, 2, ["a", "seed"])


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "kill"])
def test_interrupted_sweep_resumes_without_recomputing(tmp_path, sig):
    log, out = tmp_path / "log", tmp_path / "out"
    log.mkdir()
    argv = [sys.executable, "-m", "scenarios.sweeps.sweep", FAKE, "--set", f"log_dir={str(log)!r}",
            "--set", "sleep_s=0.4", "--param", "a=1,2,3,4,5,6,7,8", "--workers", "2",
            "--out", str(out), "--quiet"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "tests")])}
    proc = subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 30
    while len(list((out / POINTS_DIR).glob("*.json"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err.decode()
    assert "run again with --resume" in err.decode()
    files = list((out / POINTS_DIR).iterdir())
    done = len(files)
    assert 2 <= done < 8 and all(json.loads(f.read_text())["status"] == "ok" for f in files)
    time.sleep(0.5)  # no terminated worker keeps running points
    started = _runs(log)
    assert started <= done + 3  # at most workers + 1 points in flight were cut short
    res = subprocess.run([*argv, "--resume"], cwd=ROOT, env=env, capture_output=True, timeout=60)
    assert res.returncode == 0, res.stderr.decode()
    assert f"8 points, {8 - done} run, {done} re-used, 0 failed" in res.stdout.decode()
    assert _runs(log) - started == 8 - done  # finished points were not recomputed
    assert len(list((out / POINTS_DIR).iterdir())) == 8


@pytest.mark.slow
def test_real_scenario_end_to_end(tmp_path, capsys):
    from models import load_robot
    from scenarios.experiments import hanging_weights
    from scenarios.io.config import load_config
    from scenarios.io.results import to_jsonable
    from scenarios.sweeps.sweep_exec import flatten_metrics

    sets = ["--set", "weights_g=[100.0]", "--set", "measure_s=0.05"]
    rc, stdout, _ = _cli(capsys, ["hanging-weights", "--robot", "paper-3disc", *sets,
                                  "--param", "seed=0,1", "--workers", "2", "--out", str(tmp_path)])
    assert rc == 0 and "2 points, 2 run" in stdout
    doc = json.loads((tmp_path / "sweep.json").read_text())
    assert [(p["robot"], p["seed"], p["status"]) for p in doc["points"]] == [
        ("paper-3disc", 0, "ok"), ("paper-3disc", 1, "ok")]
    # the sweep's numbers are the scenario's own, run here in this process
    config = load_config(hanging_weights.CONFIG, None, {"weights_g": [100.0], "measure_s": 0.05})
    robot = load_robot("paper-3disc")
    for p in doc["points"]:
        direct = hanging_weights.run(config, robot=robot, seed=p["seed"]).summary
        assert p["metrics"] == flatten_metrics(to_jsonable(direct))
    m0, m1 = (p["metrics"] for p in doc["points"])
    # the seed moves the mocap noise only: true beta is seed-independent, measured is not
    assert m0["slope_rad_per_N.twin_true"] == m1["slope_rad_per_N.twin_true"]
    assert m0["slope_rad_per_N.twin_measured"] != m1["slope_rad_per_N.twin_measured"]
    # and the twin agrees with the analytic model within a few percent at 100 g (eq 13-15)
    assert m0["slope_rad_per_N.twin_true"] == pytest.approx(m0["slope_rad_per_N.model_constant"], rel=0.05)
