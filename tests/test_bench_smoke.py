"""The benchmarks run and print JSON (smoke: --quick, one repeat; no timing is asserted)."""

import json

import pytest

from scenarios.cli.main import main as cli_main


@pytest.mark.parametrize("target", ["twin", "twin-ratio", "estimators", "dynamics",
                                    pytest.param("recording", marks=pytest.mark.slow),
                                    pytest.param("sweep", marks=pytest.mark.slow),
                                    pytest.param("calibration", marks=pytest.mark.slow)])
def test_bench_quick_prints_json(target, capsys):
    assert cli_main(["bench", target, "--quick", "--repeats", "1"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc


def test_bench_twin_lab_blocks_prints_both_paths(capsys):
    assert cli_main(["bench", "twin", "--quick", "--repeats", "1", "--lab-blocks"]) == 0
    doc = json.loads(capsys.readouterr().out)["lab_blocks"]
    assert set(doc["cpu_s"]) == {"blocks", "per_sample", "per_sample_in_run_steps"} and doc["ramp_s"] == 1.0


def test_bench_rejects_zero_repeats(capsys):
    assert cli_main(["bench", "twin", "--repeats", "0"]) == 2
    assert "--repeats = 0 is out of range" in capsys.readouterr().err


def test_every_bench_target_resolves_to_a_module_with_main():
    """The fast tier imports the slow benchmarks too (a broken import fails here, not at the end)."""
    import importlib

    from scenarios.bench.command import TARGETS

    assert sorted(TARGETS) == ["calibration", "dynamics", "estimators", "main-job", "memory", "recording", "sweep",
                             "twin", "twin-ratio"]
    for module in TARGETS.values():
        assert callable(importlib.import_module(module).main), module


def test_main_job_bench_json_shape(capsys):
    """``ctwin bench main-job --quick``: the job over bare mj_step for exactly the job's steps, the
    stage split with each observer's batch, outputs written; no fresh interpreters under --quick."""
    from scenarios.bench.main_job import QUICK_RAMP_S

    assert cli_main(["bench", "main-job", "--quick", "--repeats", "1"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["benchmark"] == "main-job" and doc["quick"] is True and doc["ramp_s"] == QUICK_RAMP_S
    # the twin's steps: settling plus preroll 1 s + ramp + hold 1 s on the 2 ms grid
    assert doc["steps"] >= round((2.0 + QUICK_RAMP_S) / 0.002)
    assert doc["samples"] == pytest.approx((2.0 + QUICK_RAMP_S) * 120.0, abs=2)
    assert doc["ratio"] == pytest.approx(doc["job_s"]["wall"] / doc["bare_mj_step_s"]["wall"], rel=0.02)
    assert doc["bare_mj_step_s"]["state_finite"] is True
    assert doc["target"] == {"ratio": 4.0, "met": doc["ratio"] <= 4.0}
    stages = doc["stages"]
    # scoring runs inside "estimate", segment by segment (scenarios/experiments/push_stream.py)
    assert {"simulate", "estimate", "analytic simulation", "result build", "report"} <= set(stages)
    assert {"EIFS/constant", "EFOGM/simulated", "SAFE/shape"} <= set(stages["estimate"]["observers"])
    assert sum(s["wall"] for s in stages.values()) <= doc["job_s"]["wall"] + 0.01
    assert doc["write_outputs_s"] > 0.0 and doc["import_s"] is None and doc["start_s"] is None


def test_twin_counts_its_steps():
    """Twin.steps_taken: the steps a twin advanced (time / h), also counted class-wide."""
    from twin import Twin

    twin = Twin.from_robot("paper-7disc")
    before = Twin.steps_all_twins
    twin.step(7)
    twin.run(0.05)
    h = twin.model.opt.timestep
    assert twin.steps_taken == round(twin.time / h) == 7 + round(0.05 / h)
    assert Twin.steps_all_twins - before == twin.steps_taken


def test_importtime_lines_are_summed_per_package():
    from scenarios.bench.main_job import importtime_by_package

    text = ("import time: self [us] | cumulative | imported package\n"
            "import time:      1000 |       1000 |     scipy.linalg\n"
            "import time:      1000 |       2000 |   scipy\n"
            "import time:      3000 |       3000 | numba\n")
    assert importtime_by_package(text) == {"numba": 0.003, "scipy": 0.002}


def test_stage_clock_collects_only_inside_collect():
    import time

    from scenarios.experiments.stage_clock import collect, stage, timed

    with collect() as times:
        for _ in range(2):
            with stage("a"):
                time.sleep(0.01)
        assert timed("c", lambda name, fn: (name, fn), name="x", fn=1) == ("x", 1)   # any keyword passes through
    with stage("b"):
        pass
    assert set(times) == {"a", "c"}
    wall, cpu = times["a"]
    assert wall >= 0.02 and 0.0 <= cpu <= wall
