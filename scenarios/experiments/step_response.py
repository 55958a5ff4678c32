"""step-response (paper eq 42-43): identify omega_n, zeta and G(s) of beta per cable tension.

A weight (default 500 g) hangs on cable 1. ``mode = "release"``: the robot starts straight
at rest with the weight held and it is let go at t = 0 (a step of F1 = m g with the
weight's inertia in the loop). ``mode = "step"``: the twin first settles under the weight,
then cable 1 gets ``step_N`` of extra tension. The response beta(t) is fitted by a damped
sinusoid (zero crossings and log decrement for the first guess, then least squares),
giving omega_n, zeta and the DC gain G(0) = delta beta / delta F1, hence
G(s) = G(0) omega_n^2 / (s^2 + 2 zeta omega_n s + omega_n^2). Done on the twin's mocap
beta and true beta, and on the analytic model's simulate() both as the paper modelled it
(no weight or disc inertia) and with the same masses as the twin, each also against the
model's small-oscillation linearisation; printed beside the paper's identification.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np

from estimators import MeasurementLog
from estimators.analytic_model import AnalyticModel
from estimators.step_fit import fft_peak_omega, fit_step_response
from scenarios.cli.common import entry_points, script_main
from scenarios.experiments.identification import (SecondOrderFit, identify_second_order, linearised_omega_n,
                                                  planar_beta)
from scenarios.experiments.lab import step_times, to_log
from scenarios.experiments.pipeline import validity_warnings
from scenarios.io import names
from scenarios.io.config import config_to_dict
from scenarios.io.recording import stream_frame
from scenarios.io.results import Frame, FrameSampler, ScenarioResult, format_text_table
from twin import Twin

__all__ = ["COMMAND", "CONFIG", "StepResponseConfig", "DEFAULT_ROBOTS", "PAPER", "StepRun",
           "simulate", "identify_twin", "simulate_models", "to_result", "SecondOrderFit",
           "identify_second_order", "linearised_omega_n", "planar_beta", "run", "format_table",
           "add_arguments", "main"]

COMMAND = "step-response"  # the ctwin sub-command (scenarios.cli.registry)

DEFAULT_ROBOTS = ("paper-3disc", "paper-7disc")

# eq 42 / 43 as printed: G(s) = K / (s² + c1 s + ωn²), keyed by number of discs
PAPER = {3: {"K": 32.0, "c1": 0.7824, "omega_n": 30.456, "zeta": 0.0128},
         7: {"K": 79.126, "c1": 0.7284, "omega_n": 47.892, "zeta": 0.0076}}


@dataclass(frozen=True)
class StepResponseConfig:
    mode: str = field(default="release", metadata={"choices": ("release", "step"),
                                                   "help": "release the weight, or step the tension"})
    weight_g: float = field(default=500.0, metadata={"range": (0.0, 10000.0), "unit": "g"})
    cable: int = field(default=1, metadata={"range": (1, 3)})
    step_N: float = field(default=2.0, metadata={"range": (0.01, 50.0), "unit": "N",
                                                 "help": "extra tension of mode step"})
    duration_s: float = field(default=4.0, metadata={"range": (0.2, 600.0), "unit": "s",
                                                     "help": "twin response time after the step"})
    baseline_s: float = field(default=0.5, metadata={"range": (0.01, 60.0), "unit": "s",
                                                     "help": "mode step: beta averaged before the step"})
    model_duration_s: float = field(default=1.0, metadata={
        "range": (0.0, 600.0), "unit": "s", "help": "analytic simulate() time (0: skip it)"})
    model_rtol: float = field(default=1e-6, metadata={"range": (1e-12, 1e-3)})
    modulus: str = field(default="constant", metadata={"choices": ("constant", "eq44", "eq45", "eq46"),
                                                       "help": "analytic model modulus law"})
    material: str = field(default="linear", metadata={"choices": ("linear", "eq44", "eq45", "eq46"),
                                                      "help": "twin NiTi bending law"})
    friction: bool = field(default=False, metadata={"help": "cable-disc friction (twin and model)"})
    mocap_rate: float = field(default=120.0, metadata={"range": (10.0, 1000.0), "unit": "Hz"})
    frame_interval_s: float = field(default=0.02, metadata={"gt": 0.0, "unit": "s"})
    settle_tol: float = field(default=1e-7, metadata={"range": (1e-12, 1e-2), "unit": "m/s"})
    settle_max_s: float = field(default=30.0, metadata={"range": (0.1, 1000.0), "unit": "s"})

    def __post_init__(self) -> None:
        if self.mode == "release" and not self.weight_g > 0:
            raise ValueError(f"config key 'weight_g' = {self.weight_g!r} is out of range: "
                             "mode 'release' needs a weight > 0 g")


CONFIG = StepResponseConfig


def _tf_text(gain: float, fit_or_paper) -> str:
    if isinstance(fit_or_paper, dict):
        k, c1, wn = fit_or_paper["K"], fit_or_paper["c1"], fit_or_paper["omega_n"]
    else:
        k, c1, _ = fit_or_paper.transfer_function(gain)
        wn = fit_or_paper.omega_n
    c1_text = f"{c1:.4g}" if abs(c1) >= 1e-6 * wn else "0"
    return f"{k:.4g}/(s²+{c1_text}s+{wn:.5g}²)"


def _fit_record(fit: SecondOrderFit, gain: float, **extra) -> dict:
    k, c1, c0 = fit.transfer_function(gain)
    return {"omega_n_rad_s": fit.omega_n, "zeta": fit.zeta, "dc_gain_rad_per_N": gain,
            "tf_num_den": [k, 1.0, c1, c0], "rms_residual_rad": fit.rms_residual, **extra}


@dataclass
class StepRun:
    """The simulate stage's output.

    Attributes:
        log: lab samples from the step (or release) on.  frames: 3D snapshots.
        t_step: s, twin time of the step.  beta0: {"measured", "true"} planar β before it, rad.
        delta_f: N, the step in cable tension.  masses: (3,) kg hanging.  extra: (3,) N step tensions.
        g: m/s².  timestep: s, the twin's step (the written times lie on its grid).
    """

    log: MeasurementLog
    frames: list
    t_step: float
    beta0: dict
    delta_f: float
    masses: np.ndarray
    extra: np.ndarray
    g: float
    timestep: float


def simulate(config: StepResponseConfig, *, robot, seed: int, progress=None) -> StepRun:
    """Settle (step mode) or hold straight (release mode), then step and sample the twin."""
    progress = progress or (lambda *_: None)
    j = config.cable - 1
    masses = np.zeros(3)
    masses[j] = config.weight_g / 1000.0
    twin = Twin.from_robot(robot, material=config.material, friction=config.friction,
                           mocap_rate=config.mocap_rate, seed=seed, hanging_masses=tuple(masses))
    g = float(-twin.model.opt.gravity[2])
    extra = np.zeros(3)
    if config.mode == "step":
        twin.settle(tol=config.settle_tol, max_time=config.settle_max_s)
        base = to_log(twin.run(config.baseline_s))
        beta0 = {"measured": float(np.mean([planar_beta(q, config.cable) for q in base.q_position])),
                 "true": float(np.mean([planar_beta(q, config.cable) for q in base.true_q]))}
        extra[j] = config.step_N
        twin.set_tensions(extra)
        delta_f = config.step_N
    else:  # the twin starts straight at rest with the weight held; released at t = 0
        beta0 = {"measured": 0.0, "true": 0.0}
        delta_f = masses[j] * g
    t_step = twin.time
    frames, sampler = [], FrameSampler(config.frame_interval_s)

    def on_sample(tw, sample):
        if sampler.due(sample.time):
            frames.append(Frame.from_twin(tw))
            stream_frame(frames[-1])
        progress((sample.time - t_step) / config.duration_s, "twin")

    log = to_log(twin.run(config.duration_s, callback=on_sample))
    return StepRun(log=log, frames=frames, t_step=t_step, beta0=beta0, delta_f=delta_f, masses=masses,
                   extra=extra, g=g, timestep=float(twin.model.opt.timestep))


def identify_twin(config: StepResponseConfig, run: StepRun) -> dict[str, tuple[SecondOrderFit, dict]]:
    """{"twin_measured" | "twin_true": (fit, record)}: second-order fits of the planar β; the record
    also has the standard errors of :func:`estimators.step_fit.fit_step_response` and the FFT peak."""
    out = {}
    for src, q in (("measured", run.log.q_position), ("true", run.log.true_q)):
        y = planar_beta(q, config.cable)
        fit = identify_second_order(run.log.time, y, t0=run.t_step)
        after = run.log.time >= run.t_step
        extra = {"omega_n_fft_rad_s": fft_peak_omega(run.log.time[after], y[after])}
        try:   # the calibration's five-parameter fit: standard errors from its Jacobian
            se = fit_step_response(run.log.time, y, t0=run.t_step, y0=run.beta0[src], delta_f=run.delta_f)
            extra |= {"omega_n_se_rad_s": se.omega_n_se, "zeta_se": se.zeta_se, "dc_gain_se_rad_per_N": se.dc_gain_se}
        except ValueError:
            extra |= {"omega_n_se_rad_s": None, "zeta_se": None, "dc_gain_se_rad_per_N": None}
        out[f"twin_{src}"] = (fit, _fit_record(fit, (fit.y_final - run.beta0[src]) / run.delta_f, **extra))
    return out


def simulate_models(config: StepResponseConfig, robot, run: StepRun, progress=None):
    """The analytic model's step: (t_model (M,) s, {"model_paper" | "model_masses": (q (M, 3), fit, record)}).

    paper: weights only as tension (eq 21 has cable mass only); masses: the twin's masses.
    """
    progress = progress or (lambda *_: None)
    g, masses, extra = run.g, run.masses, run.extra
    variants = {
        "paper": (AnalyticModel(robot, modulus=config.modulus, friction=config.friction, gravity=g),
                  masses * g),
        "masses": (AnalyticModel(robot, modulus=config.modulus, friction=config.friction, gravity=g,
                                 include_disc_mass=True, hanging_masses=masses), np.zeros(3)),
    }
    t_model = np.arange(0.0, config.model_duration_s + 1e-12, 1.0 / config.mocap_rate)
    out = {}
    for k, (name, (model, before)) in enumerate(variants.items()):
        progress(k / len(variants), f"analytic model ({name})")
        after = before + extra
        q0 = (np.array([0.0, 0.0, robot.length]) if config.mode == "release"
              else model.solve_static(before))
        traj = model.simulate(t_model, q0, np.zeros(3), after, rtol=config.model_rtol,
                              atol=config.model_rtol * 1e-3, method="LSODA")
        q_eq = model.solve_static(after, q0=q0)
        fit = identify_second_order(t_model, planar_beta(traj.q, config.cable))
        record = _fit_record(
            fit, (fit.y_final - planar_beta(q0, config.cable)) / run.delta_f,
            omega_n_linearised_rad_s=linearised_omega_n(model, q_eq, after),
            dc_gain_static_rad_per_N=float(planar_beta(q_eq, config.cable)
                                           - planar_beta(q0, config.cable)) / run.delta_f)
        out[f"model_{name}"] = (traj.q, fit, record)
    return t_model, out


def to_result(config: StepResponseConfig, *, robot, seed: int, run: StepRun, twin_fits: dict,
              t_model: np.ndarray | None, model_runs: dict) -> ScenarioResult:
    """Series (named by ``scenarios.io.names``), the identification table and summary."""
    j, log = config.cable - 1, run.log
    t, meas, true = step_times(log.time, run.timestep), log.q_position, log.true_q
    series = {names.q("beta", "measured"): meas[:, 0], names.q("beta", "true"): true[:, 0],
              names.q("Lc", "measured"): meas[:, 2], names.q("Lc", "true"): true[:, 2],
              names.tension(config.cable, "measured"): log.tensions[:, j],
              names.tension(config.cable, "true"): log.true_tensions[:, j]}
    for key, (fit, _) in twin_fits.items():
        series[names.q("beta", key.replace("twin_", "fit_"))] = fit.evaluate(t)
    group_time = {} if t_model is None else {names.MODEL_GROUP: run.t_step + t_model}
    for key, (q, _, _) in model_runs.items():
        series[names.model_q("beta", key.removeprefix("model_"))] = planar_beta(q, config.cable)
        series[names.model_q("Lc", key.removeprefix("model_"))] = q[:, 2]
    fits = {k: v[0] for k, v in twin_fits.items()} | {k: v[1] for k, v in model_runs.items()}
    identified = {k: v[1] for k, v in twin_fits.items()} | {k: v[2] for k, v in model_runs.items()}
    paper = PAPER.get(robot.n_discs)
    labels = {"twin_measured": "twin, mocap β", "twin_true": "twin, true β",
              "model_paper": "model, paper's masses", "model_masses": "model, + weight & discs"}
    header = ["source", "omega_n_rad_s", "zeta", "dc_gain_rad_per_N", "G(s)", "omega_n_linearised_rad_s"]
    rows = [[labels[k], r["omega_n_rad_s"], r["zeta"], r["dc_gain_rad_per_N"],
             _tf_text(r["dc_gain_rad_per_N"], fits[k]), r.get("omega_n_linearised_rad_s")]
            for k, r in identified.items()]
    if paper is not None:
        rows.append([f"paper eq {42 if robot.n_discs == 3 else 43}", paper["omega_n"], paper["zeta"],
                     paper["K"] / paper["omega_n"] ** 2, _tf_text(0.0, paper), None])
    summary = {
        "robot": robot.name, "mode": config.mode, "cable": config.cable,
        "weight_kg": float(run.masses[j]), "delta_F_N": float(run.delta_f), "gravity_m_s2": run.g,
        "identified": identified,
        "paper": None if paper is None else {**paper, "dc_gain_rad_per_N": paper["K"] / paper["omega_n"] ** 2},
    }
    return ScenarioResult(
        name="step-response",
        config={"scenario": config_to_dict(config), "robot": robot.name, "seed": seed},
        time=t, series=series, frames=run.frames, summary=summary,
        tables={"identification": (header, rows)}, group_time=group_time,
        warnings=validity_warnings(robot, log.true_q[:, 0]))


def run(config: StepResponseConfig, *, robot, seed: int = 0, progress=None) -> ScenarioResult:
    """Step or release response: simulate → identify (twin) → model simulation → result."""
    step = simulate(config, robot=robot, seed=seed, progress=progress)
    twin_fits = identify_twin(config, step)
    t_model, model_runs = None, {}
    if config.model_duration_s > 0:
        t_model, model_runs = simulate_models(config, robot, step, progress)
    return to_result(config, robot=robot, seed=seed, run=step, twin_fits=twin_fits, t_model=t_model,
                     model_runs=model_runs)


def format_table(result: ScenarioResult) -> str:
    header, rows = result.tables["identification"]
    s = result.summary
    what = (f"release of {s['weight_kg'] * 1000:g} g" if s["mode"] == "release" else
            f"step of {s['delta_F_N']:g} N on top of {s['weight_kg'] * 1000:g} g")
    title = (f"step response (eq 42-43) — {s['robot']}, {what} on cable {s['cable']} "
             f"(ΔF1 = {s['delta_F_N']:.3f} N)")
    labels = ["source", "ωn rad/s", "ζ", "G(0) rad/N", "G(s)", "ωn linearised"]
    return format_text_table(labels, rows, title=title, notes=[
        "paper's printed 'Hz' are rad/s; the analytic model has no structural damping (ζ ≈ 0)."])


add_arguments, main = entry_points(__name__)


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
