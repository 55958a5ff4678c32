"""``ctwin``: one command line for every scenario, benchmark and model report.

Each subcommand module exposes ``add_arguments(parser)`` and ``main(args) -> int``. Every
anticipated failure becomes one line on stderr and its own exit code
(:mod:`scenarios.cli.errors`); the command modules are imported inside that boundary, so
even Ctrl-C during start-up is one line and exit code 130. The console script freezes the
objects of start-up (``gc.freeze``: the imported modules, ~10⁵ objects) before the command runs,
so the cyclic collector's full passes during a run scan only what the run made (one pass of an
x-push: ~53 → ~11 ms, ~once in 3 runs); in-process callers of :func:`main` (tests) keep their
collector as it is.
"""

from __future__ import annotations

import argparse
import gc
import importlib
import sys

from scenarios.cli.errors import EXIT_TABLE, exit_process, guarded
from scenarios.cli.registry import COMMANDS

__all__ = ["COMMANDS", "build_parser", "main", "entry"]


def build_parser(commands=None) -> argparse.ArgumentParser:
    """The ``ctwin`` parser. ``commands``: the sub-commands whose modules are imported to get
    their full arguments (None: all); the others get a one-line stub, so ``ctwin --help``
    and ``ctwin list`` import no scenario, twin or estimator code (start-up time)."""
    parser = argparse.ArgumentParser(prog="ctwin", description=__doc__.splitlines()[0], epilog=EXIT_TABLE,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_debug_argument(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.add_parser("list", help="list the commands")
    for name, (module, help_text) in COMMANDS.items():
        if commands is not None and name not in commands:
            sub.add_parser(name, help=help_text)
            continue
        mod = importlib.import_module(module)
        p = sub.add_parser(name, help=help_text, description=(mod.__doc__ or help_text).strip())
        mod.add_arguments(p)
        add_debug_argument(p)
        p.set_defaults(_module=mod)
    return parser


def add_debug_argument(parser: argparse.ArgumentParser) -> None:
    """``--debug``: show the traceback of every failure, not only of unexpected ones."""
    if not any("--debug" in a.option_strings for a in parser._actions):
        parser.add_argument("--debug", action="store_true",
                            help="show the traceback of every failure (not only of unexpected ones)")


def _run(argv: list[str], freeze: bool) -> int:
    chosen = next((a for a in argv if not a.startswith("-")), None)  # the sub-command, if any
    args = build_parser({chosen} if chosen in COMMANDS else set()).parse_args(argv)
    if freeze:
        gc.freeze()
    if args.command in (None, "list"):
        for name, (_, help_text) in COMMANDS.items():
            print(f"{name:16s} {help_text}")
        return 0
    return int(args._module.main(args) or 0)


def main(argv: list[str] | None = None, *, freeze_startup: bool = False) -> int:
    """Run one ``ctwin`` command line (``sys.argv[1:]`` if None); returns the exit code.
    ``freeze_startup``: ``gc.freeze()`` once the command's modules are imported (one command
    per process: the console script)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    chosen = next((a for a in argv if not a.startswith("-")), None)
    label = chosen if chosen in COMMANDS else "ctwin"
    return guarded(label, _run, argv, freeze_startup, debug="--debug" in argv)


def entry() -> None:
    """The ``ctwin`` console script: :func:`main` with the start-up objects frozen, then exit
    with its code."""
    exit_process(main(freeze_startup=True))


if __name__ == "__main__":
    entry()
