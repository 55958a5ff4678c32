"""``ctwin``: one command line for every scenario, benchmark and model report.

Each subcommand module exposes ``add_arguments(parser)`` and ``main(args) -> int``; bad
input (``ValueError``) becomes one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from scenarios.cli.common import run_guarded
from scenarios.cli.registry import COMMANDS

__all__ = ["COMMANDS", "build_parser", "main"]


def build_parser(commands=None) -> argparse.ArgumentParser:
    """The ``ctwin`` parser. ``commands``: the sub-commands whose modules are imported to get
    their full arguments (None: all); the others get a one-line stub, so ``ctwin --help``
    and ``ctwin list`` import no scenario, twin or estimator code (start-up time)."""
    parser = argparse.ArgumentParser(prog="ctwin", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.add_parser("list", help="list the commands")
    for name, (module, help_text) in COMMANDS.items():
        if commands is not None and name not in commands:
            sub.add_parser(name, help=help_text)
            continue
        mod = importlib.import_module(module)
        p = sub.add_parser(name, help=help_text, description=(mod.__doc__ or help_text).strip())
        mod.add_arguments(p)
        p.set_defaults(_module=mod)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    chosen = next((a for a in argv if not a.startswith("-")), None)  # the sub-command, if any
    args = build_parser({chosen} if chosen in COMMANDS else set()).parse_args(argv)
    if args.command in (None, "list"):
        for name, (_, help_text) in COMMANDS.items():
            print(f"{name:16s} {help_text}")
        return 0
    return run_guarded(args.command, args._module.main, args)


if __name__ == "__main__":
    sys.exit(main())
