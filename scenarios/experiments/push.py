"""push: a tip force in any direction (3D, Fz included) — the estimators' full capability.

The x-push experiment with a configurable direction (default [1, 1, 1]/√3) and the
prior "force" (no moments; Fx, Fy, Fz all free) in eq 31, since the paper's prior
Fy = 0 is wrong for a general push, and SAFE without its Fz = 0 variant (the default
push has a z component). Same outputs as ``x-push``.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

from scenarios.experiments.push_pipeline import ESTIMATOR_NAMES, PRIOR_NAMES, PushConfig, run_push, save_lab_log
from scenarios.cli.common import entry_points, script_main
from scenarios.io.results import ScenarioResult
from scenarios.experiments.x_push import format_table

__all__ = ["COMMAND", "CONFIG", "PushAnyConfig", "DEFAULT_ROBOTS", "run", "save_lab_log", "format_table",
           "add_arguments", "main"]

COMMAND = "push"  # the ctwin sub-command (scenarios.cli.registry)

DEFAULT_ROBOTS = ("paper-7disc",)


@dataclass(frozen=True)
class PushAnyConfig(PushConfig):
    direction: tuple[float, ...] = field(default=(1.0, 1.0, 1.0), metadata={
        "help": "push direction [x, y, z] (normalised), base frame", "range": (-1e3, 1e3)})
    prior: str = field(default="force", metadata={
        "help": "eq 31 prior: force (no moments) or paper (Fy = 0, no moments)", "choices": PRIOR_NAMES})
    estimators: tuple[str, ...] = field(default=("IFS", "EIFS", "EFOGM", "SAFE"), metadata={
        "help": "observers to run (SAFE: shape-aware, Fz free; SAFE-Fz0: SAFE with IFS's prior Fz = 0, "
                "only for a push without z component)", "choices": ESTIMATOR_NAMES})


CONFIG = PushAnyConfig


def run(config: PushAnyConfig, *, robot, seed: int = 0, progress=None) -> ScenarioResult:
    return run_push(config, robot=robot, seed=seed, progress=progress, name="push")


add_arguments, main = entry_points(__name__)


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
