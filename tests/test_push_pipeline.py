"""The push experiment's typed stages: simulate → estimate → score → to_result."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from estimators import MeasurementLog
from estimators.lc_modes import USES_KNOWN_PUSH
from scenarios.cli.main import main as cli_main
from scenarios.experiments import error_budget, push_pipeline
from scenarios.experiments.pipeline import ForceScore, ObserverKey, estimate
from scenarios.io import names


def _lab_only(log: MeasurementLog) -> MeasurementLog:
    """The same raw sensor log as a lab without any reference sensor records it."""
    return MeasurementLog(time=log.time, tip_position=log.tip_position, tip_rotation=log.tip_rotation,
                          tensions=log.tensions)


def test_simulate_gives_a_log_with_truth_and_the_push_profile(short_push):
    config, run, *_ = short_push
    assert run.log.has_truth and len(run.log) == len(run.t)
    assert 0.0 <= run.t[0] < 1.0 / config.mocap_rate     # the first mocap sample after settling
    # after sample k the twin holds the push of the next interval's midpoint, profile(t_k + ½/rate)
    expected = push_pipeline.push_profile(config, run.t[:-1] + 0.5 / config.mocap_rate)
    assert np.linalg.norm(run.log.true_wrench[1:, :3], axis=1) == pytest.approx(expected, abs=1e-12)
    assert run.log.true_wrench[1:, :3] / expected[:, None].clip(1e-12) == pytest.approx(
        np.where(expected[:, None] > 0, run.direction, 0.0), abs=1e-12)
    assert np.array_equal(run.window, run.t >= config.preroll_s - 1e-9)


def test_frames_are_stamped_on_the_time_base_of_their_samples(short_push):
    """Each 3D frame's time is the time base entry of the lab sample it was drawn at (s after t0, on
    the step grid), and its true force arrow is that sample's true force."""
    config, run, *_ = short_push
    assert len(run.frames) > 5
    for fr in run.frames:
        k = int(np.searchsorted(run.t, fr.time))
        assert run.t[k] == fr.time
        assert np.array_equal(fr.forces["true"][1], run.log.true_wrench[k, :3])
        assert np.array_equal(fr.forces["true"][0], run.log.true_tip_position[k])
    slots = np.floor(np.array([fr.time for fr in run.frames]) / config.frame_interval_s + 1e-9)
    assert np.all(np.diff(slots) >= 1)                   # at most one frame per slot


def test_scores_are_typed_and_equal_the_error_they_summarise(short_push):
    config, run, _, estimates, scores = short_push
    assert set(scores) == set(estimates) and all(isinstance(k, ObserverKey) for k in scores)
    modes = {e: ("shape",) if e.startswith("SAFE") else config.lc_modes for e in config.estimators}
    assert list(scores) == [ObserverKey(e, m) for e in config.estimators for m in modes[e]]
    for key, sc in scores.items():
        assert isinstance(sc, ForceScore)
        err = estimates[key].wrench[:, :3] - run.log.true_wrench[:, :3]
        assert np.array_equal(sc.error, err)
        assert sc.mae == pytest.approx(np.abs(err[run.window]).mean(axis=0), rel=1e-12)
        assert sc.mae_norm == pytest.approx(np.linalg.norm(err[run.window], axis=1).mean(), rel=1e-12)


def test_estimate_runs_on_a_lab_log_without_truth(short_push, robot7):
    """The estimate stage needs only raw sensors (every Lc mode but the oracle and those fed the known push)."""
    config, run, law, estimates, _ = short_push
    _, model = push_pipeline.estimator_model(config, robot7)
    observers = {k: o for k, o in push_pipeline.observers(config, model).items()
                 if k.lc_mode not in ("oracle", *USES_KNOWN_PUSH)}
    lab = estimate(_lab_only(run.log), observers)
    for key, out in lab.items():
        assert np.array_equal(out.wrench, estimates[key].wrench), key


def test_to_result_names_series_at_the_output_boundary(short_push, robot7):
    config, run, law, estimates, scores = short_push
    result = push_pipeline.to_result(config, robot=robot7, seed=0, name="x-push", run=run, law=law,
                                     estimates=estimates, scores=scores, q_model=None)
    key = ObserverKey("EFOGM", "constant")
    assert np.array_equal(result.series[names.force("x", key.label)], estimates[key].wrench[:, 0])
    # the per-axis error is not kept as a series (it is force − truth, exactly the score's);
    # only its norm |ΔF| is, for the recording's views
    assert not [k for k in result.series if k.startswith(("error/x", "error/y", "error/z"))]
    for k in scores:
        assert np.array_equal(result.series[names.error_norm(k.estimator, k.lc_mode)],
                              np.linalg.norm(scores[k].error, axis=1))
    assert np.array_equal(result.series[names.force("z", key.label)] - result.series[names.force("z", "true")],
                          scores[key].error[:, 2])
    assert np.array_equal(result.time, np.rint(result.time / 0.002) / 500)  # exact step times n / (1/h)
    assert result.summary["mae_N"]["EFOGM"]["constant"] == scores[key].as_dict()
    assert names.q("beta", "analytic") not in result.series


def test_error_budget_worker_reads_the_typed_scores(short_push, robot7):
    config, run, _, _, scores = short_push
    kwargs = {f: getattr(config, f) for f in config.__dataclass_fields__}
    kwargs["estimator_params"] = "nominal"   # the fixture's estimates use the nominal model
    mae, err, t, truth = error_budget._one((kwargs, robot7, 0, "oracle"))
    assert np.array_equal(t, run.t)
    assert truth == run.as_built and truth["seed"] == config.as_built == 0   # the default: an as-built twin
    assert mae["EIFS"]["constant"] == scores[ObserverKey("EIFS", "constant")].mae_norm
    assert err["EFOGM"] == pytest.approx(np.linalg.norm(scores[ObserverKey("EFOGM", "oracle")].error, axis=1),
                                         rel=1e-14)


@pytest.mark.parametrize("command", ["x-push", "push"])
def test_push_commands_end_to_end_short(command, tmp_path, capsys):
    out = tmp_path / command
    code = cli_main([command, "--set", "preroll_s=0.1", "--set", "ramp_s=0.3", "--set", "hold_s=0.0",
                     "--set", "simulate_model=false", "--quiet", "--out", str(out)])
    assert code == 0
    doc = json.loads((out / "summary.json").read_text())
    # SAFE-Fz0 (prior Fz = 0) runs by default only on the x-push (no z component)
    safe = {"SAFE", "SAFE-Fz0"} if command == "x-push" else {"SAFE"}
    assert doc["scenario"] == command and set(doc["mae_N"]) == {"IFS", "EIFS", "EFOGM"} | safe
    assert set(doc["covariance"]) == safe and doc["covariance"]["SAFE"]["shape"]["nees_dof"] == 3
    assert ("paper_mae_N" in doc) == (command == "x-push")
    assert "MAE |ΔF|" in capsys.readouterr().out


def test_safe_fz0_is_refused_for_a_push_with_a_z_component():
    with pytest.raises(ValueError, match="SAFE-Fz0"):
        push_pipeline.PushConfig(direction=(1.0, 0.0, 0.5), estimators=("SAFE-Fz0",))
    push_pipeline.PushConfig(direction=(1.0, 1.0, 0.0), estimators=("SAFE-Fz0",))


def test_ctwin_list_imports_no_scenario_code():
    """The registry is a leaf: listing the commands loads neither the twin nor the estimators."""
    code = ("import sys; from scenarios.cli.main import main; main(['list']); "
            "print(sorted(m for m in ('twin', 'mujoco', 'estimators', 'scipy') if m in sys.modules))")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env).stdout
    assert "x-push" in out and out.strip().splitlines()[-1] == "[]"


def test_error_statistics_split_loading_and_unloading(robot7):
    """MAE, RMS, max per phase against a direct computation; RMS ≥ MAE, max ≥ RMS; phases
    partition the window (ramp up + hold | ramp back)."""
    config = push_pipeline.PushConfig(preroll_s=0.1, ramp_s=0.2, hold_s=0.05, unload=True, simulate_model=False,
                                      estimators=("EIFS",), lc_modes=("constant",))
    run = push_pipeline.simulate(config, robot=robot7, seed=0)
    _, model = push_pipeline.estimator_model(config, robot7)
    sc = push_pipeline.score(run, estimate(run.log, push_pipeline.observers(config, model)))[ObserverKey("EIFS", "constant")]
    ph = run.phases
    assert not np.any(ph["loading"] & ph["unloading"]) and np.array_equal(ph["loading"] | ph["unloading"], run.window)
    t_rel = run.t - config.preroll_s
    assert np.all(t_rel[ph["unloading"]] > config.ramp_s + config.hold_s - 1.0 / config.mocap_rate)
    for phase in ("all", "loading", "unloading"):
        mask = run.window if phase == "all" else ph[phase]
        e = sc.error[mask, 0]
        st = sc.statistics[phase]
        assert st["mae"]["x"] == pytest.approx(np.mean(np.abs(e)), rel=1e-12)
        assert st["rms"]["x"] == pytest.approx(np.sqrt(np.mean(e ** 2)), rel=1e-12)
        assert st["max"]["x"] == pytest.approx(np.max(np.abs(e)), rel=1e-12)
        assert st["mae"]["norm"] <= st["rms"]["norm"] <= st["max"]["norm"]
    assert sc.statistics["all"]["mae"]["norm"] == pytest.approx(sc.mae_norm, rel=1e-12)


@pytest.mark.parametrize("profile", ["step", "sine", "impact"])
def test_dynamic_push_profiles(profile):
    config = push_pipeline.PushConfig(preroll_s=0.5, ramp_s=2.0, hold_s=0.0, push_profile=profile,
                                      push_frequency_hz=2.0, impact_s=0.1)
    t = np.linspace(0.0, 2.5, 2501)
    f = push_pipeline.push_profile(config, t)
    assert np.all(f[t < 0.5] == 0.0) and np.all((f >= 0) & (f <= config.force_max_N + 1e-12))
    s = t - 0.5
    if profile == "step":
        assert np.all(f[s >= 0] == config.force_max_N)
    elif profile == "sine":   # peaks F_max at s = 0.25 s, 0.75 s, ... (half periods of 2 Hz)
        assert f[np.argmin(np.abs(s - 0.25))] == pytest.approx(config.force_max_N, rel=1e-9)
        assert f[np.argmin(np.abs(s - 0.5))] == pytest.approx(0.0, abs=1e-9)
    else:   # impulse ∫F dt = 2 F_max τ/π
        assert np.trapezoid(f, t) == pytest.approx(2 * config.force_max_N * 0.1 / np.pi, rel=1e-3)
        assert np.all(f[s > 0.1] == 0.0)


def test_simulate_model_equals_its_reference_forcing_bit_for_bit(robot7):
    """simulate_model's wrench (S, 6), built column by column, against the concatenated
    [|F|(t) · direction, 0] it replaces: the same trajectory to the last bit (a 3D direction)."""
    from estimators import AnalyticModel

    config = push_pipeline.PushConfig(preroll_s=0.05, ramp_s=0.2, hold_s=0.05, direction=(0.3, -0.5, 0.8),
                                      estimators=("IFS",))
    d = push_pipeline._unit(config.direction)
    t = np.arange(0.0, 0.3, 1.0 / config.mocap_rate)
    q = push_pipeline.simulate_model(config, robot7, "constant", d, t)
    model = AnalyticModel(robot7, modulus="constant", hanging_masses=push_pipeline._weights(config),
                          include_disc_mass=config.model_disc_mass, friction=config.friction, routing=config.routing)

    def wrench(times):
        return np.concatenate([push_pipeline.push_profile(config, times)[:, None] * d, np.zeros((len(times), 3))],
                              axis=1)

    ref = model.simulate(t, model.solve_static(np.zeros(3)), np.zeros(3), np.zeros(3), wrench, method="RK4",
                         step=1e-4, vectorized=True).q
    assert q.tobytes() == ref.tobytes()
