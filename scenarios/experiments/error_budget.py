"""error-budget: where the force-sensing error comes from, source by source.

The x-push (with an unloading ramp, so hysteresis can show) is run on the *ideal* setup,
with each error source switched on alone, and with all of them together, over several
seeds. Ideal = the robot as drawn, linear NiTi twin, no friction, no lab noise, no gravity on the robot,
estimators on orientation-based q with the true Lc and a model that includes the disc
masses and routes the cables along chords (eq 5) as the twin does; what is left there is the inherent non-constant-curvature error. A source's
contribution = MAE(ideal + source) − MAE(ideal), per estimator, |ΔF| MAE in N. The
estimators are the push's defaults (IFS, EIFS, EFOGM, SAFE, SAFE-Fz0); the shape-aware
ones have no Lc mode and read their own ("shape") in every variant.

Sources (twin side or estimator side):
  axial_compression   estimators use constant Lc (nominal under the weight)
  niti_modulus        twin's superelastic NiTi fibre law (twin/niti.py) instead of the
                      linear twin; estimators keep the constant nominal Ea
  eq46_modulus        twin on the paper's fitted secant law eq 46 per joint instead
  hysteresis          the paper's loading/unloading hysteresis on top of eq 46 (its
                      contribution is counted against eq46_modulus alone)
  friction            capstan cable–disc friction (twin and EFOGM's Q_f)
  mocap_noise         σ 0.2 mm position, 5 mrad orientation
  gauge_noise         σ 0.01 N per tension gauge
  q_from_position     β, γ from the tip position (as the paper) instead of orientation
  gravity             gravity on the robot's own bodies (the model has none)
  disc_mass_ignored   estimators' model without the disc masses (as the paper)
  arc_routing         estimators' model routes the cables along arcs, ΔL = dβcosα (the
                      paper's eq 6–7) instead of the chords between discs (eq 5)
  as_built            the twin is an as-built robot and lab (models.as_built; one robot per
                      seed, drawn with that seed), the estimators keep the nominal preset
  calibration         estimators' E(β), μ and gauge correction from a hanging-weight
                      calibration (the file `calibration`, or identified on a separate run of
                      the variant's own twin, cached on disk) instead of the twin's true
                      parameters

Every run's as-built truth is in the summary under "as_built" (variant -> seed -> to_dict()).
Every other variant gives the estimators the parameters `estimator_params` (default
"true": the budget attributes the error to the sources above against exact parameters; the
`calibration` source and the `all` variant, the real robot, carry the calibration).
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import t as student_t

from scenarios.experiments import push_pipeline as push
from scenarios.experiments.pipeline import ObserverKey
from scenarios.experiments.estimator_params import PARAMS, corrected_log
from scenarios.experiments.push_pipeline import PushConfig
from scenarios.cli.common import entry_points, script_main
from scenarios.cli.pool import terminate, worker_pool
from scenarios.io import names
from scenarios.io.config import config_to_dict
from scenarios.io.results import ScenarioResult, format_text_table

__all__ = ["COMMAND", "CONFIG", "ErrorBudgetConfig", "SOURCES", "DEFAULT_ROBOTS", "run",
           "format_table", "add_arguments", "main"]

COMMAND = "error-budget"  # the ctwin sub-command (scenarios.cli.registry)

DEFAULT_ROBOTS = ("paper-7disc",)

_NO_NOISE = {"mocap_position_noise": 0.0, "mocap_orientation_noise": 0.0, "tension_noise": 0.0}
IDEAL = {"material": "linear", "hysteresis": False, "friction": False, "gravity_on_robot": False,
         "q_source": "orientation", "estimator_disc_mass": True, "modulus": "constant", "routing": "chord",
         "as_built": -1,
         **_NO_NOISE}
# source -> (overrides on the ideal push, Lc mode read, baseline variant of its contribution)
SOURCES = {
    "axial_compression": ({}, "constant", "ideal"),
    "niti_modulus": ({"material": "niti"}, "oracle", "ideal"),
    "eq46_modulus": ({"material": "eq46"}, "oracle", "ideal"),
    "hysteresis": ({"material": "eq46", "hysteresis": True}, "oracle", "eq46_modulus"),
    "friction": ({"friction": True}, "oracle", "ideal"),
    "mocap_noise": ({"mocap_position_noise": 0.2e-3, "mocap_orientation_noise": 5e-3}, "oracle", "ideal"),
    "gauge_noise": ({"tension_noise": 0.01}, "oracle", "ideal"),
    "q_from_position": ({"q_source": "position"}, "oracle", "ideal"),
    "gravity": ({"gravity_on_robot": True}, "oracle", "ideal"),
    "disc_mass_ignored": ({"estimator_disc_mass": False}, "oracle", "ideal"),
    "arc_routing": ({"routing": "arc"}, "oracle", "ideal"),
    "as_built": ({"as_built": 0}, "oracle", "ideal"),
    "calibration": ({"estimator_params": "calibrated"}, "oracle", "ideal"),
}


@dataclass(frozen=True)
class ErrorBudgetConfig:
    sources: tuple[str, ...] = field(default=tuple(SOURCES), metadata={
        "help": "error sources to switch on one at a time", "choices": tuple(SOURCES)})
    seeds: int = field(default=3, metadata={"range": (1, 100), "help": "seeds per noisy variant"})
    force_max_N: float = field(default=1.5, metadata={"range": (0.0, 20.0), "unit": "N"})
    ramp_s: float = field(default=5.0, metadata={"range": (0.05, 3600.0), "unit": "s",
                                                 "help": "loading (and unloading) ramp"})
    hold_s: float = field(default=1.0, metadata={"range": (0.0, 3600.0), "unit": "s"})
    unload: bool = field(default=True, metadata={"help": "ramp back to 0 (hysteresis shows only then)"})
    kp: float = field(default=12.0, metadata={"range": (1e-3, 1e4), "unit": "1/s"})
    estimator_params: str = field(default="true", metadata={
        "choices": PARAMS, "help": "estimators' parameters of every variant but 'calibration'"})
    calibration: str = field(default="", metadata={
        "help": "calibration TOML of the 'calibration' source (\"\": identified on a separate twin run)"})
    workers: int = field(default=0, metadata={"range": (0, 256), "help": "processes (0: all cores)"})


CONFIG = ErrorBudgetConfig


def _variants(config: ErrorBudgetConfig) -> dict[str, tuple[dict, str]]:
    """variant name -> (push overrides, Lc mode read)."""
    out = {"ideal": ({}, "oracle")}
    for name in config.sources:
        overrides, mode, baseline = SOURCES[name]
        if baseline != "ideal" and baseline not in out:  # e.g. hysteresis needs eq46_modulus
            out[baseline] = SOURCES[baseline][:2]
        out[name] = (overrides, mode)
    together = {}
    for name in config.sources:
        together.update(SOURCES[name][0])
    if "niti_modulus" in config.sources:   # all together = the real robot: the fibre law (own hysteresis)
        together.update(material="niti", hysteresis=False)
    modes = {SOURCES[n][1] for n in config.sources}
    out["all"] = (together, "constant" if "constant" in modes else "oracle")
    return out


def _mean_ci(values) -> dict:
    """mean, std (population), n and the 95 % confidence half-width of the mean, t·s/√n (s with
    n − 1; 0 for one value)."""
    v = np.asarray(values, dtype=float)
    half = float(student_t.ppf(0.975, len(v) - 1) * np.std(v, ddof=1) / np.sqrt(len(v))) if len(v) > 1 else 0.0
    return {"mean": float(np.mean(v)), "std": float(np.std(v)), "n": len(v), "ci95": half}


def _is_noisy(overrides: dict) -> bool:
    """Several seeds: lab noise, or an as-built robot (one drawn per seed)."""
    merged = {**IDEAL, **overrides}
    return (any(merged[k] > 0 for k in _NO_NOISE) or merged["as_built"] >= 0
            or merged.get("estimator_params") == "calibrated")


def _one(args):
    """Worker: one (variant, seed) run → ({estimator: {mode: |ΔF| MAE}}, {estimator: |ΔF|(t)}, t, as-built)."""
    push_kwargs, robot, seed, mode = args
    config = PushConfig(**push_kwargs)
    run = push.simulate(config, robot=robot, seed=seed)
    params = push.estimator_parameters(config, robot, run.material, seed)
    scores = push.score(run, push.estimate(corrected_log(run.log, params), push.observers(config, params.model)))
    mae: dict = {}
    for key, sc in scores.items():
        mae.setdefault(key.estimator, {})[key.lc_mode] = sc.mae_norm
    err = {e: np.linalg.norm(np.ascontiguousarray(scores[ObserverKey(e, _mode(m, mode))].error.T), axis=0)
           for e, m in mae.items()}
    return mae, err, run.t, run.as_built


def _mode(modes: dict, mode: str) -> str:
    """The Lc mode read for one estimator: ``mode``, or its only one (SAFE's "shape": no Lc)."""
    return mode if mode in modes else next(iter(modes))


def run(config: ErrorBudgetConfig, *, robot, seed: int = 0, progress=None) -> ScenarioResult:
    progress = progress or (lambda *_: None)
    base = {**IDEAL, "force_max_N": config.force_max_N, "ramp_s": config.ramp_s, "hold_s": config.hold_s,
            "unload": config.unload, "kp": config.kp, "simulate_model": False,
            "lc_modes": ("constant", "oracle"), "frame_interval_s": 100.0,
            "estimator_params": config.estimator_params, "calibration": config.calibration}
    variants = _variants(config)
    jobs, keys = [], []
    for name, (overrides, mode) in variants.items():
        seeds = range(seed, seed + config.seeds) if _is_noisy(overrides) else [seed]
        for s in seeds:
            kw = {**base, **overrides}
            if kw["as_built"] >= 0:       # one as-built robot per seed
                kw["as_built"] = s
            jobs.append((kw, robot, s, mode))
            keys.append((name, s))
    workers = config.workers or os.cpu_count() or 1
    results = []
    pool = worker_pool(min(workers, len(jobs)))  # workers end with this process (kill -9 included)
    try:
        for k, out in enumerate(pool.map(_one, jobs)):
            results.append(out)
            progress((k + 1) / len(jobs), f"{keys[k][0]} seed {keys[k][1]}")
    except BaseException:
        terminate(pool)  # Ctrl-C, a failed job: stop the others now
        raise
    pool.shutdown()

    estimators = list(results[0][0])
    mae: dict = {}
    for (name, _), (m, _, _, _) in zip(keys, results):
        mode = variants[name][1]
        for e in estimators:
            mae.setdefault(name, {}).setdefault(e, []).append(m[e][_mode(m[e], mode)])
    stats = {name: {e: _mean_ci(v) for e, v in per.items()} for name, per in mae.items()}
    contribution = {}
    for name in stats:
        if name != "ideal":
            ref = "ideal" if name == "all" else SOURCES[name][2]
            contribution[name] = {e: stats[name][e]["mean"] - stats[ref][e]["mean"] for e in estimators}

    # the variants settle for different times, so sample counts may differ by one
    n = min(len(r[2]) for r in results)
    t = results[0][2][:n]
    series = {}
    for (name, s), (_, err, _, _) in zip(keys, results):
        if s == seed:
            for e in estimators:
                series[names.error_norm(e, name)] = err[e][:n]
    header = ["variant", "Lc mode"] + [f"{e} MAE" for e in estimators] + [f"{e} contrib" for e in estimators]
    rows = []
    for name in stats:
        row = [name, variants[name][1]]
        row += [f"{stats[name][e]['mean']:.4f} ± {stats[name][e]['ci95']:.4f}" for e in estimators]
        row += [None if name == "ideal" else contribution[name][e] for e in estimators]
        rows.append(row)
    truth: dict = {}   # variant -> seed -> the as-built robot's truth (as-built variants only)
    for (name, s), out in zip(keys, results):
        if out[3]["seed"] is not None:
            truth.setdefault(name, {})[str(s)] = out[3]
    summary = {"robot": robot.name, "ideal": IDEAL, "sources": {n: SOURCES[n][0] for n in config.sources},
               "mae_norm_N": stats, "contribution_N": contribution, "seeds": config.seeds,
               "as_built": truth, "estimator_params": config.estimator_params, "calibration": config.calibration}
    return ScenarioResult(name="error-budget", config={"scenario": config_to_dict(config), "robot": robot.name,
                                                       "seed": seed},
                          time=t, series=series, summary=summary, tables={"budget": (header, rows)})


def format_table(result: ScenarioResult) -> str:
    header, rows = result.tables["budget"]
    title = (f"error budget — {result.summary['robot']}: |ΔF| MAE (N), mean ± 95 % CI over seeds; "
             "contribution = MAE − MAE(baseline)")
    notes = ["baseline is 'ideal', except hysteresis (counted against eq46_modulus)",
             "ideal = robot as drawn, linear twin, no friction/noise/gravity, q from orientation, true Lc, disc masses and "
             "chord routing modelled",
             "SAFE, SAFE-Fz0 (shape-aware) read their own mode 'shape' in every variant: they use no Lc, "
             "no q, no mass matrix and no cable routing of the CC model"]
    return format_text_table(header, rows, title=title, notes=notes)


add_arguments, main = entry_points(__name__)


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
