"""x-push (paper Fig 4–6, the main job): 7-disc robot, 500 g on cable 1, push along +X.

The twin settles under the weight; a horizontal force along +X at the end-disc centre is
ramped slowly 0 → 1.5 N (profile configurable, optional unloading). IFS, EIFS and EFOGM
(Kp = 12, the paper's prior Fy = 0 and no moments) run at the mocap rate with every Lc
mode, and the shape-aware SAFE (Fz free) and SAFE-Fz0 (IFS's prior Fz = 0) beside them, on
parameters calibrated on a separate hanging-weight run of the same as-built robot (cached on
disk; scenarios.experiments.estimator_params); IFS, EIFS and EFOGM run again with the twin's
true parameters for attribution. The analytic model's dynamic simulation runs alongside.
Printed: the mean absolute
error per estimator × Lc mode (Fx, Fy, Fz, |ΔF|) beside the paper's (EIFS 0.1903 /
0.0866 N, EFOGM 0.1908 / 0.0293 N with constant / real-time Lc).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

from scenarios.experiments.push_pipeline import PushConfig, run_push, save_lab_log
from scenarios.cli.common import entry_points, script_main
from scenarios.io.results import ScenarioResult, format_text_table

__all__ = ["COMMAND", "CONFIG", "XPushConfig", "DEFAULT_ROBOTS", "PAPER_MAE_N", "run", "save_lab_log",
           "format_table", "add_arguments", "main"]

COMMAND = "x-push"  # the ctwin sub-command (scenarios.cli.registry)

DEFAULT_ROBOTS = ("paper-7disc",)
# §4.2: MAE of the force estimate, N; the paper's "real-time Lc" came from its dynamic
# model fed with the measured tensions and the known push: the `simulated` mode here
PAPER_MAE_N = {"EIFS": {"constant": 0.1903, "real-time": 0.0866},
               "EFOGM": {"constant": 0.1908, "real-time": 0.0293}}


@dataclass(frozen=True)
class XPushConfig(PushConfig):
    """The push config with the paper's x-push defaults (direction +X, prior "paper")."""


CONFIG = XPushConfig


def run(config: XPushConfig, *, robot, seed: int = 0, progress=None) -> ScenarioResult:
    result = run_push(config, robot=robot, seed=seed, progress=progress, name="x-push")
    result.summary["paper_mae_N"] = PAPER_MAE_N
    return result


def format_table(result: ScenarioResult) -> str:
    s = result.summary
    attribution = s.get("mae_attribution_N")
    header = ["estimator", "Lc mode", "MAE Fx", "paper", "MAE Fy", "MAE Fz", "MAE |ΔF|"]
    if attribution:
        header += [f"Fx ({attribution['params']})", f"|ΔF| ({attribution['params']})"]
    rows = []
    for est, modes in s["mae_N"].items():
        for mode, v in modes.items():
            paper = s.get("paper_mae_N", {}).get(est, {})
            ref = {"constant": paper.get("constant"), "simulated": paper.get("real-time")}.get(mode)
            label = mode + " *" if mode in s.get("lc_modes_using_known_push", ()) else mode
            rows.append([est, label, v["x"], ref, v["y"], v["z"], v["norm"]])
            if attribution:
                other = attribution["mae_N"].get(est, {}).get(mode)
                rows[-1] += [other["x"], other["norm"]] if other else [None, None]
    params = s.get("estimator_params", {})
    title = (f"{result.name} — {s['robot']}, push {s['peak_force_N']:.2f} N along {s['direction']}, "
             f"twin {s['twin_material']}, estimators' E law {s['estimator_modulus']}, "
             f"{params.get('source', 'nominal')} parameters, q from {s['q_source']} (MAE in N)")
    notes = ["paper: §4.2 MAE of the force estimate (the push is along X only, so read it against MAE Fx);",
             "       its constant Lc ↔ 'constant', its real-time Lc (dynamic model fed the measured tensions",
             "       and the known push) ↔ 'simulated'; 'oracle' (the twin's true Lc) is for attribution only",
             "* Lc mode fed the known push: not a sensorless estimate",
             "|ΔF|: mean Euclidean norm of the force-error vector",
             "SAFE: shape-aware (discretised rod, no Lc: mode 'shape'), Fz free; SAFE-Fz0: with IFS's prior Fz = 0"]
    if params.get("source") == "calibrated":
        notes.append(f"calibration: {params.get('origin', '')}; E(0) {params['youngs_modulus_Pa'] / 1e9:.2f} GPa, "
                     f"mu {params['friction_coefficient']:.3f}" + (f"; cache key {params['calibration_key'][:12]}"
                                                                    if params.get("calibration_key") else ""))
    if attribution:
        notes.append(f"Fx / |ΔF| ({attribution['params']}): the same log with the {attribution['params']} parameters "
                     f"(E law {attribution['modulus']}, no gauge correction): the calibration's share of the error")
    for est, modes in s.get("covariance", {}).items():
        for mode, c in modes.items():
            sig = " ".join(f"{ax} {c['sigma_mean_N'][ax]:.4f}/{c['error_std_N'][ax]:.4f}" for ax in c["sigma_mean_N"])
            notes.append(f"{est}/{mode}: mean predicted σ / measured error std (N): {sig}; "
                         f"NEES mean {c['nees_mean']:.1f} ({c['nees_dof']} dof)")
    notes += _observability_notes(s)
    return format_text_table(header, rows, title=title, notes=notes)


def _observability_notes(s: dict) -> list[str]:
    """Predicted σ (first order) / the equations' Monte-Carlo / measured on the twin at the peak, and
    the poorly observed direction (summary "observability"); the relative Fx error (Ref [6])."""
    obs = s.get("observability")
    if not obs:
        return []
    out = ["observability at the peak, σ of the force estimate (N): predicted (first order) / Monte-Carlo of the "
           "estimator's equations / measured error std on the twin; poorly observed = largest predicted σ"]
    for est, modes in obs.items():
        for mode, c in modes.items():
            cells = []
            for ax in ("x", "y", "z"):
                vals = [c["sigma_predicted_N"][ax], (c.get("sigma_monte_carlo_N") or {}).get(ax),
                        (c.get("error_std_N") or {}).get(ax)]
                cells.append(f"{ax} " + "/".join("-" if v is None else f"{v:.4g}" for v in vals))
            out.append(f"  {est}/{mode}: {'  '.join(cells)}; {c['poorly_observed']}, σ {c['weakest_sigma_N']:.3g} N")
    rel = s.get("relative_error", {})
    if rel:
        out.append("relative Fx error |ΔFx|/|Fx| (Ref [6]: up to 28 % with the axial compression ignored): "
                   "at the peak / max over the ramp (|Fx| >= 20 % of peak)")
        out += [f"  {est}: " + ", ".join(f"{m} {100 * v['at_peak']:.1f}/{100 * v['max_ramp']:.1f} %"
                                         for m, v in modes.items() if v["at_peak"] is not None and v["max_ramp"] is not None)
                for est, modes in rel.items()]
    return out


add_arguments, main = entry_points(__name__)


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
