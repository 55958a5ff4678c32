"""estimate: every estimator × Lc mode on a recorded lab log (CSV or Parquet), no twin.

The log holds what the lab measured: time, the mocap end-disc pose, the gauge tensions and,
optionally, a reference wrench (schema: ``estimators.log_file``). The estimators use the
robot preset (``--robot``) and, with ``--calibration FILE``, the identified E(β) and μ and the
gauge correction of the raw tensions. Outputs are those of the push scenarios: summary.json,
CSV series, the MAE table against the reference wrench (when the log has one) and a rerun
recording. The ``oracle`` Lc mode runs only if the log carries the true q (simulation logs).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

from estimators import AnalyticModel, MeasurementLog
from estimators.calibration import load_calibration
from estimators.log_file import load_log
from scenarios.cli.common import add_common_arguments, execute, script_main
from scenarios.experiments.pipeline import (AXES, PRIOR_NAMES, PRIORS, build_observers, estimate, paper_law,
                                            score_forces)
from scenarios.io import names
from scenarios.io.config import config_to_dict
from scenarios.io.results import ScenarioResult, format_text_table

__all__ = ["COMMAND", "CONFIG", "EstimateConfig", "DEFAULT_ROBOTS", "estimator_model", "run_log",
           "format_table", "add_arguments", "main"]

COMMAND = "estimate"  # the ctwin sub-command (scenarios.cli.registry)

DEFAULT_ROBOTS = ("paper-7disc",)


def _m(default, help_text, **meta):
    return field(default=default, metadata={"help": help_text, **meta})


@dataclass(frozen=True)
class EstimateConfig:
    """The estimator side of the push config (same keys and defaults as ``x-push``)."""

    estimators: tuple[str, ...] = _m(("IFS", "EIFS", "EFOGM"), "observers to run",
                                     choices=("IFS", "EIFS", "EFOGM"))
    lc_modes: tuple[str, ...] = _m(("constant", "measured", "model", "oracle"),
                                   "Lc modes to run (oracle only if the log has the true q)",
                                   choices=("constant", "measured", "model", "oracle"))
    modulus: str = _m("constant", "estimators' modulus law: constant (the preset's Ea), eq44-46, or auto (the "
                      "paper's for the preset, eq45 for 3 discs, eq46 for 7); ignored with --calibration", choices=("constant", "eq44", "eq45", "eq46", "auto"))
    calibrated_modulus: str = _m("piecewise", "form of the calibrated E(beta) with --calibration",
                                 choices=("piecewise", "smooth"))
    routing: str = _m("arc", "cable routing: arc (eq 6-7) or chord (eq 5)", choices=("arc", "chord"))
    q_source: str = _m("orientation", "beta, gamma from the end-disc orientation or from the tip position",
                       choices=("position", "orientation"))
    prior: str = _m("paper", "eq 31 prior: paper (Fy = 0, no moments) or force (no moments)", choices=PRIOR_NAMES)
    kp: float = _m(12.0, "EFOGM gain Kp", unit="1/s", range=(1e-3, 1e4))
    velocity_cutoff_hz: float = _m(10.0, "EFOGM q-dot filter cut-off", unit="Hz", range=(0.01, 1000.0))
    estimator_friction: bool = _m(True, "EFOGM includes the friction term Q_f")
    friction: bool = _m(True, "the estimators' model has cable-disc friction (capstan)")
    estimator_disc_mass: bool = _m(False, "estimators' model includes the disc masses")
    mae_from_s: float = _m(0.0, "MAE over samples from this time after the first sample", unit="s",
                           range=(0.0, 1e6))

    def __post_init__(self) -> None:
        if not self.estimators:
            raise ValueError("config key 'estimators' must name at least one estimator")
        if not self.lc_modes:
            raise ValueError("config key 'lc_modes' must name at least one Lc mode")


CONFIG = EstimateConfig


def estimator_model(config: EstimateConfig, robot, calibration=None) -> tuple[str, AnalyticModel]:
    """(law name, AnalyticModel): the calibrated E(β) and μ if given, else the preset's."""
    kwargs = {"friction": config.friction, "include_disc_mass": config.estimator_disc_mass,
              "routing": config.routing}
    if calibration is not None:
        return (f"calibrated-{config.calibrated_modulus}",
                calibration.model(robot, form=config.calibrated_modulus, **kwargs))
    law = paper_law(robot) if config.modulus == "auto" else config.modulus
    return law, AnalyticModel(robot, modulus=law, **kwargs)


def run_log(config: EstimateConfig, *, robot, log: MeasurementLog, source: str = "", calibration=None,
            seed: int = 0, progress=None) -> ScenarioResult:
    """Estimate → score (against the reference wrench, if any) → result, on one lab log."""
    modes = tuple(m for m in config.lc_modes if m != "oracle" or log.true_q is not None)
    if not modes:
        raise ValueError("lc_modes = ['oracle'] needs the true q columns (true_beta_rad, true_gamma_rad, "
                         "true_Lc_m); the log has none")
    law, model = estimator_model(config, robot, calibration)
    observers = build_observers(model, estimators=config.estimators, lc_modes=modes, q_source=config.q_source,
                                prior=PRIORS[config.prior],
                                efogm={"gain": config.kp, "velocity_cutoff_hz": config.velocity_cutoff_hz,
                                       "friction": config.estimator_friction})
    if progress:
        progress(0.0, f"{len(observers)} observers on {len(log)} samples")
    estimates = estimate(log, observers)
    t = log.time - log.time[0]
    q_measured = log.q_position if config.q_source == "position" else log.q_orientation
    series = {names.q(k, "measured"): q_measured[:, k] for k in range(3)}
    series.update({names.tension(j + 1, "measured"): log.tensions[:, j] for j in range(3)})
    if log.true_wrench is not None:
        series.update({names.force(ax, "true"): log.true_wrench[:, a] for a, ax in enumerate(AXES)})
    for key, out in estimates.items():
        series.update({names.force(ax, key.label): out.wrench[:, a] for a, ax in enumerate(AXES)})
    summary = {"robot": robot.name, "log": source, "n_samples": len(log), "duration_s": float(t[-1]),
               "estimator_modulus": law, "calibration": calibration.source if calibration else None,
               "routing": config.routing, "q_source": config.q_source, "prior": config.prior,
               "lc_modes": list(modes), "has_reference_wrench": log.true_wrench is not None}
    tables = {}
    if log.true_wrench is not None:
        window = t >= config.mae_from_s - 1e-9
        if not window.any():
            raise ValueError(f"config key 'mae_from_s' = {config.mae_from_s} s is after the log's end "
                             f"({float(t[-1])} s)")
        scores = score_forces(estimates, log.true_wrench[:, :3], window)
        mae: dict = {}
        for key, sc in scores.items():
            mae.setdefault(key.estimator, {})[key.lc_mode] = sc.as_dict()
        summary.update({"n_samples_mae": int(window.sum()), "mae_window_s": [float(t[window][0]), float(t[-1])],
                        "mae_N": mae})
        header = ["estimator", "lc_mode", "mae_x_N", "mae_y_N", "mae_z_N", "mae_norm_N"]
        tables["mae"] = (header, [[e, m, v["x"], v["y"], v["z"], v["norm"]] for e, ms in mae.items()
                                  for m, v in ms.items()])
    config_doc = {"scenario": config_to_dict(config), "robot": robot.name, "seed": seed}
    return ScenarioResult(name=COMMAND, config=config_doc, time=t, series=series, summary=summary, tables=tables)


def format_table(result: ScenarioResult) -> str:
    s = result.summary
    title = (f"estimate — {s['log']}: {s['n_samples']} samples over {s['duration_s']:.2f} s, {s['robot']}, "
             f"E law {s['estimator_modulus']}")
    if "mae_N" not in s:
        return title + "\n(no reference wrench in the log: estimates written, no MAE)"
    rows = [[e, m, v["x"], v["y"], v["z"], v["norm"]] for e, ms in s["mae_N"].items() for m, v in ms.items()]
    return format_text_table(["estimator", "Lc mode", "MAE Fx", "MAE Fy", "MAE Fz", "MAE |ΔF|"], rows,
                             title=title + " (MAE against the reference wrench, N)")


def add_arguments(parser) -> None:
    parser.add_argument("log", metavar="LOG", help="lab log, .csv or .parquet (schema: estimators.log_file, README)")
    parser.add_argument("--calibration", metavar="FILE",
                        help="calibration TOML (estimators.calibration): E(beta), mu and the gauge correction")
    add_common_arguments(parser, config_cls=CONFIG, default_robots=DEFAULT_ROBOTS)


def main(args) -> int:
    calibration = load_calibration(args.calibration) if args.calibration else None
    log = load_log(args.log, tension_correction=calibration.gauges.correct if calibration else None)
    source = Path(args.log).name

    def run(config, *, robot, seed=0, progress=None):
        return run_log(config, robot=robot, log=log, source=source, calibration=calibration, seed=seed,
                       progress=progress)

    execute(SimpleNamespace(COMMAND=COMMAND, CONFIG=CONFIG, DEFAULT_ROBOTS=DEFAULT_ROBOTS, run=run,
                            format_table=format_table), args)
    return 0


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
