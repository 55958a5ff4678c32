"""The ``ctwin`` command line: registry (leaf), shared scenario plumbing, entry point."""

from scenarios.cli.main import COMMANDS, build_parser, main

__all__ = ["COMMANDS", "build_parser", "main"]
