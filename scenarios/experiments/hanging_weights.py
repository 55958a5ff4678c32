"""hanging-weights (paper Fig 2): calibration weights on one cable, beta measured vs models.

For each weight (default 100-1500 g in 100 g steps on cable 1, the others unloaded) the
twin carries that physical hanging mass, settles, and its lab samples the tip for a short
window. Reported per weight: beta as the paper measured it (from the noisy mocap tip
position, q_from_tip_position), the true beta, the analytic model's static beta with
constant E and with the paper's modulus correction (eq 44 for 3 discs as in Fig 2a; eq 46
for 7 discs, which Fig 2b does not use: the paper plots constant E only there), the
identified formula beta = G(0) m g (eq 42 / 43), and whether beta <= 0.2 n (eq 6 validity).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np

from estimators import MeasurementLog
from estimators.analytic_model import AnalyticModel
from scenarios.cli.common import entry_points, script_main
from scenarios.experiments.lab import step_times, to_log
from scenarios.experiments.pipeline import validity_warnings
from scenarios.io import names
from scenarios.io.config import config_to_dict
from scenarios.io.recording import stream_frame
from scenarios.io.results import Frame, ScenarioResult, format_text_table
from twin import Twin

__all__ = ["COMMAND", "CONFIG", "HangingWeightsConfig", "DEFAULT_ROBOTS", "PAPER_DC_GAIN",
           "WeightStep", "load_sequence", "simulate", "model_betas", "score", "to_result", "run",
           "format_table", "add_arguments", "main"]

COMMAND = "hanging-weights"  # the ctwin sub-command (scenarios.cli.registry)

DEFAULT_ROBOTS = ("paper-3disc", "paper-7disc")

# eq 42 / 43: G(0) = K / ωn², rad/N, keyed by the number of discs of the paper's robots
PAPER_DC_GAIN = {3: 32.0 / 30.456**2, 7: 79.126 / 47.892**2}
# the correction the paper pairs with each robot ("auto")
_AUTO_CORRECTION = {3: "eq44", 7: "eq46"}


@dataclass(frozen=True)
class HangingWeightsConfig:
    weights_g: tuple[float, ...] = field(
        default=tuple(float(w) for w in range(100, 1501, 100)),
        metadata={"range": (1.0, 10000.0), "unit": "g", "help": "calibration weights, in order"})
    cable: int = field(default=1, metadata={"range": (1, 3), "help": "cable carrying the weights"})
    unload: bool = field(default=False, metadata={"help": "also take the weights off again, in reverse"})
    material: str = field(default="linear", metadata={
        "choices": ("linear", "niti", "eq44", "eq45", "eq46", "auto"),
        "help": "twin NiTi bending law (auto: niti, the superelastic fibre law)"})
    hysteresis: bool = field(default=False, metadata={"help": "twin loading/unloading hysteresis"})
    friction: bool = field(default=False, metadata={"help": "twin cable-disc friction"})
    correction: str = field(default="auto", metadata={
        "choices": ("auto", "eq44", "eq45", "eq46"),
        "help": "analytic modulus correction beside constant E (auto: eq44 / eq46 by disc count)"})
    measure_s: float = field(default=0.5, metadata={"range": (0.01, 60.0), "unit": "s",
                                                    "help": "mocap averaging window per weight"})
    mocap_rate: float = field(default=120.0, metadata={"range": (1.0, 1000.0), "unit": "Hz"})
    settle_tol: float = field(default=1e-7, metadata={"range": (1e-12, 1e-2), "unit": "m/s",
                                                      "help": "at rest when every point moves slower"})
    settle_max_s: float = field(default=30.0, metadata={"range": (0.1, 1000.0), "unit": "s"})


    def __post_init__(self) -> None:
        if not self.weights_g:
            raise ValueError("config key 'weights_g' must list at least one weight (g)")
        if self.measure_s * self.mocap_rate < 1:
            raise ValueError(f"config keys 'measure_s' = {self.measure_s} s and 'mocap_rate' = "
                             f"{self.mocap_rate} Hz give no mocap sample per weight: need measure_s·mocap_rate >= 1")


CONFIG = HangingWeightsConfig


def _auto(value: str, robot, table: dict) -> str:
    if value != "auto":
        return value
    return table.get(robot.n_discs, "eq44" if robot.n_discs <= 4 else "eq46")


def _slope(force: np.ndarray, beta: np.ndarray) -> float:
    """Least-squares slope through the origin, rad/N: Σ βF / Σ F²."""
    return float(np.sum(beta * force) / np.sum(force**2))


@dataclass
class WeightStep:
    """One calibration weight at rest (the simulate stage's output per weight).

    Attributes:
        weight_g: g.  phase: "loading" or "unloading".  force_N: N, the weight's pull m·g.
        log: the lab's samples over ``measure_s`` at rest.  frame: 3D snapshot at the end.
        timestep: s, the twin's step (the written times lie on its grid).
    """

    weight_g: float
    phase: str
    force_N: float
    log: MeasurementLog
    frame: Frame
    timestep: float


def load_sequence(config: HangingWeightsConfig) -> list[tuple[float, str]]:
    """(weight g, phase) in order: the weights, then (``unload``) back down."""
    loads = list(config.weights_g)
    phases = ["loading"] * len(loads)
    if config.unload:
        back = loads[-2::-1]
        loads, phases = loads + back, phases + ["unloading"] * len(back)
    return list(zip(loads, phases))


def simulate(config: HangingWeightsConfig, *, robot, seed: int, material: str,
             progress=None) -> tuple[list[WeightStep], float]:
    """Hang each weight on the twin, settle, sample: ([WeightStep], gravity m/s²)."""
    progress = progress or (lambda *_: None)
    twin = Twin.from_robot(robot, material=material, hysteresis=config.hysteresis,
                           friction=config.friction, mocap_rate=config.mocap_rate, seed=seed)
    g = float(-twin.model.opt.gravity[2])
    j = config.cable - 1
    sequence = load_sequence(config)
    steps = []
    for k, (w_g, phase) in enumerate(sequence):
        masses = np.zeros(3)
        masses[j] = w_g / 1000.0
        twin.set_hanging_masses(masses)
        twin.settle(tol=config.settle_tol, max_time=config.settle_max_s)
        log = to_log(twin.run(config.measure_s))
        frame = Frame.from_twin(twin)
        stream_frame(frame)
        steps.append(WeightStep(weight_g=w_g, phase=phase, force_N=masses[j] * g, log=log,
                                frame=frame, timestep=float(twin.model.opt.timestep)))
        progress((k + 1) / len(sequence),
                 f"{w_g:g} g ({phase}): beta true {float(np.mean(log.true_q[:, 0])):.4f} rad")
    return steps, g


def model_betas(config: HangingWeightsConfig, robot, law: str, g: float, steps) -> list[dict[str, float]]:
    """The analytic model's static β (rad) per weight: {"constant": …, law: …}.

    Path-independent (the solver's default start, not continuation: the printed eq 44-46
    laws jump, so a continued solve could stay on another branch).
    """
    models = {"constant": AnalyticModel(robot, modulus="constant", gravity=g),
              law: AnalyticModel(robot, modulus=law, gravity=g)}
    out = []
    for step in steps:
        tension = np.zeros(3)
        tension[config.cable - 1] = step.force_N
        out.append({name: float(model.solve_static(tension)[0]) for name, model in models.items()})
    return out


TABLE_HEADER = ("weight_g", "F_N", "beta_measured_rad", "beta_measured_std_rad", "beta_true_rad",
                "beta_model_constE_rad", "beta_model_{law}_rad", "beta_formula_rad", "within_validity", "phase")


def score(steps, betas, *, law: str, gain: float | None, limit: float) -> tuple[list[str], list[list]]:
    """The β-vs-weight table: header and one row per weight (mocap mean ± std, true, models, formula)."""
    rows = []
    for step, beta_model in zip(steps, betas):
        meas, b_true = step.log.q_position[:, 0], float(np.mean(step.log.true_q[:, 0]))
        rows.append([step.weight_g, step.force_N, float(np.mean(meas)), float(np.std(meas)), b_true,
                     beta_model["constant"], beta_model[law],
                     None if gain is None else gain * step.force_N, bool(b_true <= limit), step.phase])
    return [h.format(law=law) for h in TABLE_HEADER], rows


def _summary(header, rows, *, robot, config, material, law, g, gain, limit) -> dict:
    arr = {h: np.array([r[i] for r in rows], dtype=object) for i, h in enumerate(header)}
    load_valid = np.array([r[9] == "loading" and r[8] for r in rows])
    force = arr["F_N"].astype(float)
    slopes = {}
    if np.any(load_valid):
        for key, h in (("twin_measured", "beta_measured_rad"), ("twin_true", "beta_true_rad"),
                       ("model_constant", "beta_model_constE_rad"),
                       (f"model_{law}", f"beta_model_{law}_rad")):
            slopes[key] = _slope(force[load_valid], arr[h][load_valid].astype(float))
    b_true = arr["beta_true_rad"].astype(float)
    b_const = arr["beta_model_constE_rad"].astype(float)
    b_corr = arr[f"beta_model_{law}_rad"].astype(float)
    rel = lambda a, b: float(np.max(np.abs(a - b) / np.abs(b)))  # noqa: E731
    return {
        "robot": robot.name, "cable": config.cable, "twin_material": material,
        "correction_law": law, "gravity_m_s2": g, "validity_beta_rad": limit,
        "paper_dc_gain_rad_per_N": gain,
        "slope_rad_per_N": slopes,
        "max_rel_error_within_validity": {} if not np.any(load_valid) else {
            "true_vs_model_constant": rel(b_true[load_valid], b_const[load_valid]),
            f"true_vs_model_{law}": rel(b_true[load_valid], b_corr[load_valid]),
        },
        "max_rel_error_all": {"true_vs_model_constant": rel(b_true, b_const),
                              f"true_vs_model_{law}": rel(b_true, b_corr)},
        "n_beyond_validity": int(np.sum(~arr["within_validity"].astype(bool))),
    }


def to_result(config: HangingWeightsConfig, *, robot, seed: int, material: str, law: str, g: float,
              steps, betas, table) -> ScenarioResult:
    """Series per weight window (named by ``scenarios.io.names``), frames, summary, table."""
    gain = PAPER_DC_GAIN.get(robot.n_discs)
    j = config.cable - 1
    cols: dict[str, list] = {}
    for step, beta_model in zip(steps, betas):
        log, n = step.log, len(step.log)
        per = {}
        for i in range(3):
            per[names.q(i, "measured")], per[names.q(i, "true")] = log.q_position[:, i], log.true_q[:, i]
        per[names.tension(config.cable, "measured")] = log.tensions[:, j]
        per[names.tension(config.cable, "true")] = log.true_tensions[:, j]
        per[names.q("beta", "model_constant")] = np.full(n, beta_model["constant"])
        per[names.q("beta", f"model_{law}")] = np.full(n, beta_model[law])
        if gain is not None:
            per[names.q("beta", "formula")] = np.full(n, gain * step.force_N)
        for key, v in per.items():
            cols.setdefault(key, []).append(v)
    header, rows = table
    summary = _summary(header, rows, robot=robot, config=config, material=material, law=law, g=g,
                       gain=gain, limit=robot.validity_beta)
    return ScenarioResult(
        name="hanging-weights",
        config={"scenario": config_to_dict(config), "robot": robot.name, "seed": seed},
        time=np.concatenate([step_times(step.log.time, step.timestep) for step in steps]),
        series={k: np.concatenate(v) for k, v in cols.items()}, frames=[step.frame for step in steps],
        summary=summary, tables={"beta_vs_weight": (header, rows)},
        warnings=validity_warnings(robot, np.concatenate([step.log.true_q[:, 0] for step in steps])))


def run(config: HangingWeightsConfig, *, robot, seed: int = 0, progress=None) -> ScenarioResult:
    """Run the calibration-weight experiment on one robot: simulate → model β → score → result."""
    material = "niti" if config.material == "auto" else config.material
    law = _auto(config.correction, robot, _AUTO_CORRECTION)
    steps, g = simulate(config, robot=robot, seed=seed, material=material, progress=progress)
    betas = model_betas(config, robot, law, g, steps)
    table = score(steps, betas, law=law, gain=PAPER_DC_GAIN.get(robot.n_discs), limit=robot.validity_beta)
    return to_result(config, robot=robot, seed=seed, material=material, law=law, g=g, steps=steps,
                     betas=betas, table=table)


def format_table(result: ScenarioResult) -> str:
    header, rows = result.tables["beta_vs_weight"]
    s = result.summary
    law = s["correction_law"]
    show = ["weight_g", "beta_measured_rad", "beta_true_rad", "beta_model_constE_rad",
            f"beta_model_{law}_rad", "beta_formula_rad", "within_validity", "phase"]
    idx = [header.index(h) for h in show]
    labels = ["weight g", "β mocap", "β true", "β const E", f"β {law}", "β formula", "β≤0.2n", "phase"]
    body = [[r[i] for i in idx] for r in rows]
    body = [[f"{r[0]:g}"] + r[1:6] + ["yes" if r[6] else "NO *"] + r[7:] for r in body]
    notes = [f"{'* beyond' if s['n_beyond_validity'] else 'all within'} the validity limit "
             f"β ≤ 0.2n = {s['validity_beta_rad']:.2f} rad (eq 6)"]
    if s["slope_rad_per_N"]:
        notes.append("slope β/F1 within validity (rad/N): " + ", ".join(
            f"{k} {v:.5f}" for k, v in s["slope_rad_per_N"].items()))
    if s["paper_dc_gain_rad_per_N"] is not None:
        notes.append(f"paper formula (eq 42/43): β = {s['paper_dc_gain_rad_per_N']:.5f} rad/N · F1")
    title = (f"hanging weights (Fig 2) — {s['robot']}, cable {s['cable']}, "
             f"twin material {s['twin_material']}")
    return format_text_table(labels, body, title=title, notes=notes)


add_arguments, main = entry_points(__name__)


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
