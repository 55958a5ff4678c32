"""``ctwin plot``: every figure is drawn from a small run's written outputs."""

import sys

import pytest

from models import load_robot
from scenarios.cli.main import main as ctwin
from scenarios.experiments import push_pipeline
from scenarios.io.results import write_outputs

pytest.importorskip("matplotlib")

from scenarios.io.plots import plot_run  # noqa: E402


def check_figures(run_dir, stem):
    """The PNG and SVG of ``stem`` exist and are real images."""
    png, svg = run_dir / f"{stem}.png", run_dir / f"{stem}.svg"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert "<svg" in svg.read_text(encoding="utf-8")[:2000]


@pytest.fixture
def push_dir(tmp_path, short_push, robot7):
    config, run, law, estimates, scores = short_push
    result = push_pipeline.to_result(config, robot=robot7, seed=0, name="x-push", run=run, law=law,
                                     estimates=estimates, scores=scores, q_model=None)
    write_outputs(result, tmp_path / "run")
    return tmp_path / "run"


def test_fig4_6_from_a_push_run(push_dir, capsys):
    assert ctwin(["plot", str(push_dir)]) == 0
    assert "fig4-6_force.png" in capsys.readouterr().out
    check_figures(push_dir, "fig4-6_force")


def test_fig4_6_from_a_log_without_reference(tmp_path, short_push):
    log = short_push[1].log
    from estimators import MeasurementLog, save_log

    plain = MeasurementLog(time=log.time, tip_position=log.tip_position, tip_rotation=log.tip_rotation,
                           tensions=log.tensions)
    save_log(plain, tmp_path / "lab.csv")
    assert ctwin(["estimate", str(tmp_path / "lab.csv"), "--out", str(tmp_path / "est"), "--quiet"]) == 0
    paths = plot_run(tmp_path / "est", tmp_path / "figs")
    assert sorted(p.name for p in paths) == ["fig4-6_force.png", "fig4-6_force.svg"]
    check_figures(tmp_path / "figs", "fig4-6_force")


def test_fig2_from_a_hanging_weights_run(tmp_path):
    assert ctwin(["hanging-weights", "--robot", "paper-7disc", "--set", "weights_g=[200, 600]",
                  "--set", "measure_s=0.05", "--out", str(tmp_path / "hw"), "--quiet"]) == 0
    plot_run(tmp_path / "hw")
    check_figures(tmp_path / "hw", "fig2_beta_vs_weight")


def test_error_budget_bars(tmp_path):
    from scenarios.experiments import error_budget
    from scenarios.io.config import load_config

    config = load_config(error_budget.CONFIG, None, {"sources": ["axial_compression", "gauge_noise"],
                                                     "seeds": 1, "ramp_s": 0.3, "hold_s": 0.1, "workers": 1})
    write_outputs(error_budget.run(config, robot=load_robot("paper-7disc"), seed=0), tmp_path / "eb")
    plot_run(tmp_path / "eb")
    check_figures(tmp_path / "eb", "error_budget")


@pytest.mark.slow
def test_step_response_figure(tmp_path):
    assert ctwin(["step-response", "--robot", "paper-7disc", "--set", "duration_s=1.5",
                  "--set", "model_duration_s=0.5", "--out", str(tmp_path / "sr"), "--quiet"]) == 0
    plot_run(tmp_path / "sr")
    check_figures(tmp_path / "sr", "step_response")


def test_clear_errors(tmp_path, push_dir, monkeypatch, capsys):
    assert ctwin(["plot", str(tmp_path / "nothing")]) == 2
    assert "holds no run" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "matplotlib", None)   # as if the [plot] extra were missing
    with pytest.raises(ValueError, match=r"continuum-twin\[plot\]"):
        plot_run(push_dir)
