"""``ctwin sweep`` machinery on a tiny fake scenario defined here (this module *is* the
scenario: CONFIG / DEFAULT_ROBOTS / run): grid and random expansion, validation before
running, serial == parallel, failure and crash isolation, resume, atomic point files."""

from __future__ import annotations

import json
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from models import load_robot
from scenarios.sweeps import sweep_exec
from scenarios.io.results import ScenarioResult
from scenarios.sweeps.sweep import POINTS_DIR, read_point, run_sweep
from scenarios.sweeps.sweep_points import parse_param, plan_sweep, split_top_level

# ---------------------------------------------------------------- the fake scenario


@dataclass(frozen=True)
class Inner:
    b: float = field(default=0.5, metadata={"range": (0.0, 1.0)})


@dataclass(frozen=True)
class FakeConfig:
    a: float = field(default=1.0, metadata={"range": (0.0, 10.0), "unit": "N"})
    n: int = field(default=3, metadata={"range": (1, 5)})
    w: tuple[float, ...] = field(default=(1.0,), metadata={"range": (0.0, 100.0)})
    inner: Inner = field(default_factory=Inner)
    fail_at: float = field(default=-1.0, metadata={"help": "run raises when a == fail_at ..."})
    fail_flag: str = field(default="", metadata={"help": "... and this file exists (or is '')"})
    crash_at: float = field(default=-1.0, metadata={"help": "the process exits when a == crash_at"})
    sleep_s: float = field(default=0.0, metadata={"range": (0.0, 5.0), "unit": "s"})
    log_dir: str = field(default="", metadata={"help": "one file per run() call here"})


CONFIG = FakeConfig
DEFAULT_ROBOTS = ("paper-3disc",)


def expected_x(a: float, w, b: float, n: int, seed: int, length: float) -> float:
    """The fake scenario's metric, written independently of ``run``."""
    return a * length + sum(w) * b + float(np.mean(np.random.default_rng(seed).normal(size=n)))


def run(config: FakeConfig, *, robot, seed: int = 0, progress=None) -> ScenarioResult:
    if config.log_dir:
        fd, _ = tempfile.mkstemp(dir=config.log_dir, suffix=".run")
        os.close(fd)
    if config.a == config.crash_at:
        os._exit(3)
    if config.a == config.fail_at and (not config.fail_flag or Path(config.fail_flag).exists()):
        raise RuntimeError(f"fake failure at a={config.a}")
    if config.sleep_s:
        import time
        time.sleep(config.sleep_s)
    noise = np.random.default_rng(seed).normal(size=config.n)
    x = config.a * robot.length + sum(config.w) * config.inner.b + noise.mean()
    summary = {"mae_N": {"EIFS": {"constant": {"x": np.float64(x)}}}, "noise": noise,
               "n_discs": robot.n_discs, "label": f"a={config.a}",
               "threads": os.environ.get("OPENBLAS_NUM_THREADS", "unset")}
    ray = sys.modules.get("ray")  # inside a Ray worker: the cluster's CPU count
    if ray is not None and ray.is_initialized():
        summary["ray_cpus"] = float(ray.cluster_resources().get("CPU", 0.0))
    return ScenarioResult(name="fake", config={}, time=np.zeros(1), summary=summary)


def n_runs(log_dir) -> int:
    return len(list(Path(log_dir).glob("*.run")))


# ---------------------------------------------------------------- planning


def test_parse_param_values_and_ranges():
    assert split_top_level("[1, 2],[3],'a,b'") == ["[1, 2]", "[3]", "'a,b'"]
    assert parse_param("w=[1.0,2.0],[3.0]").values == ([1.0, 2.0], [3.0])
    assert parse_param("material=linear,eq44").values == ("linear", "eq44")
    ax = parse_param("a=0.5:2")
    assert ax.bounds == (0.5, 2) and ax.values == ()
    for bad in ("a", "=1", "a=", "a=2:1", "a=1,,2"):
        with pytest.raises(ValueError, match="--param"):
            parse_param(bad)


def test_grid_is_the_cartesian_product_in_order():
    module, points = plan_sweep(__name__, params=["a=1,2,3", "inner.b=0.25,0.75"], seeds=2)
    assert module.CONFIG is FakeConfig
    combos = [(p.params["a"], p.params["inner.b"], p.seed) for p in points]
    assert combos == [(a, b, s) for a in (1.0, 2.0, 3.0) for b in (0.25, 0.75) for s in (0, 1)]
    assert all(isinstance(p.params["a"], float) for p in points)  # resolved (coerced) values
    assert [p.index for p in points] == list(range(12))
    assert len({p.id for p in points}) == 12
    assert all(p.robot == "paper-3disc" and p.config["n"] == 3 for p in points)
    # ids depend on the point, not on its spelling or position
    _, again = plan_sweep(__name__, params=["inner.b=0.75", "a=3.0"], seeds=2)
    assert {p.id for p in again} <= {p.id for p in points}
    assert again[0].id == next(p.id for p in points if p.params == {"a": 3.0, "inner.b": 0.75, "seed": 0})
    # robot axis; a duplicate value collapses to one point
    _, pts = plan_sweep(__name__, params=["a=1,1.0", "robot=paper-3disc,paper-7disc"])
    assert [(p.params["a"], p.robot) for p in pts] == [(1.0, "paper-3disc"), (1.0, "paper-7disc")]
    assert pts[1].robot_params == vars(load_robot("paper-7disc"))
    # the base config (--set) is in every point and in the id
    _, base = plan_sweep(__name__, params=["a=1"], overrides={"n": 5, "w": [2.0, 3.0]})
    assert base[0].config["n"] == 5 and base[0].config["w"] == [2.0, 3.0]
    assert base[0].id != pts[0].id


def test_random_sampling_is_uniform_inclusive_and_seeded():
    kw = dict(params=["a=2:4", "n=1:5", "seed=0,1"], random=300)
    _, p1 = plan_sweep(__name__, sample_seed=7, **kw)
    _, p2 = plan_sweep(__name__, sample_seed=7, **kw)
    _, p3 = plan_sweep(__name__, sample_seed=8, **kw)
    assert [p.id for p in p1] == [p.id for p in p2]
    assert [p.params for p in p1] != [p.params for p in p3]
    a = np.array([p.params["a"] for p in p1 if p.seed == 0])
    n = np.array([p.params["n"] for p in p1 if p.seed == 0])
    assert a.size <= 300 and np.all((a >= 2) & (a < 4)) and isinstance(p1[0].params["n"], int)
    assert set(n) == {1, 2, 3, 4, 5}  # both ends included
    # uniform: mean 3, sd 2/sqrt(12)/sqrt(N) ~ 0.033 -> a 5-sigma band
    assert abs(a.mean() - 3.0) < 5 * (2 / 12**0.5) / a.size**0.5
    # the list axis (seed) is crossed with the draws
    assert {p.seed for p in p1} == {0, 1}


@pytest.mark.parametrize("kw, match", [
    (dict(params=["zzz=1,2"]), "'zzz'.*unknown config key"),
    (dict(params=["a=1,20"]), r"point \(a=20\).*'a' = 20.*out of range \[0.0, 10.0\]"),
    (dict(params=["inner.b=2"]), r"'inner.b' = 2"),
    (dict(params=["w=[1.0],[-1.0]"]), r"'w\[0\]' = -1.0"),
    (dict(params=["a=1:2"]), "needs --random"),
    (dict(params=["a=1,2"], random=3), "needs at least one"),
    (dict(params=["robot=paper-3disc,nope"]), "robot = 'nope' is not a preset"),
    (dict(params=["seed=1,-1"]), "seed = -1"),
    (dict(params=["seed=1"], seeds=2), "both --seeds"),
    (dict(params=["a=1"], overrides={"a": 2}), "both --set and --param"),
    (dict(params=["a=1", "a=2"]), "more than once"),
    (dict(params=["label=1:2"], random=2), "unknown config key"),
    (dict(params=["fail_flag=1:2"], random=2), "needs a number key"),
])
def test_validation_errors_name_the_key(kw, match):
    with pytest.raises(ValueError, match=match):
        plan_sweep(__name__, **kw)


def test_unknown_scenario_and_protocol():
    with pytest.raises(ValueError, match="neither a ctwin command"):
        plan_sweep("no-such-scenario")
    with pytest.raises(ValueError, match="lacks"):
        plan_sweep("module:scenarios.io.results")
    with pytest.raises(ValueError, match="no module 'no_such_module_x'"):
        plan_sweep("module:no_such_module_x")


# ---------------------------------------------------------------- running


def _plan(tmp_path, params, **over):
    log = tmp_path / "log"
    log.mkdir(exist_ok=True)
    return plan_sweep(__name__, params=params, overrides={"log_dir": str(log), **over})


def _metrics(report):
    return {r["id"]: r["metrics"] for r in report.records}


@pytest.mark.slow
def test_parallel_equals_serial_and_the_formula(tmp_path):
    module, points = _plan(tmp_path, ["a=1,2,3", "seed=0,1"], fail_at=2.0)
    serial = run_sweep(module, points, tmp_path / "serial", executor="serial")
    local = run_sweep(module, points, tmp_path / "local", workers=2)
    assert n_runs(tmp_path / "log") == 12
    assert serial.n_failed == local.n_failed == 2
    strip = lambda m: {k: {q: v for q, v in d.items() if q != "threads"} for k, d in m.items()}  # noqa: E731
    assert strip(_metrics(serial)) == strip(_metrics(local))  # bit-identical, any order of completion
    length = load_robot("paper-3disc").length
    for r in local.records:
        assert r["wall_s"] >= 0 and r["params"] == {"a": r["config"]["a"], "seed": r["seed"]}
        if r["status"] == "ok":
            assert r["metrics"]["mae_N.EIFS.constant.x"] == expected_x(
                r["config"]["a"], [1.0], 0.5, 3, r["seed"], length)
            assert r["metrics"]["noise.2"] == np.random.default_rng(r["seed"]).normal(size=3)[2]
            assert r["metrics"]["threads"] == "1"  # workers are single-threaded
    # aggregate: one row per point, in sweep order, same content whatever the executor
    docs = [json.loads((tmp_path / d / "sweep.json").read_text()) for d in ("serial", "local")]
    for doc in docs:
        for row in doc["points"]:
            row.pop("wall_s")
            row["metrics"].pop("threads", None)
    assert docs[0] == docs[1]
    assert [row["id"] for row in docs[0]["points"]] == [p.id for p in points]
    header = (tmp_path / "local" / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header[:5] == ["id", "status", "robot", "seed", "a"]
    assert "mae_N.EIFS.constant.x" in header and header[-2:] == ["error_type", "error_message"]


@pytest.mark.slow
def test_a_failed_point_keeps_its_parameters_and_loses_nothing(tmp_path):
    module, points = _plan(tmp_path, ["a=1,2,3"], fail_at=2.0)
    rep = run_sweep(module, points, tmp_path / "out", workers=2)
    status = {r["params"]["a"]: r["status"] for r in rep.records}
    assert status == {1.0: "ok", 2.0: "failed", 3.0: "ok"}
    bad = rep.records[1]
    assert bad["error"]["type"] == "RuntimeError" and bad["error"]["message"] == "fake failure at a=2.0"
    assert "fake failure" in bad["error"]["traceback"] and bad["metrics"] == {}
    assert read_point(tmp_path / "out", bad["id"])["params"] == {"a": 2.0}
    rows = (tmp_path / "out" / "sweep.csv").read_text().splitlines()
    assert rows[2].endswith(",RuntimeError,fake failure at a=2.0") and len(rows) == 4


@pytest.mark.slow
def test_a_crashing_worker_fails_only_its_point(tmp_path):
    module, points = _plan(tmp_path, ["a=1,2,3,4"], crash_at=2.0)
    rep = run_sweep(module, points, tmp_path / "out", workers=2)
    status = {r["params"]["a"]: r["status"] for r in rep.records}
    assert status == {1.0: "ok", 2.0: "failed", 3.0: "ok", 4.0: "ok"}
    assert "worker process died" in rep.records[1]["error"]["message"]


@pytest.mark.slow
def test_resume_skips_finished_points_and_retries_failed(tmp_path):
    flag = tmp_path / "flag"
    flag.touch()
    module, points = _plan(tmp_path, ["a=1,2,3,4"], fail_at=3.0, fail_flag=str(flag))
    out = tmp_path / "out"
    first = run_sweep(module, points, out, workers=2)
    assert (first.n_run, first.n_failed, n_runs(tmp_path / "log")) == (4, 1, 4)
    with pytest.raises(ValueError, match="--resume"):
        run_sweep(module, points, out, workers=2)
    flag.unlink()  # the cause of the failure is gone
    second = run_sweep(module, points, out, workers=2, resume=True)
    assert (second.n_run, second.n_reused, second.n_failed) == (1, 3, 0)
    assert n_runs(tmp_path / "log") == 5  # only the failed point ran again
    assert [r["id"] for r in second.records] == [p.id for p in points]
    for old, new in zip(first.records, second.records):
        if old["status"] == "ok":
            assert new == old  # re-used verbatim
    third = run_sweep(module, points, out, workers=2, resume=True)
    assert (third.n_run, third.n_reused, n_runs(tmp_path / "log")) == (0, 4, 5)
    # a damaged point file is recomputed, not trusted
    victim = out / POINTS_DIR / f"{points[0].id}.json"
    victim.write_text(victim.read_text()[:40])
    fourth = run_sweep(module, points, out, workers=1, resume=True)
    assert (fourth.n_run, n_runs(tmp_path / "log")) == (1, 6)
    assert json.loads(victim.read_text()) == first.records[0] | {"wall_s": fourth.records[0]["wall_s"]}


def test_point_files_are_written_atomically(tmp_path, monkeypatch):
    module, points = _plan(tmp_path, ["a=1,2"], fail_at=2.0)
    out = tmp_path / "out"
    run_sweep(module, points, out, executor="serial")
    pdir = out / POINTS_DIR
    assert sorted(p.name for p in pdir.iterdir()) == sorted(f"{p.id}.json" for p in points)
    before = (pdir / f"{points[1].id}.json").read_text()
    assert json.loads(before)["status"] == "failed"

    def broken_replace(src, dst):  # the disk fails between writing and renaming
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(ValueError, match="cannot be written: No space left"):
        run_sweep(module, points, out, executor="serial", resume=True)
    monkeypatch.undo()
    assert (pdir / f"{points[1].id}.json").read_text() == before  # old record intact
    assert sorted(p.name for p in pdir.iterdir()) == sorted(f"{p.id}.json" for p in points)  # no temp files


def test_run_sweep_argument_checks(tmp_path):
    module, points = _plan(tmp_path, ["a=1"])
    for kw, match in ((dict(workers=0), "--workers = 0"), (dict(executor="mpi"), "--executor"),
                      (dict(workers=True), "--workers")):
        with pytest.raises(ValueError, match=match):
            run_sweep(module, points, tmp_path / "x", **kw)
    assert n_runs(tmp_path / "log") == 0


def test_flatten_metrics():
    flat = sweep_exec.flatten_metrics({"m": {"E": {"c": {"x": 1.5}}}, "v": [1, {"k": None}], "s": "t"})
    assert flat == {"m.E.c.x": 1.5, "v.0": 1, "v.1.k": None, "s": "t"}


def test_ray_missing_gives_a_clean_error(tmp_path, monkeypatch):
    module, points = _plan(tmp_path, ["a=1"])
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    with pytest.raises(ValueError, match=r"needs the 'ray' package: pip install 'continuum-twin\[ray\]'"):
        run_sweep(module, points, tmp_path / "out", executor="ray")
    assert n_runs(tmp_path / "log") == 0
