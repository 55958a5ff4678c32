"""The ``ctwin`` commands: name -> (module, one-line help). A leaf: it imports nothing.

Each command module exposes ``add_arguments(parser)`` and ``main(args) -> int``.
"""

from __future__ import annotations

__all__ = ["COMMANDS", "command_of_module"]

COMMANDS: dict[str, tuple[str, str]] = {
    "x-push": ("scenarios.experiments.x_push",
               "paper Fig 4-6: 500 g on cable 1, push along +X, estimators' MAE (main job)"),
    "push": ("scenarios.experiments.push", "tip push in any direction (3D), all estimators"),
    "estimate": ("scenarios.experiments.estimate_log",
                 "every estimator on a recorded lab log (CSV / Parquet), MAE against its reference wrench"),
    "error-budget": ("scenarios.experiments.error_budget",
                     "x-push error sources switched on one at a time, over seeds"),
    "bench": ("scenarios.bench.command",
              "benchmarks (JSON): twin, twin-ratio, main-job, estimators, sweep, recording, memory"),
    "model": ("scenarios.experiments.model_report", "analytic static beta under calibration weights (eq 42-46)"),
    "hanging-weights": ("scenarios.experiments.hanging_weights",
                        "paper Fig 2: calibration weights on cable 1, beta twin vs models"),
    "step-response": ("scenarios.experiments.step_response",
                      "paper eq 42-43: identify omega_n, zeta, G(s) from twin and model"),
    "calibrate": ("scenarios.experiments.calibrate",
                  "hanging-weight calibration on the twin: gauges, E(beta), mu -> calibration.toml"),
    "monte-carlo": ("scenarios.experiments.monte_carlo",
                    "N as-built robots x own calibration x x-push: MAE distribution, bootstrap CIs"),
    "plot": ("scenarios.cli.plot", "PNG / SVG figures of a run directory (paper Fig 2, Fig 4-6, step, budget)"),
    "niti-fit": ("scenarios.experiments.niti_fit",
                 "the twin's beta under weights read back as a secant modulus E(beta), piecewise fit (JSON)"),
    "sweep": ("scenarios.sweeps.sweep", "grid / random sweep of any scenario, parallel (local or Ray), resumable"),
}


def command_of_module(module_name: str) -> str:
    """The ``ctwin`` sub-command of a module (its last name component if not registered)."""
    for name, (mod, _) in COMMANDS.items():
        if mod == module_name:
            return name
    return module_name.rsplit(".", 1)[-1].replace("_", "-")
