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

from .results import Frame, ScenarioResult, format_text_table
from .scenario_cli import entry_points, script_main

__all__ = ["CONFIG", "HangingWeightsConfig", "DEFAULT_ROBOTS", "PAPER_DC_GAIN", "run",
           "format_table", "add_arguments", "main"]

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


def run(config: HangingWeightsConfig, *, robot, seed: int = 0, progress=None) -> ScenarioResult:
    """Run the calibration-weight experiment on one robot (see the module doc)."""
    from estimators.analytic_model import AnalyticModel
    from twin import Twin

    progress = progress or (lambda *_: None)
    material = "niti" if config.material == "auto" else config.material
    law = _auto(config.correction, robot, _AUTO_CORRECTION)
    twin = Twin.from_robot(robot, material=material, hysteresis=config.hysteresis,
                           friction=config.friction, mocap_rate=config.mocap_rate, seed=seed)
    g = float(-twin.model.opt.gravity[2])
    j = config.cable - 1
    models = {"constant": AnalyticModel(robot, modulus="constant", gravity=g),
              law: AnalyticModel(robot, modulus=law, gravity=g)}
    gain = PAPER_DC_GAIN.get(robot.n_discs)
    loads = list(config.weights_g)
    phases = ["loading"] * len(loads)
    if config.unload:
        back = loads[-2::-1]
        loads, phases = loads + back, phases + ["unloading"] * len(back)
    limit = robot.validity_beta

    cols: dict[str, list] = {}
    rows, frames = [], []
    for k, (w_g, phase) in enumerate(zip(loads, phases)):
        masses = np.zeros(3)
        masses[j] = w_g / 1000.0
        twin.set_hanging_masses(masses)
        twin.settle(tol=config.settle_tol, max_time=config.settle_max_s)
        samples = twin.run(config.measure_s)
        frames.append(Frame.from_twin(twin))
        force = masses[j] * g                      # N, the weight's pull on cable j at rest
        tension = np.zeros(3)
        tension[j] = force
        # the model's static map β(F1), path-independent (its default start, not continuation:
        # the printed eq 44-46 laws jump, so a continued solve could stay on another branch)
        beta_model = {name: float(model.solve_static(tension)[0]) for name, model in models.items()}
        meas = np.array([s.q_position for s in samples])
        true = np.array([s.truth.q for s in samples])
        per = {
            "q/beta/measured": meas[:, 0], "q/beta/true": true[:, 0],
            "q/gamma/measured": meas[:, 1], "q/gamma/true": true[:, 1],
            "q/Lc/measured": meas[:, 2], "q/Lc/true": true[:, 2],
            f"tension/{config.cable}/measured": np.array([s.tensions[j] for s in samples]),
            f"tension/{config.cable}/true": np.array([s.truth.tensions[j] for s in samples]),
            "q/beta/model_constant": np.full(len(samples), beta_model["constant"]),
            f"q/beta/model_{law}": np.full(len(samples), beta_model[law]),
        }
        if gain is not None:
            per["q/beta/formula"] = np.full(len(samples), gain * force)
        per["time"] = np.array([s.time for s in samples])
        for key, v in per.items():
            cols.setdefault(key, []).append(v)
        b_true = float(np.mean(true[:, 0]))
        rows.append([w_g, force, float(np.mean(meas[:, 0])), float(np.std(meas[:, 0])), b_true,
                     beta_model["constant"], beta_model[law],
                     None if gain is None else gain * force, bool(b_true <= limit), phase])
        progress((k + 1) / len(loads), f"{w_g:g} g ({phase}): beta true {b_true:.4f} rad")

    header = ["weight_g", "F_N", "beta_measured_rad", "beta_measured_std_rad", "beta_true_rad",
              "beta_model_constE_rad", f"beta_model_{law}_rad", "beta_formula_rad",
              "within_validity", "phase"]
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
    summary = {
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
    time = np.concatenate(cols.pop("time"))
    series = {k: np.concatenate(v) for k, v in cols.items()}
    from .config import config_to_dict

    return ScenarioResult(
        name="hanging-weights",
        config={"scenario": config_to_dict(config), "robot": robot.name, "seed": seed},
        time=time, series=series, frames=frames, summary=summary,
        tables={"beta_vs_weight": (header, rows)})


def format_table(result: ScenarioResult) -> str:
    header, rows = result.tables["beta_vs_weight"]
    s = result.summary
    law = s["correction_law"]
    show = ["weight_g", "beta_measured_rad", "beta_true_rad", "beta_model_constE_rad",
            f"beta_model_{law}_rad", "beta_formula_rad", "within_validity", "phase"]
    idx = [header.index(h) for h in show]
    names = ["weight g", "β mocap", "β true", "β const E", f"β {law}", "β formula", "β≤0.2n", "phase"]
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
    return format_text_table(names, body, title=title, notes=notes)


add_arguments, main = entry_points(__name__)


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
