"""``ctwin``: one command line for every scenario, benchmark and model report.

Each subcommand module exposes ``add_arguments(parser)`` and ``main(args) -> int``; bad
input (``ValueError``) becomes one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

__all__ = ["COMMANDS", "build_parser", "main"]

# name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {}
COMMANDS["x-push"] = ("scenarios.x_push", "paper Fig 4-6: 500 g on cable 1, push along +X, estimators' MAE (main job)")
COMMANDS["push"] = ("scenarios.push", "tip push in any direction (3D), all estimators")
COMMANDS["error-budget"] = ("scenarios.error_budget", "x-push error sources switched on one at a time, over seeds")
COMMANDS["bench"] = ("scenarios.bench", "benchmarks (JSON): twin, estimators, sweep, recording")
COMMANDS["model"] = ("scenarios.model_report", "analytic static beta under calibration weights (eq 42-46)")
COMMANDS["hanging-weights"] = ("scenarios.hanging_weights", "paper Fig 2: calibration weights on cable 1, beta twin vs models")
COMMANDS["step-response"] = ("scenarios.step_response", "paper eq 42-43: identify omega_n, zeta, G(s) from twin and model")
COMMANDS["sweep"] = ("scenarios.sweep", "grid / random sweep of any scenario, parallel (local or Ray), resumable")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ctwin", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.add_parser("list", help="list the commands")
    for name, (module, help_text) in COMMANDS.items():
        mod = importlib.import_module(module)
        p = sub.add_parser(name, help=help_text, description=(mod.__doc__ or help_text).strip())
        mod.add_arguments(p)
        p.set_defaults(_module=mod)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command in (None, "list"):
        for name, (_, help_text) in COMMANDS.items():
            print(f"{name:16s} {help_text}")
        return 0
    from .scenario_cli import run_guarded

    return run_guarded(args.command, args._module.main, args)


if __name__ == "__main__":
    sys.exit(main())
