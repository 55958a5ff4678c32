"""Scenario plumbing: ScenarioResult, write_outputs (round trip, atomicity), the shared CLI."""

from __future__ import annotations

import csv
import io
import json
import types
from dataclasses import dataclass, field

import numpy as np
import pytest

from scenarios.io import series_files
from scenarios.io.results import Frame, FrameSampler, ScenarioResult, write_outputs
from scenarios.cli.common import Progress, add_common_arguments, run_scenario, script_main


def _result(**kw):
    t = np.linspace(0.0, 1.0, 11)
    base = dict(
        name="demo", config={"a": 1, "v": np.array([1.0, 2.0])}, time=t,
        series={"q/beta/true": np.sin(t) / 3, "q/beta/measured": np.sin(t) / 3 + 1e-17,
                "force/x/true": t**2, "static/beta": [0.1, 0.2, 0.3]},
        group_time={"static": [0.0, 1.0, 2.0]},
        summary={"mae_N": {"EIFS": {"constant": {"x": np.float64(0.19)}}}, "n": np.int64(3)},
        tables={"t": (["w_g", "beta_rad"], [[100, 0.1 / 3], [200, 0.2]])})
    base.update(kw)
    return ScenarioResult(**base)


def _read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def test_write_outputs_round_trip(tmp_path):
    res = _result()
    out = tmp_path / "a" / "b"  # created
    write_outputs(res, out)
    doc = json.loads((out / "summary.json").read_text())
    assert doc["scenario"] == "demo" and doc["config"] == {"a": 1, "v": [1.0, 2.0]}
    assert doc["mae_N"]["EIFS"]["constant"]["x"] == 0.19 and doc["n"] == 3
    assert doc["tables"]["t"]["header"] == ["w_g", "beta_rad"]
    assert doc["files"] == {"series/q": "q.csv", "series/force": "force.csv",
                            "series/static": "static.csv", "series/long": "series.parquet",
                            "table/t": "table_t.csv"}
    header, data = _read_csv(out / "q.csv")
    assert header == ["time_s", "beta_rad.true", "beta_rad.measured"]  # units in the names
    # full precision: bit-exact round trip
    assert np.array_equal(data[:, 0], res.time)
    assert np.array_equal(data[:, 1], res.series["q/beta/true"])
    assert np.array_equal(data[:, 2], res.series["q/beta/measured"])
    header, data = _read_csv(out / "static.csv")
    assert header == ["time_s", "static.beta"] and np.array_equal(data[:, 0], [0.0, 1.0, 2.0])
    header, data = _read_csv(out / "table_t.csv")
    assert data[0, 1] == 0.1 / 3
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temp files left


def test_write_outputs_is_atomic(tmp_path, monkeypatch):
    write_outputs(_result(), tmp_path)
    before = (tmp_path / "summary.json").read_bytes()
    # unserialisable summary: fails before anything is touched
    with pytest.raises(ValueError, match=r"summary\.bad = nan"):
        write_outputs(_result(summary={"bad": float("nan")}), tmp_path)
    assert (tmp_path / "summary.json").read_bytes() == before

    # a crash in the middle of the rename: old file intact, temp file removed
    def failing_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(series_files.os, "replace", failing_replace)
    with pytest.raises(ValueError, match="cannot be written: No space left"):
        write_outputs(_result(summary={"n": 4}), tmp_path)
    monkeypatch.undo()
    assert (tmp_path / "summary.json").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["summary.json", "q.csv", "force.csv", "static.csv", "series.parquet", "table_t.csv"])


def test_write_outputs_bad_dir_and_reserved_keys(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="cannot be created"):
        write_outputs(_result(), tmp_path / "file" / "sub")
    with pytest.raises(ValueError, match="is not a directory"):
        write_outputs(_result(), tmp_path / "file")
    with pytest.raises(ValueError, match="reserved"):
        write_outputs(_result(summary={"config": 1}), tmp_path / "ok")


def test_result_validation():
    with pytest.raises(ValueError, match=r"series\[q/beta/true\] must have shape \(11,\)"):
        _result(series={"q/beta/true": np.zeros(10)})
    with pytest.raises(ValueError, match="series key"):
        _result(series={"bad key": np.zeros(11)})
    with pytest.raises(ValueError, match="every row"):
        _result(tables={"t": (["a", "b"], [[1]])})
    with pytest.raises(ValueError, match="disc_rotations"):
        Frame(time=0, backbone=np.zeros((3, 3)), disc_centers=np.zeros((2, 3)),
              disc_rotations=np.zeros((3, 3, 3)), cables=[], tip_position=np.zeros(3),
              tip_rotation=np.eye(3))


def test_frame_sampler():
    s = FrameSampler(0.1)
    kept = [t for t in np.arange(0.0, 1.0001, 0.01) if s.due(t)]
    assert len(kept) == 11 and np.allclose(np.diff(kept), 0.1)
    # samples at 120 Hz, slots of 0.02 s: one frame per slot, no drift (50 per second)
    s = FrameSampler(0.02)
    kept = [t for t in np.arange(0, 241) / 120 if s.due(t)]
    assert len(kept) == 101 and np.all(np.diff(kept) > 0.0)
    assert np.all(np.floor(np.array(kept) / 0.02 + 1e-9) == np.arange(101))


def test_progress_throttled_and_quiet():
    buf = io.StringIO()
    p = Progress("x", interval=0.0, stream=buf)
    p(0.5, "half")
    assert "50.0 % half" in buf.getvalue()
    buf2 = io.StringIO()
    q = Progress("x", quiet=True, interval=0.0, stream=buf2)
    q(0.5, "half")
    q.write("done")
    assert buf2.getvalue() == ""
    buf3 = io.StringIO()
    r = Progress("x", interval=3600.0, stream=buf3)
    r(0.1)
    assert buf3.getvalue() == ""


# ---- a minimal scenario module: free oscillation with its closed-form answer ----------
@dataclass(frozen=True)
class _OscConfig:
    omega: float = field(default=2.0, metadata={"gt": 0.0, "unit": "rad/s"})
    duration: float = field(default=1.0, metadata={"range": (0.01, 100.0), "unit": "s"})


def _fake_module():
    mod = types.ModuleType("fake_scenario", "Fake scenario: x(t) = cos(w t).")
    mod.CONFIG = _OscConfig
    mod.DEFAULT_ROBOTS = ("paper-3disc",)

    def run(config, *, robot, seed, progress=None):
        from scenarios.io.recording import stream_frame, synthetic_result

        res = synthetic_result(n=50, n_frames=3, seed=seed)
        t = np.linspace(0, config.duration, 50)
        res.time = t
        res.series = {**res.series, "osc/x/true": np.cos(config.omega * t)}
        res.name, res.config = "fake", {"omega": config.omega, "robot": robot.name}
        for frame in res.frames:  # live 3D, as a run loop does
            stream_frame(frame)
        progress(1.0, "done")
        return res

    mod.run = run
    mod.format_table = lambda r: f"TABLE {r.config['robot']} omega={r.config['omega']}"
    mod.add_arguments = lambda p: add_common_arguments(p, config_cls=_OscConfig,
                                                       default_robots=mod.DEFAULT_ROBOTS)
    mod.main = lambda args: run_scenario(mod, args)
    return mod


def test_cli_end_to_end(tmp_path, capsys):
    mod = _fake_module()
    rrd = tmp_path / "run.rrd"
    code = script_main(mod, ["--out", str(tmp_path / "o"), "--rrd", str(rrd), "--set", "omega=3",
                             "--robot", "paper-3disc", "paper-7disc"])
    assert code == 0
    out = capsys.readouterr()
    assert "TABLE paper-3disc omega=3.0" in out.out and "TABLE paper-7disc omega=3.0" in out.out
    assert "run " in out.err and "rerun logging" in out.err
    for robot in ("paper-3disc", "paper-7disc"):
        header, data = _read_csv(tmp_path / "o" / robot / "osc.csv")
        assert np.allclose(data[:, 1], np.cos(3.0 * data[:, 0]), rtol=0, atol=1e-15)
        from rerun.chunk import RrdReader

        chunks = [c for c in RrdReader(tmp_path / f"run-{robot}.rrd").stream() if not c.is_static]
        assert sum(c.num_rows for c in chunks if c.entity_path == "/osc/x") == 50
        assert sum(c.num_rows for c in chunks if c.entity_path == "/world/backbone") == 3  # streamed once


def test_cli_bad_input_one_line(tmp_path, capsys):
    mod = _fake_module()
    assert script_main(mod, ["--set", "omega=-1", "--quiet", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'omega'" in err and "Traceback" not in err
    assert script_main(mod, ["--set", "nope=1", "--quiet"]) == 2
    assert "unknown config key" in capsys.readouterr().err
    assert script_main(mod, ["--robot", "paper-9disc", "--quiet"]) == 2
    assert "robot" in capsys.readouterr().err
    assert script_main(mod, ["--rrd", str(tmp_path / "no" / "r.rrd"), "--quiet"]) == 2
    assert "--rrd" in capsys.readouterr().err
    # bad input is rejected before anything is run or written
    assert list(tmp_path.iterdir()) == []


def test_help_lists_config_keys(capsys):
    with pytest.raises(SystemExit):
        script_main(_fake_module(), ["--help"])
    text = capsys.readouterr().out
    assert "omega (number, default 2.0 rad/s, > 0.0)" in text and "--rrd PATH" in text


# every scenario command with a config key its --help must list
_SCENARIO_HELP = {"x-push": "ramp_s", "push": "direction", "hanging-weights": "weights_g",
                  "step-response": "duration_s", "error-budget": "sources", "model": "--modulus",
                  "sweep": "--param", "bench": "--quick", "niti-fit": "--material",
                  "monte-carlo": "robots"}


@pytest.mark.slow
@pytest.mark.parametrize("command, key", sorted(_SCENARIO_HELP.items()))
def test_help_is_one_parser(command, key):
    """`python -m scenarios.<package>.X --help` is byte-identical to `ctwin X --help`."""
    import subprocess
    import sys

    from scenarios.cli.registry import COMMANDS

    module = COMMANDS[command][0]
    a = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True, text=True,
                       check=True).stdout
    b = subprocess.run([sys.executable, "-m", "scenarios.cli", command, "--help"], capture_output=True,
                       text=True, check=True).stdout
    assert a == b and key in a


def test_every_experiment_declares_its_registered_command():
    """Each experiment module names its command; the leaf registry points back at the module."""
    import importlib
    import pkgutil

    import scenarios.experiments as pkg
    from scenarios.cli.common import command_name
    from scenarios.cli.registry import COMMANDS

    declared = {}
    for info in pkgutil.iter_modules(pkg.__path__):
        module = importlib.import_module(f"{pkg.__name__}.{info.name}")
        if hasattr(module, "COMMAND"):
            declared[module.COMMAND] = module.__name__
            assert command_name(module) == module.COMMAND
    assert set(declared) == {"x-push", "push", "error-budget", "hanging-weights", "step-response", "model",
                             "calibrate", "estimate", "niti-fit", "monte-carlo"}
    for command, module in declared.items():
        assert COMMANDS[command][0] == module
