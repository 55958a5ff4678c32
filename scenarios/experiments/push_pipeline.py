"""The push experiment shared by ``x-push`` (paper Fig 4–6) and ``push`` (any direction).

A weight hangs on one cable; once the twin is at rest, a force of fixed direction is
applied at the end-disc centre and ramped 0 → F_max (optionally held and ramped back to
0). The lab samples at the mocap rate; every estimator × Lc mode runs on those samples;
the analytic model's dynamic simulation runs alongside with the same weight and push.
MAE of each estimate against the true tip force is reported per axis and for |ΔF|.

The twin is an as-built robot by default (config key ``as_built``: its seed, -1 for the robot
as drawn; ``models.as_built``); the estimators and the analytic simulation use the nominal
preset with ``estimator_params`` (default: calibrated on a separate run of the same robot,
scenarios.experiments.estimator_params). The truth (``AsBuiltRobot.to_dict``) is in the
summary under "as_built".
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from estimators import AnalyticModel, MeasurementLog
from estimators.lc_modes import LC_MODES
from estimators.log_file import save_log
from estimators.observers import NOISE_TREND_CUTOFF_HZ, NOISE_TREND_DEADBAND, OBSERVERS
from scenarios.experiments.attribution import attribution_scores
from scenarios.experiments.estimator_params import PARAMS, EstimatorParams, corrected_log, resolve
from scenarios.experiments import push_report as report
from scenarios.experiments.lab import (TENSION_TOLERANCE, check_gauges as _check_gauges, push_samples, step_time,
                                       step_times, to_log)
from scenarios.experiments.materials import twin_material as _twin_material
from scenarios.experiments import push_stream
from scenarios.experiments.pipeline import (AXES, PRIOR_NAMES, PRIORS, ForceScore, ObserverKey, build_observers,
                                            estimate, score_covariance, score_forces, validity_warnings)
from scenarios.experiments.stage_clock import timed
from scenarios.io import names
from scenarios.io.config import config_to_dict
from scenarios.io.recording import stream_frame
from scenarios.io.results import Frame, FrameKeeper, FrameSampler, ScenarioResult
from twin import Twin

__all__ = ["PushConfig", "PushRun", "push_profile", "push_at", "simulate", "estimator_model", "observers",
           "estimator_parameters", "estimate", "score", "simulate_model", "to_result", "run_push", "save_lab_log",
           "PRIOR_NAMES", "PRIORS", "AXES"]


PUSH_PROFILES = ("ramp", "step", "sine", "impact")
ESTIMATOR_NAMES = tuple(OBSERVERS)
_SAFE_MODEL_NOISE_M = 0.1e-3  # m, SAFE's default model_noise
CALIBRATION_FILE = "calibration.toml"  # written beside summary.json with calibrated parameters


def _m(default, help_text, *, unit=None, range_=None, choices=None):
    meta = {"help": help_text}
    if unit:
        meta["unit"] = unit
    if range_:
        meta["range"] = range_
    if choices:
        meta["choices"] = choices
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class PushConfig:
    direction: tuple[float, ...] = _m((1.0, 0.0, 0.0), "push direction [x, y, z] (normalised), base frame",
                                      range_=(-1e3, 1e3))
    force_max_N: float = _m(1.5, "peak push force", unit="N", range_=(0.0, 20.0))
    preroll_s: float = _m(1.0, "samples before the push starts", unit="s", range_=(0.0, 60.0))
    ramp_s: float = _m(20.0, "ramp 0 -> force_max (other profiles: their duration before the hold)", unit="s",
                       range_=(0.05, 3600.0))
    push_profile: str = _m("ramp", "push magnitude in time: ramp, step, sine (F_max/2 (1 - cos 2 pi f t)) or "
                           "impact (half-sine pulse of impact_s)", choices=PUSH_PROFILES)
    push_frequency_hz: float = _m(1.0, "sine profile frequency", unit="Hz", range_=(0.01, 50.0))
    impact_s: float = _m(0.05, "impact profile pulse duration", unit="s", range_=(0.005, 10.0))
    hold_s: float = _m(1.0, "hold at force_max", unit="s", range_=(0.0, 3600.0))
    unload: bool = _m(False, "ramp back to 0 over ramp_s after the hold")
    hanging_mass_kg: float = _m(0.5, "weight on `cable`", unit="kg", range_=(0.0, 5.0))
    cable: int = _m(1, "cable carrying the weight", range_=(1, 3))
    material: str = _m("auto", "twin NiTi bending law (auto: niti, the superelastic fibre law)",
                       choices=("linear", "niti", "eq44", "eq45", "eq46", "auto"))
    hysteresis: bool = _m(False, "twin loading/unloading hysteresis")
    friction: bool = _m(True, "twin cable-disc friction (capstan)")
    as_built: int = _m(0, "seed of the as-built twin robot and lab (-1: the robot as drawn)", range_=(-1, 2**31 - 1))
    gravity_on_robot: bool = _m(False, "gravity on the robot's own bodies")
    mocap_rate: float = _m(120.0, "mocap and estimator rate", unit="Hz", range_=(1.0, 500.0))
    mocap_position_noise: float = _m(0.2e-3, "mocap position noise sigma", unit="m", range_=(0.0, 0.01))
    mocap_orientation_noise: float = _m(5e-3, "mocap orientation noise sigma", unit="rad", range_=(0.0, 0.5))
    tension_noise: float = _m(0.01, "tension gauge noise sigma", unit="N", range_=(0.0, 10.0))
    estimators: tuple[str, ...] = _m(("IFS", "EIFS", "EFOGM", "SAFE", "SAFE-Fz0"),
                                     "observers to run (SAFE: shape-aware, Fz free; SAFE-Fz0: SAFE with IFS's "
                                     "prior Fz = 0, only for a push without z component)",
                                     choices=ESTIMATOR_NAMES)
    lc_modes: tuple[str, ...] = _m(("constant", "measured", "model", "simulated", "oracle"), "Lc modes to run "
                                   "(simulated: the paper's real-time Lc, fed the known push)", choices=LC_MODES)
    modulus: str = _m("constant", "estimators' modulus law: constant (the nominal preset's Ea) or one of "
                      "the paper's fitted corrections; never taken from the twin",
                      choices=("constant", "eq44", "eq45", "eq46"))
    estimator_params: str = _m("calibrated", "estimators' parameters: calibrated (the file `calibration`, or "
                               "identified on a separate calibration run of the same as-built robot if \"\"), "
                               "the nominal preset or the twin's true ones (both for attribution); "
                               "docs/calibration.md", choices=PARAMS)
    calibration: str = _m("", "calibration TOML for estimator_params = calibrated (\"\": a separate run)")
    attribution_params: str = _m("true", "with calibrated parameters, IFS/EIFS/EFOGM run again on the same log with "
                                 "these (summary 'mae_attribution_N'; none: skip)", choices=("none", "nominal", "true"))
    calibration_cache: bool = _m(True, "keep the separate calibration run in the on-disk cache "
                                 "($CTWIN_CACHE_DIR, else $XDG_CACHE_HOME/continuum-twin or ~/.cache/continuum-twin)")
    routing: str = _m("arc", "estimators' and simulation's cable routing: arc (the paper's eq 6-7) or chord "
                      "(eq 5, straight between discs, as the twin)", choices=("arc", "chord"))
    q_source: str = _m("orientation", "beta, gamma from the end-disc orientation or (as the paper) from "
                       "the tip position; see docs/estimators.md", choices=("position", "orientation"))
    prior: str = _m("paper", "eq 31 prior: paper (Fy = 0, no moments) or force (no moments)",
                    choices=PRIOR_NAMES)
    kp: float = _m(12.0, "EFOGM gain Kp", unit="1/s", range_=(1e-3, 1e4))
    velocity_cutoff_hz: float = _m(10.0, "EFOGM q-dot filter cut-off", unit="Hz", range_=(0.01, 1000.0))
    estimator_friction: bool = _m(True, "EFOGM includes the friction term Q_f")
    friction_trend: bool = _m(False, "EFOGM's Q_f slides with a 0.2 Hz trend of q-dot and a 0.08 mm/s deadband "
                              "instead of q-dot itself (docs/estimators.md)")
    simulate_model: bool = _m(True, "run the analytic model's dynamic simulation alongside")
    model_disc_mass: bool = _m(False, "analytic simulation includes the disc masses")
    estimator_disc_mass: bool = _m(False, "estimators' model includes the disc masses (the paper's does not)")
    frame_interval_s: float = _m(1 / 30, "3D snapshot interval (1/30 s: 30 frames per simulated second)",
                                 unit="s", range_=(0.001, 100.0))

    def __post_init__(self) -> None:
        _unit(self.direction)
        if not self.estimators:
            raise ValueError("config key 'estimators' must name at least one estimator")
        if "SAFE-Fz0" in self.estimators and _unit(self.direction)[2] != 0.0:
            raise ValueError(f"config key 'estimators' lists SAFE-Fz0, whose prior Fz = 0 contradicts "
                             f"direction = {tuple(self.direction)!r} (z component != 0): use SAFE")
        if not self.lc_modes:
            raise ValueError("config key 'lc_modes' must name at least one Lc mode")
        n = (_duration(self) - self.preroll_s) * self.mocap_rate
        if n < 2:
            raise ValueError(f"the push (ramp_s + hold_s [+ ramp_s]) lasts {n:.2f} mocap samples at "
                             f"mocap_rate = {self.mocap_rate} Hz: need at least 2")


def push_profile(config: PushConfig, t: np.ndarray) -> np.ndarray:
    """Push magnitude (N,) N at times t (N,) s after the pre-roll start (``push_profile``)."""
    t = np.asarray(t, dtype=float) - config.preroll_s
    on = t >= 0.0
    if config.push_profile == "step":   # F_max from the push start, 0 again after ramp + hold if unload
        f = np.where(on, config.force_max_N, 0.0)
        return np.where(t >= config.ramp_s + config.hold_s, 0.0, f) if config.unload else f
    if config.push_profile == "sine":   # F_max/2 (1 − cos 2π f t): 0 → F_max → 0 at the frequency f
        return np.where(on, 0.5 * config.force_max_N * (1 - np.cos(2 * np.pi * config.push_frequency_hz * t)), 0.0)
    if config.push_profile == "impact":  # half-sine pulse F_max sin(π t/τ), 0 ≤ t ≤ τ
        pulse = on & (t <= config.impact_s)
        return np.where(pulse, config.force_max_N * np.sin(np.pi * np.clip(t, 0.0, None) / config.impact_s), 0.0)
    up = np.clip(t / config.ramp_s, 0.0, 1.0)
    f = config.force_max_N * up
    if config.unload:
        down = np.clip((t - config.ramp_s - config.hold_s) / config.ramp_s, 0.0, 1.0)
        f = f * (1.0 - down)
    return f


def push_at(config: PushConfig, t: float) -> float:
    """Push magnitude, N, at one time t s after the pre-roll start: :func:`push_profile` in float
    arithmetic for the ramp and step profiles (the same operations, the same numbers), its
    array form otherwise."""
    if config.push_profile not in ("ramp", "step"):
        return float(push_profile(config, np.array([t]))[0])
    t = float(t) - config.preroll_s
    if config.push_profile == "step":
        f = config.force_max_N if t >= 0.0 else 0.0
        return 0.0 if config.unload and t >= config.ramp_s + config.hold_s else float(f)
    f = config.force_max_N * min(max(t / config.ramp_s, 0.0), 1.0)
    if config.unload:
        f = f * (1.0 - min(max((t - config.ramp_s - config.hold_s) / config.ramp_s, 0.0), 1.0))
    return float(f)


def _duration(config: PushConfig) -> float:
    return config.preroll_s + config.ramp_s + config.hold_s + (config.ramp_s if config.unload else 0.0)


def _unit(direction) -> np.ndarray:
    d = np.asarray(direction, dtype=float)
    if d.shape != (3,) or not np.linalg.norm(d) > 1e-9:
        raise ValueError(f"config key 'direction' = {tuple(direction)!r} must be a non-zero 3-vector [x, y, z]")
    return d / np.linalg.norm(d)


def _weights(config: PushConfig) -> np.ndarray:
    """(3,) kg hanging on cables 1..3."""
    masses = np.zeros(3)
    masses[config.cable - 1] = config.hanging_mass_kg
    return masses


@dataclass
class PushRun:
    """The simulate stage's output.

    Attributes:
        log: the lab's measurements (raw sensors + truth), time in twin time.
        frames: 3D snapshots, time relative to the push start ``t0`` (a FrameKeeper: bounded count).
        t: (N,) s, sample times relative to ``t0`` (the settled twin), exact on the twin's step grid.
        t0: s, twin time when the pre-roll starts.
        material: the twin's NiTi law actually used ("auto" resolved).
        direction: (3,) unit push direction, base frame.
        window: (N,) bool, the push (ramp, hold [, unloading]) where the MAE is taken.
        as_built: the twin's robot and lab as built (``AsBuiltRobot.to_dict()``).
    """

    log: MeasurementLog
    frames: list
    t: np.ndarray
    t0: float
    material: str
    direction: np.ndarray
    window: np.ndarray
    as_built: dict = field(default_factory=dict)

    @property
    def phases(self) -> dict[str, np.ndarray]:
        """{"loading", "unloading"}: (N,) bool; unloading = after the peak push (the ramp back)."""
        f = np.linalg.norm(self.log.true_wrench[:, :3], axis=1)
        peak = int(np.argmax(f))
        down = (np.arange(len(f)) > peak) & (f < f[peak])
        return {"loading": self.window & ~down, "unloading": self.window & down}


def simulate(config: PushConfig, *, robot, seed: int, progress=None) -> PushRun:
    """Settle the twin with the weight, then push: the lab log, 3D frames and time base."""
    progress = progress or (lambda *_: None)
    direction = _unit(config.direction)
    material = _twin_material(config.material, robot)
    twin = Twin.from_robot(robot, as_built=None if config.as_built < 0 else config.as_built,
                           material=material, hysteresis=config.hysteresis,
                           friction=config.friction, gravity_on_robot=config.gravity_on_robot,
                           mocap_rate=config.mocap_rate, mocap_position_noise=config.mocap_position_noise,
                           mocap_orientation_noise=config.mocap_orientation_noise,
                           tension_noise=config.tension_noise, hanging_masses=tuple(_weights(config)), seed=seed)
    twin.settle()
    t0, total = twin.time, _duration(config)
    sampler, frames = FrameSampler(config.frame_interval_s), FrameKeeper()
    h = float(twin.model.opt.timestep)

    def frame(tw, tip_position, force):
        fr = Frame.from_twin(tw, forces={"true": (tip_position, force)})
        fr.time = step_time(fr.time, h, t0)   # on the time base t, s after t0
        frames.offer(fr)  # at most FrameKeeper.limit kept; every one streamed live
        stream_frame(fr)

    record = push_samples(twin, config, direction=direction, t0=t0, total=total, sampler=sampler, on_frame=frame,
                          progress=progress, push_at=push_at)
    # the oracle's Lc on the nominal length: the true compression (scenarios/experiments/lab.py)
    log = to_log(record, length_offset=twin.robot.length - robot.length)
    t = step_times(log.time, h, t0)
    return PushRun(log=log, frames=frames, t=t, t0=t0, material=material, direction=direction,
                   window=t >= config.preroll_s - 1e-9, as_built=twin.as_built.to_dict())


def estimator_model(config: PushConfig, robot) -> tuple[str, AnalyticModel]:
    """The estimators' modulus law (``config.modulus``, independent of the twin's) and model."""
    law = config.modulus
    return law, AnalyticModel(robot, modulus=law, friction=config.friction,
                              include_disc_mass=config.estimator_disc_mass, routing=config.routing)


def estimator_parameters(config: PushConfig, robot, material: str, seed: int) -> EstimatorParams:
    """The estimators' model per ``config.estimator_params`` (scenarios.experiments.estimator_params)."""
    return resolve(config.estimator_params, config.calibration, robot=robot, seed=seed, material=material,
                   friction=config.friction, routing=config.routing, as_built=config.as_built,
                   cache=config.calibration_cache,
                   include_disc_mass=config.estimator_disc_mass,
                   nominal=lambda: estimator_model(config, robot))


def safe_noise(config: PushConfig, model: AnalyticModel) -> dict:
    """SAFE's measurement noise from the lab's: mocap position / orientation σ, gauge σ.

    The orientation σ is floored at the rod's model error (0.1 mm, SAFE's ``model_noise``)
    as a tilt over the robot length, so a noise-free lab keeps R positive definite.
    """
    floor = _SAFE_MODEL_NOISE_M / model.params.length
    return {"position_noise": config.mocap_position_noise,
            "orientation_noise": max(config.mocap_orientation_noise, floor),
            "tension_noise": config.tension_noise}


def observers(config: PushConfig, model: AnalyticModel) -> dict:
    """{ObserverKey: fresh observer} for every configured estimator × Lc mode."""
    return build_observers(model, estimators=config.estimators, lc_modes=config.lc_modes,
                           q_source=config.q_source, prior=PRIORS[config.prior],
                           efogm={"gain": config.kp, "velocity_cutoff_hz": config.velocity_cutoff_hz,
                                  "friction": config.estimator_friction,
                                  "friction_cutoff_hz": NOISE_TREND_CUTOFF_HZ if config.friction_trend else 0.0,
                                  "friction_deadband": NOISE_TREND_DEADBAND if config.friction_trend else 0.0},
                           safe=safe_noise(config, model))


def score(run: PushRun, estimates: dict) -> dict[ObserverKey, ForceScore]:
    """Force error of every estimate against the true push, MAE over the push window; MAE, RMS
    and max error over the window, its loading part (ramp up and hold) and its unloading ramp."""
    return score_forces(estimates, run.log.true_wrench[:, :3], run.window, phases=run.phases)


def simulate_model(config: PushConfig, robot, law, direction: np.ndarray, t_rel: np.ndarray) -> np.ndarray:
    """The analytic model's dynamics with the same weight and push: q (N, 3) at ``t_rel`` s.

    ``robot``: RobotParams of the model; ``law``: modulus name or ModulusLaw."""
    model = AnalyticModel(robot, modulus=law, hanging_masses=_weights(config), include_disc_mass=config.model_disc_mass,
                          friction=config.friction, routing=config.routing)
    q0 = model.solve_static(np.zeros(3))

    def wrench(t):  # times (S,) → (S, 6): [|F|(t) · direction, 0], one column at a time
        push, out = push_profile(config, t), np.zeros((len(t), 6))
        for a in range(3):
            np.multiply(push, direction[a], out=out[:, a])
        return out

    traj = model.simulate(t_rel, q0, np.zeros(3), np.zeros(3), wrench, method="RK4", step=1e-4, vectorized=True)
    return traj.q


def to_result(config: PushConfig, *, robot, seed: int, name: str, run: PushRun, law: str, estimates: dict,
              scores: dict, q_model: np.ndarray | None, params: dict | None = None,
              attribution: dict | None = None) -> ScenarioResult:
    """Series (named by ``scenarios.io.names``), frames with the estimated forces, summary, MAE table.

    ``attribution``: {"params": source, "mae_N": {estimator: {mode: MAE dict}}} of
    :func:`scenarios.experiments.attribution.attribution_scores`, written to the summary as "mae_attribution_N"."""
    log, t = run.log, run.t
    series = push_stream.lab_series(log, _q_measured(config, log))
    mae: dict = {}
    covariance: dict = {}
    for key, out in estimates.items():
        mae.setdefault(key.estimator, {})[key.lc_mode] = scores[key].as_dict()
        consistency = score_covariance(out, scores[key], run.window)
        if consistency is not None:
            covariance.setdefault(key.estimator, {})[key.lc_mode] = consistency
        for a, ax in enumerate(AXES):
            series[names.force(ax, key.label)] = out.wrench[:, a]  # error = this − force/<ax>/true
        series[names.error_norm(key.estimator, key.lc_mode)] = np.linalg.norm(scores[key].error, axis=1)
        if consistency is not None:  # an observer reporting its covariance (SAFE)
            for a, ax in enumerate(AXES):
                series[names.force_sigma(ax, key.label)] = np.sqrt(np.maximum(out.covariance[:, a, a], 0.0))
        if key.estimator == _lc_series_from(config):
            series[names.q("Lc", key.lc_mode)] = out.q[:, 2]
    for fr in run.frames:
        k = int(np.argmin(np.abs(t - fr.time)))
        for key, out in estimates.items():
            if key.lc_mode != "measured":  # ~100 N of mocap-Lc noise: it would swamp the 3D view
                fr.forces[key.label] = (fr.tip_position, out.wrench[k, :3])
    if q_model is not None:
        for k in range(3):
            series[names.q(k, "analytic")] = q_model[:, k]
    summary = push_stream.summary(config, robot=robot, run=run, law=law, mae=mae, scores=scores,
                                  covariance=covariance, params=params, attribution=attribution)
    header = ["estimator", "lc_mode", "mae_x_N", "mae_y_N", "mae_z_N", "mae_norm_N"]
    rows = [[e, m, v["x"], v["y"], v["z"], v["norm"]] for e, modes in mae.items() for m, v in modes.items()]
    return ScenarioResult(name=name, config={"scenario": config_to_dict(config), "robot": robot.name, "seed": seed},
                          time=t, series=series, frames=run.frames, summary=summary, tables={"mae": (header, rows)},
                          lab_log=log, warnings=validity_warnings(robot, log.true_q[:, 0]))


def _q_measured(config: PushConfig, log: MeasurementLog) -> np.ndarray:
    """(N, 3) the q the estimators use (``q_source``)."""
    return log.q_position if config.q_source == "position" else log.q_orientation


def _lc_series_from(config: PushConfig) -> str:
    """The estimator whose Lc per mode is written as q/Lc/<mode> (EIFS, else EFOGM)."""
    return "EIFS" if "EIFS" in config.estimators else "EFOGM"


def save_lab_log(result: ScenarioResult, path) -> None:
    """Write the run's lab log (raw sensors, reference = true wrench, true q) in the
    ``estimators.log_file`` schema; ``ctwin estimate`` reads it back."""
    save_log(result.lab_log, path)


def run_push(config: PushConfig, *, robot, seed: int, progress=None, name: str) -> ScenarioResult:
    """Run one push experiment on ``robot`` (RobotParams): simulate → estimate → score → result, the
    middle stages in segments (``scenarios.experiments.push_stream``: memory flat in simulated time)."""
    progress = progress or (lambda *_: None)
    run = timed("simulate", simulate, config, robot=robot, seed=seed, progress=progress)
    progress(1.0, f"estimator parameters: {config.estimator_params}")
    params = timed("estimator parameters", estimator_parameters, config, robot, run.material, seed)
    if params.status:  # unthrottled where the CLI's Progress is given
        getattr(progress, "write", lambda text: progress(1.0, text))(f"calibration: {params.status}")
    law, model = params.law, params.model
    collector = report.Collector(run)
    estimators = observers(config, model)  # the report reuses them (each is reset before use)
    streamed = timed("estimate", push_stream.estimate_and_score, run, corrected_log(run.log, params),
                     estimators, q_measured=_q_measured(config, run.log),
                     lc_series_from=_lc_series_from(config), report=collector)
    attribution = None if params.source != "calibrated" else timed("attribution", lambda: attribution_scores(
        config, run, parameters=lambda c: estimator_parameters(c, robot, run.material, seed), observers=observers))
    q_model = None
    if config.simulate_model:
        progress(1.0, "analytic dynamic simulation")
        sim_law = law if params.source == "nominal" else params.model.modulus
        q_model = timed("analytic simulation", simulate_model, config, params.model.params, sim_law, run.direction,
                        run.t)
    result = timed("result build", push_stream.to_result, config, robot=robot, seed=seed, name=name, run=run,
                   law=law, streamed=streamed, q_model=q_model, params=params.summary(), attribution=attribution)
    timed("report", report.add_to_summary, result.summary, config, run, estimators, collector, model, seed)
    if params.calibration is not None:  # the calibration used, beside summary.json
        result.attachments[CALIBRATION_FILE] = params.calibration.to_toml()
    return result
