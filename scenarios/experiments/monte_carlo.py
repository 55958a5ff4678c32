"""monte-carlo: the force-error distribution a lab should expect, over N as-built robots.

Robot i = 0 … N−1 is the as-built robot drawn with seed ``as_built + i`` (``models.as_built``;
``as_built = -1``: every robot as drawn, only the noise differs) with its lab noise seeded
``seed + i``. Each robot is calibrated like a lab would do it: the ``calibrate`` hanging-weight
protocol on a *separate* twin of the same as-built robot (noise seed
``CALIBRATION_SEED_OFFSET + seed + i``), its calibration TOML read back by the estimators
(``estimator_params = calibrated``), then the x-push (every x-push key passes through: ramp_s,
lc_modes, estimators …). Robots run in parallel worker processes that end with this one.

Reported per estimator × Lc mode, for the MAE of Fx and of |ΔF| over the N robots: mean,
median, 5 % and 95 % quantiles, and the 95 % confidence interval of the mean by a percentile
bootstrap (``bootstrap`` resamples of the N robots, seeded with ``seed``): same seed, same
numbers. Written: summary.json, ``table_distribution.csv`` (the statistics),
``table_robots.csv`` (every robot's MAE and its calibrated E(0), μ beside the true ones) and
each robot's ``calibration-robot-<i>.toml``.

Bounded work: at most 64 robots (config key ``robots``); each costs one calibration (3 cables ×
29 weight levels, each settled) and one x-push, a few minutes on one core.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scenarios.cli.common import entry_points, script_main
from scenarios.cli.pool import terminate, worker_pool
from scenarios.experiments import calibrate
from scenarios.experiments import push_pipeline as push
from scenarios.experiments.estimator_params import CALIBRATION_SEED_OFFSET, PARAMS, corrected_log
from scenarios.experiments.materials import twin_material
from scenarios.experiments.x_push import XPushConfig
from scenarios.io.config import config_to_dict
from scenarios.io.results import ScenarioResult, format_text_table

__all__ = ["COMMAND", "CONFIG", "MonteCarloConfig", "DEFAULT_ROBOTS", "MAX_ROBOTS", "distribution", "run",
           "format_table", "add_arguments", "main"]

COMMAND = "monte-carlo"  # the ctwin sub-command (scenarios.cli.registry)
DEFAULT_ROBOTS = ("paper-7disc",)
MAX_ROBOTS = 64
METRICS = ("x", "norm")  # MAE of Fx and of |ΔF|


@dataclass(frozen=True)
class MonteCarloConfig(XPushConfig):
    """The x-push config (every key passes through) plus the Monte-Carlo keys."""

    robots: int = field(default=8, metadata={"range": (1, MAX_ROBOTS), "help": "as-built robots N (bounded: "
                                             f"at most {MAX_ROBOTS}; each one calibration + one x-push)"})
    bootstrap: int = field(default=2000, metadata={"range": (100, 100000),
                                                   "help": "bootstrap resamples of the robots (CI of the mean)"})
    calibration_weights_g: tuple[float, ...] = field(
        default=calibrate.CalibrateConfig().weights_g,
        metadata={"range": (1.0, 5000.0), "unit": "g", "help": "each robot's calibration weights (ctwin calibrate)"})
    workers: int = field(default=0, metadata={"range": (0, 256), "help": "processes (0: all cores)"})
    estimator_params: str = field(default="calibrated", metadata={
        "choices": PARAMS, "help": "estimators' parameters: calibrated (each robot's own calibration run), "
                                   "nominal or true (attribution)"})
    simulate_model: bool = field(default=False, metadata={"help": "run the analytic model's simulation alongside"})
    frame_interval_s: float = field(default=100.0, metadata={"range": (0.001, 100.0), "unit": "s",
                                                             "help": "3D snapshot interval (none written)"})

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.calibration:
            raise ValueError(f"config key 'calibration' = {self.calibration!r}: the Monte-Carlo calibrates every "
                             "robot on its own separate run; leave it \"\"")
        try:
            calibrate.CalibrateConfig(weights_g=self.calibration_weights_g)
        except ValueError as exc:
            raise ValueError(f"config key 'calibration_weights_g': {exc}") from None


CONFIG = MonteCarloConfig


def _push_config(config: MonteCarloConfig, as_built: int, calibration_file: str) -> push.PushConfig:
    keys = {f.name for f in dataclasses.fields(push.PushConfig)}
    kw = {k: v for k, v in dataclasses.asdict(config).items() if k in keys}
    return push.PushConfig(**{**kw, "as_built": as_built, "calibration": calibration_file})


def _one(args) -> dict:
    """Worker: robot i → its calibration, x-push MAE and truth (module doc)."""
    config, robot, i, seed = args
    built = -1 if config.as_built < 0 else config.as_built + i
    material = twin_material(config.material, robot)
    out = {"robot": i, "as_built_seed": built, "seed": seed}
    with tempfile.TemporaryDirectory() as tmp:
        cal_file, cal = "", None
        if config.estimator_params == "calibrated":
            cal_config = calibrate.CalibrateConfig(material=config.material, friction=config.friction,
                                                   routing=config.routing, as_built=built,
                                                   weights_g=config.calibration_weights_g,
                                                   mocap_rate=config.mocap_rate,
                                                   mocap_position_noise=config.mocap_position_noise,
                                                   mocap_orientation_noise=config.mocap_orientation_noise,
                                                   tension_noise=config.tension_noise)
            _, _, cal, _ = calibrate.identify(cal_config, robot=robot, seed=CALIBRATION_SEED_OFFSET + seed)
            cal_file = str(Path(tmp) / "calibration.toml")
            Path(cal_file).write_text(cal.to_toml())
            out["calibration_toml"] = cal.to_toml()
        pc = _push_config(config, built, cal_file)
        run = push.simulate(pc, robot=robot, seed=seed)
        params = push.estimator_parameters(pc, robot, material, seed)
    scores = push.score(run, push.estimate(corrected_log(run.log, params), push.observers(pc, params.model)))
    out["mae_N"] = {}
    for key, sc in scores.items():
        out["mae_N"].setdefault(key.estimator, {})[key.lc_mode] = {m: sc.as_dict()[m] for m in METRICS}
    out["true"] = {"youngs_modulus_Pa": run.as_built["robot"]["backbone_youngs_modulus"]["as_built"],
                   "friction_coefficient": float(robot.friction_coefficient)}  # μ is not drawn as built
    out["calibrated"] = ({"youngs_modulus_Pa": float(cal.modulus(0.0)), "friction_coefficient":
                          float(cal.friction_coefficient)} if cal is not None else {})
    out["as_built"] = run.as_built
    return out


def distribution(values, *, resamples: int, rng: np.random.Generator) -> dict:
    """mean, median, p5, p95 of ``values`` (N,) and the percentile-bootstrap 95 % CI of the mean
    (``resamples`` resamples of N with replacement drawn from ``rng``); N = 1 gives a zero-width CI."""
    v = np.asarray(values, dtype=float)
    means = v[rng.integers(0, len(v), size=(resamples, len(v)))].mean(axis=1)
    lo, hi = np.percentile(means, [2.5, 97.5])
    return {"n": len(v), "mean": float(v.mean()), "median": float(np.median(v)),
            "p5": float(np.percentile(v, 5)), "p95": float(np.percentile(v, 95)),
            "ci95_low": float(lo), "ci95_high": float(hi)}


def run(config: MonteCarloConfig, *, robot, seed: int = 0, progress=None) -> ScenarioResult:
    """N calibrated as-built robots × x-push (module doc)."""
    progress = progress or (lambda *_: None)
    jobs = [(config, robot, i, seed + i) for i in range(config.robots)]
    workers = min(config.workers or os.cpu_count() or 1, len(jobs))
    results = []
    pool = worker_pool(workers)  # workers end with this process (kill -9 included)
    try:
        for k, out in enumerate(pool.map(_one, jobs)):
            results.append(out)
            progress((k + 1) / len(jobs), f"robot {k} done")
    except BaseException:
        terminate(pool)  # Ctrl-C, a failed robot: stop the others now
        raise
    pool.shutdown()

    rng = np.random.default_rng(seed)
    stats: dict = {}
    rows = []
    for est, modes in results[0]["mae_N"].items():
        for mode in modes:
            for metric in METRICS:
                d = distribution([r["mae_N"][est][mode][metric] for r in results], resamples=config.bootstrap,
                                 rng=rng)
                stats.setdefault(est, {}).setdefault(mode, {})[metric] = d
                rows.append([est, mode, metric, d["n"], d["mean"], d["median"], d["p5"], d["p95"],
                             d["ci95_low"], d["ci95_high"]])
    header = ["estimator", "lc_mode", "metric", "n", "mean_N", "median_N", "p5_N", "p95_N", "ci95_low_N",
              "ci95_high_N"]
    robot_header = ["robot", "as_built_seed", "seed", "E0_calibrated_Pa", "E_true_Pa", "mu_calibrated", "mu_true"]
    keys = [(e, m) for e, modes in results[0]["mae_N"].items() for m in modes]
    robot_header += [f"{e}.{m}.mae_{metric}_N" for e, m in keys for metric in METRICS]
    robot_rows = [[r["robot"], r["as_built_seed"], r["seed"], r["calibrated"].get("youngs_modulus_Pa"),
                   r["true"]["youngs_modulus_Pa"], r["calibrated"].get("friction_coefficient"),
                   r["true"]["friction_coefficient"]]
                  + [r["mae_N"][e][m][metric] for e, m in keys for metric in METRICS] for r in results]
    summary = {"robot": robot.name, "robots": config.robots, "bootstrap": config.bootstrap,
               "estimator_params": config.estimator_params, "ramp_s": config.ramp_s, "q_source": config.q_source,
               "mae_distribution_N": stats,
               "per_robot": [{k: r[k] for k in ("robot", "as_built_seed", "seed", "mae_N", "calibrated", "true")}
                             for r in results],
               "as_built": {str(r["robot"]): r["as_built"] for r in results}}
    attachments = {f"calibration-robot-{r['robot']}.toml": r["calibration_toml"]
                   for r in results if "calibration_toml" in r}
    return ScenarioResult(name=COMMAND, config={"scenario": config_to_dict(config), "robot": robot.name,
                                                "seed": seed},
                          time=np.arange(len(results), dtype=float), summary=summary,
                          tables={"distribution": (header, rows), "robots": (robot_header, robot_rows)},
                          attachments=attachments)


def format_table(result: ScenarioResult) -> str:
    s = result.summary
    header = ["estimator", "Lc mode", "Fx mean", "median", "5-95 %", "95 % CI of mean", "|ΔF| mean", "95 % CI"]
    rows = []
    for est, modes in s["mae_distribution_N"].items():
        for mode, d in modes.items():
            x, n = d["x"], d["norm"]
            rows.append([est, mode, x["mean"], x["median"], f"{x['p5']:.4f}-{x['p95']:.4f}",
                         f"{x['ci95_low']:.4f}-{x['ci95_high']:.4f}", n["mean"],
                         f"{n['ci95_low']:.4f}-{n['ci95_high']:.4f}"])
    title = (f"monte-carlo — {s['robot']}, {s['robots']} as-built robots, {s['estimator_params']} parameters, "
             f"x-push ramp {s['ramp_s']:g} s, q from {s['q_source']} (MAE in N over robots)")
    notes = [f"CI: percentile bootstrap of the mean, {s['bootstrap']} resamples, seeded"]
    if s["estimator_params"] == "calibrated":
        notes.append("each robot: its own hanging-weight calibration on a separate twin (same as-built robot, "
                     "other noise)")
    return format_text_table(header, rows, title=title, notes=notes)


add_arguments, main = entry_points(__name__)


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
