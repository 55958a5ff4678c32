"""``ctwin bench {twin,twin-ratio,main-job,estimators,dynamics,sweep,recording,memory,calibration}``: benchmarks that print JSON (medians over repeats)."""

from __future__ import annotations

import importlib
import sys

from models.validation import integer
from scenarios.cli.common import script_main

__all__ = ["add_arguments", "main"]

TARGETS = {"twin": "scenarios.bench.twin", "twin-ratio": "scenarios.bench.twin_ratio",
           "estimators": "scenarios.bench.estimators", "dynamics": "scenarios.bench.dynamics",
           "sweep": "scenarios.bench.sweep", "recording": "scenarios.bench.recording",
           "memory": "scenarios.bench.memory", "main-job": "scenarios.bench.main_job",
           "calibration": "scenarios.bench.calibration"}


def add_arguments(parser) -> None:
    parser.add_argument("target", choices=sorted(TARGETS), help="what to benchmark")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats (median reported)")
    parser.add_argument("--quick", action="store_true", help="smaller problem sizes (smoke test)")
    parser.add_argument("--minutes", type=float, default=10.0,
                        help="memory: simulated minutes of the long x-push (0.5..60, default 10)")
    parser.add_argument("--stages", nargs="+", default=["simulate", "x-push", "job"],
                        choices=["simulate", "x-push", "job"],
                        help="memory: cases to measure: simulate stage, x-push run, whole CLI job with --out "
                             "and --rrd (default all)")
    parser.add_argument("--lab-blocks", action="store_true",
                        help="twin: also x-push's simulate stage, lab samples in compiled blocks vs a Python "
                             "callback per sample")


def main(args) -> int:
    integer("--repeats", args.repeats, 1)
    return importlib.import_module(TARGETS[args.target]).main(args)


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
