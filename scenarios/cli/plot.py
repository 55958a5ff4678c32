"""plot: PNG and SVG figures of a finished run directory (needs matplotlib, the [plot] extra).

x-push / push / estimate: Fig 4–6 (true vs estimated force per observer, |ΔF|);
hanging-weights: Fig 2 (β vs weight); step-response: β with the identified fit and the
model; error-budget: each source's contribution to the |ΔF| MAE. A directory holding one
sub-directory per robot is plotted run by run.
"""

from __future__ import annotations

import sys

from scenarios.io.plots import plot_run

__all__ = ["add_arguments", "main"]


def add_arguments(parser) -> None:
    parser.add_argument("run_dir", metavar="RUN_DIR", help="a scenario's --out directory (holds summary.json)")
    parser.add_argument("--out", metavar="DIR", help="write the figures here (default: into RUN_DIR)")


def main(args) -> int:
    for path in plot_run(args.run_dir, args.out):
        print(path)
    return 0


if __name__ == "__main__":
    import argparse

    from scenarios.cli.common import run_guarded

    p = argparse.ArgumentParser(prog="ctwin plot", description=__doc__.strip())
    add_arguments(p)
    sys.exit(run_guarded("plot", main, p.parse_args()))
