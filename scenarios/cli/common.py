"""Shared command-line plumbing of every scenario: arguments, run, write, log, print.

A scenario module exposes::

    COMMAND                     # its ctwin sub-command, as registered in scenarios.cli.registry
    CONFIG                      # frozen config dataclass type (defaults built in)
    DEFAULT_ROBOTS              # tuple of preset names run when --robot is not given
    run(config, *, robot, seed, progress=None) -> ScenarioResult
    format_table(result) -> str
    add_arguments(parser)       # calls add_common_arguments(parser, ...)
    main(args) -> int           # return run_scenario(module, args)

and ends with ``if __name__ == "__main__": sys.exit(script_main(sys.modules[__name__]))``,
so ``python -m scenarios.experiments.X`` builds the very parser ``ctwin X`` builds.

``progress(fraction, message)`` is a callable the scenario calls as often as it likes;
it prints a line to stderr at most every few seconds (nothing with ``--quiet``).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

from models import load_robot
from models.mjcf_layout import MAX_ELEMENTS
from models.params import MAX_DISCS
from scenarios.cli.errors import guarded
from scenarios.cli.registry import command_of_module
from scenarios.io.config import config_to_toml, describe_config, load_run_config, parse_override
from scenarios.io.recording import (DEFAULT_CONNECT_URL, LiveStream, close_recording, default_blueprint,
                                    log_result, open_recording, serve_url)
from scenarios.io.results import ScenarioResult, write_outputs
from scenarios.io.sinks import check_connect_url, check_out_dir, check_rrd_path

__all__ = ["add_common_arguments", "run_scenario", "execute", "script_main", "run_guarded",
           "entry_points", "Progress", "command_name"]


class Progress:
    """Throttled progress to stderr: ``progress(fraction in [0, 1], message)``."""

    def __init__(self, label: str, *, quiet: bool = False, interval: float = 3.0,
                 stream=None) -> None:
        self.label = label
        self.quiet = quiet
        self.interval = float(interval)
        self.stream = stream
        self._t0 = time.monotonic()
        self._last = self._t0

    def __call__(self, fraction: float, message: str = "") -> None:
        now = time.monotonic()
        if self.quiet or now - self._last < self.interval:
            return
        self._last = now
        self.write(f"{100 * min(max(float(fraction), 0.0), 1.0):5.1f} % {message}".rstrip())

    def write(self, text: str) -> None:
        """Unthrottled line (still silent with quiet)."""
        if not self.quiet:
            print(f"[{self.label} {time.monotonic() - self._t0:6.1f} s] {text}",
                  file=self.stream or sys.stderr, flush=True)


def add_common_arguments(parser: argparse.ArgumentParser, *, config_cls=None,
                         default_robots: tuple[str, ...] = ("paper-7disc",), lab_log: bool = False) -> None:
    """--robot, --config, --set, --out, --rrd, --spawn, --serve, --connect, --seed, --quiet (and
    --save-log if the scenario has a lab log); the config keys (with defaults, units and
    ranges) are listed in the epilog."""
    parser.add_argument("--robot", nargs="+", default=None, metavar="R",
                        help="robot preset name(s) or .toml path(s); each is run in turn "
                             f"(default: the config file's `robot`, else {' '.join(default_robots)}); limits: "
                             f"n_discs <= {MAX_DISCS}, the twin <= {MAX_ELEMENTS} elements (n_sections x elements_per_section)")
    parser.add_argument("--config", metavar="FILE",
                        help="config TOML (keys below, plus `robot` and `seed`), or a run's summary.json to "
                             "replay it")
    parser.add_argument("--show-config", action="store_true",
                        help="print the resolved config (with robot and seed) as TOML and exit")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override one config key (TOML value), after --config; repeatable")
    parser.add_argument("--out", metavar="DIR",
                        help="write summary.json and CSV time series here "
                             "(one sub-directory per robot when several are run)")
    parser.add_argument("--rrd", metavar="PATH",
                        help="save a rerun recording (PATH-<robot>.rrd when several robots)")
    parser.add_argument("--spawn", action="store_true", help="spawn a rerun viewer and stream to it live")
    parser.add_argument("--serve", action="store_true",
                        help=f"serve rerun's web viewer on 127.0.0.1 and stream to it live "
                             f"({serve_url().replace('%', '%%')})")
    parser.add_argument("--connect", nargs="?", const=DEFAULT_CONNECT_URL, metavar="URL",
                        help=f"stream to a running rerun viewer (default URL {DEFAULT_CONNECT_URL})")
    parser.add_argument("--seed", type=int, default=None, metavar="N",
                        help="seed of every random generator (sensor noise ...); default: the config "
                             "file's `seed`, else 0")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    if config_cls is not None and "calibration" in {f.name for f in dataclasses.fields(config_cls)}:
        parser.add_argument("--calibration", metavar="FILE",
                            help="calibration TOML (ctwin calibrate): sets the config key calibration (used "
                                 "with estimator_params = calibrated, the push scenarios' default; where the "
                                 "default is nominal, it selects calibrated)")
    if lab_log:
        parser.add_argument("--save-log", metavar="FILE",
                            help="write the lab log (.csv or .parquet, the `ctwin estimate` schema; "
                                 "FILE-<robot>.csv when several robots)")
    if config_cls is not None:
        parser.formatter_class = argparse.RawDescriptionHelpFormatter
        parser.epilog = "config keys (TOML file or --set KEY=VALUE):\n" + "\n".join(
            f"  {line}" for line in describe_config(config_cls))


def _per_robot_path(path: Path, robot_name: str, multi: bool) -> Path:
    return path.with_name(f"{path.stem}-{robot_name}{path.suffix}") if multi else path


def check_sinks(args, robot_names: list[str]) -> None:
    """--out, --rrd and --save-log (each per-robot file) and --connect, checked before any simulation."""
    multi = len(robot_names) > 1
    if args.rrd is not None:
        check_rrd_path(args.rrd)
        for name in robot_names:
            check_rrd_path(_per_robot_path(Path(args.rrd), name, multi))
    if args.connect is not None:
        check_connect_url(args.connect, probe=not args.spawn)  # a spawned viewer starts later
    save_log = getattr(args, "save_log", None)
    if save_log is not None:
        log_path = Path(save_log)
        if log_path.suffix.lower() not in (".csv", ".parquet"):
            raise ValueError(f"--save-log {save_log!r}: must end in .csv or .parquet")
        check_rrd_path(save_log, flag="--save-log")
        for name in robot_names if multi else ():
            check_rrd_path(_per_robot_path(log_path, name, multi), flag="--save-log")
    if args.out is not None:
        out = check_out_dir(args.out)
        for name in robot_names if multi else ():
            check_out_dir(out / name)


def execute(module, args) -> list[ScenarioResult]:
    """Load config and robots, run the scenario per robot, write outputs, log to rerun,
    print tables. Returns the results (one per robot)."""
    overrides = dict(parse_override(s) for s in args.set)
    defaults = {f.name: f.default for f in dataclasses.fields(module.CONFIG)} if module.CONFIG is not None else {}
    if getattr(args, "calibration", None) and "calibration" in defaults:  # ctwin estimate reads its own
        overrides.setdefault("calibration", args.calibration)
        if defaults.get("estimator_params") == "nominal":
            overrides.setdefault("estimator_params", "calibrated")
    config, run_keys = load_run_config(module.CONFIG, args.config, overrides)
    robot_specs = args.robot or run_keys.get("robot") or list(getattr(module, "DEFAULT_ROBOTS", ("paper-7disc",)))
    seed = args.seed if args.seed is not None else run_keys.get("seed", 0)
    if getattr(args, "show_config", False):
        print(config_to_toml(config, robot=robot_specs, seed=seed, header=f"ctwin {command_name(module)}: resolved config (robot, seed and scenario keys); replay with --config FILE"),
              end="", flush=True)
        return []
    robots = [load_robot(r) for r in robot_specs]
    names = [r.name for r in robots]
    if len(set(names)) != len(names):
        raise ValueError(f"--robot {robot_specs}: each robot may be given once (names {names})")
    multi = len(robots) > 1
    save_log = getattr(args, "save_log", None)
    log_path = Path(save_log) if save_log is not None else None
    check_sinks(args, names)
    label = command_name(module)
    serve = bool(getattr(args, "serve", False))
    viewer = args.spawn or bool(args.connect) or serve
    results = []
    for robot in robots:
        progress = Progress(f"{label} {robot.name}", quiet=args.quiet)
        rec = None
        if args.rrd is not None or viewer:
            rec = open_recording(
                rrd=_per_robot_path(Path(args.rrd), robot.name, multi) if args.rrd else None,
                spawn=args.spawn, connect=args.connect, serve=serve, name=f"{label} {robot.name}",
                blueprint=default_blueprint(robot_length=robot.length) if viewer else None)
        live = LiveStream(rec, disc_radius=robot.disc_radius, disc_thickness=robot.disc_thickness)
        done = False
        try:
            t0 = time.perf_counter()
            with live.active():
                result = module.run(config, robot=robot, seed=seed, progress=progress)
            t_run = time.perf_counter() - t0
            for warning in result.warnings:
                print(f"ctwin {label}: WARNING: {warning}", file=sys.stderr, flush=True)
            if args.out is not None:
                out = Path(args.out) / robot.name if multi else Path(args.out)
                write_outputs(result, out)
                progress.write(f"wrote {out}")
            if save_log is not None:
                module.save_lab_log(result, _per_robot_path(log_path, robot.name, multi))
            t1 = time.perf_counter()
            log_result(result, rec, disc_radius=robot.disc_radius, disc_thickness=robot.disc_thickness,
                       robot_length=robot.length, live=live)
            t_log = time.perf_counter() - t1
            done = True
        finally:  # --serve: the web viewer stays up after the last robot until Ctrl-C
            close_recording(rec, keep_serving=done and serve and robot is robots[-1])
        progress.write(f"run {t_run:.2f} s, rerun logging {t_log:.2f} s")
        print(module.format_table(result), flush=True)
        for warning in result.warnings:
            print(f"WARNING: {warning}", flush=True)
        results.append(result)
    return results


def run_scenario(module, args) -> int:
    """``execute`` for a ``main(args)``; returns the exit code 0."""
    execute(module, args)
    return 0


def command_name(module) -> str:
    """The ``ctwin`` sub-command of a scenario module (its module name if not registered)."""
    if isinstance(getattr(module, "COMMAND", None), str):
        return module.COMMAND
    spec = getattr(module, "__spec__", None)
    return command_of_module(spec.name if spec is not None else module.__name__)


def script_main(module, argv: list[str] | None = None) -> int:
    """``python -m scenarios.<package>.X``: the same parser as ``ctwin X``, the same error
    boundary (one line on stderr, the exit codes of :mod:`scenarios.cli.errors`)."""
    from scenarios.cli.main import add_debug_argument

    name = command_name(module)
    argv = sys.argv[1:] if argv is None else list(argv)

    def parse_and_run() -> int:
        parser = argparse.ArgumentParser(prog=f"ctwin {name}", description=(module.__doc__ or name).strip())
        module.add_arguments(parser)
        add_debug_argument(parser)
        return int(module.main(parser.parse_args(argv)) or 0)

    return guarded(name, parse_and_run, debug="--debug" in argv)


def run_guarded(name: str, main, args) -> int:
    """``main(args)`` behind the error boundary: its exit code, or the failure's (one stderr line)."""
    return guarded(name, main, args, debug=bool(getattr(args, "debug", False)))


def entry_points(module_name: str):
    """``(add_arguments, main)`` of the scenario module ``module_name`` (its CONFIG and
    DEFAULT_ROBOTS are looked up when called, so define them anywhere in the module)."""
    def add_arguments(parser: argparse.ArgumentParser) -> None:
        mod = sys.modules[module_name]
        add_common_arguments(parser, config_cls=mod.CONFIG, default_robots=mod.DEFAULT_ROBOTS,
                             lab_log=hasattr(mod, "save_lab_log"))

    def main(args) -> int:
        return run_scenario(sys.modules[module_name], args)

    return add_arguments, main
