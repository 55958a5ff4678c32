"""The ``ctwin`` error boundary: every anticipated failure is one stderr line and its own exit code.

A leaf like :mod:`scenarios.cli.registry`: it imports nothing heavy, so it can guard the
first imports of a command too. The twin's and the estimators' exception classes are looked
up in ``sys.modules`` when a failure is classified (a module that raised one is loaded), so
classifying never imports MuJoCo.

Exit codes (also in ``ctwin --help`` and README.md):

    0    success
    1    unexpected error: traceback and a request to report it
    2    invalid input (a flag, --set value, config or robot file): ValueError naming the field
    3    the simulation diverged (twin.errors.SimulationDiverged: simulated time and joint)
    4    the twin did not settle in time (twin.errors.SettleTimeout)
    5    the analytic model has no static equilibrium for the load (estimators.errors.NoEquilibrium)
    6    an output or sink failed: file system (OSError) or rerun viewer connection
    7    a sweep finished but some of its points failed (each recorded in sweep.csv)
    130  interrupted (Ctrl-C / SIGINT), at any moment, start-up included
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import traceback

__all__ = ["EXIT_CODES", "EXIT_TABLE", "classify", "report", "guarded", "exit_process"]

EXIT_CODES = {"ok": 0, "unexpected": 1, "input": 2, "diverged": 3, "settle": 4, "equilibrium": 5,
              "output": 6, "points_failed": 7,
              "interrupted": 130}

EXIT_TABLE = """exit codes:
  0    success
  1    unexpected error (traceback; please report it)
  2    invalid input: flag, --set value, config or robot file
  3    simulation diverged (simulated time and joint named)
  4    the twin did not settle in time
  5    the analytic model has no static equilibrium for the load
  6    output / sink failure: file system or rerun viewer connection
  7    sweep finished, some points failed (see its sweep.csv)
  130  interrupted (Ctrl-C)"""

_ISSUES_HINT = ("this is a bug in continuum-twin: please report it with the command line and the "
                "traceback above (--debug always shows tracebacks)")


def _cls(module: str, name: str):
    mod = sys.modules.get(module)
    return getattr(mod, name, None) if mod is not None else None


def classify(err: BaseException) -> str:
    """The key of :data:`EXIT_CODES` for an exception ("unexpected" if none fits)."""
    for module, name, kind in (("twin.errors", "SimulationDiverged", "diverged"),
                               ("twin.errors", "SettleTimeout", "settle"),
                               ("estimators.errors", "NoEquilibrium", "equilibrium")):
        cls = _cls(module, name)
        if cls is not None and isinstance(err, cls):
            return kind
    if isinstance(err, KeyboardInterrupt):
        return "interrupted"
    if isinstance(err, ValueError):
        return "input"
    if isinstance(err, (OSError, ConnectionError)):  # ConnectionError is an OSError; named for clarity
        return "output"
    return "unexpected"


def _describe(err: BaseException, kind: str) -> str:
    if kind == "interrupted":
        return "interrupted"
    if kind == "output" and isinstance(err, OSError) and err.strerror and err.filename is not None:
        return f"error: cannot write {str(err.filename)!r}: {err.strerror}"
    text = " ".join(str(err).split()) or type(err).__name__
    return f"error: {text}"


def report(command: str, err: BaseException, *, debug: bool = False, stream=None) -> int:
    """Print the one line (plus the traceback if unexpected or ``debug``); return the exit code."""
    stream = stream or sys.stderr
    kind = classify(err)
    if debug or kind == "unexpected":
        traceback.print_exception(type(err), err, err.__traceback__, file=stream)
    print(f"ctwin {command}: {_describe(err, kind)}", file=stream, flush=True)
    if kind == "unexpected":
        print(f"ctwin {command}: {_ISSUES_HINT}", file=stream, flush=True)
    return EXIT_CODES[kind]


class _InterruptWatch:
    """SIGINT raises KeyboardInterrupt as usual, and is remembered: an extension module may
    turn the KeyboardInterrupt into another exception (numpy's import does: ImportError) or
    swallow it, and the run is then still reported as interrupted."""

    def __init__(self) -> None:
        self.seen, self._previous = False, None

    def _handler(self, signum, frame):
        self.seen = True
        raise KeyboardInterrupt

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)


def _interrupted(err: BaseException | None) -> bool:
    seen = set()
    while err is not None and id(err) not in seen:
        if isinstance(err, KeyboardInterrupt):
            return True
        seen.add(id(err))
        err = err.__cause__ or err.__context__
    return False


def guarded(command: str, fn, *args, debug: bool = False) -> int:
    """``fn(*args)`` as an exit code: its return value (None = 0), or the classified failure.
    A Ctrl-C at any moment inside is exit code 130, whatever became of its KeyboardInterrupt."""
    watch = _InterruptWatch()
    try:
        with watch:
            code = int(fn(*args) or 0)
    except SystemExit:
        raise
    except BaseException as err:  # noqa: BLE001 - the CLI boundary: every failure becomes an exit code
        try:
            if watch.seen or _interrupted(err):
                if debug:
                    traceback.print_exception(type(err), err, err.__traceback__, file=sys.stderr)
                return report(command, KeyboardInterrupt())
            return report(command, err, debug=debug)
        except KeyboardInterrupt:
            return EXIT_CODES["interrupted"]
    if watch.seen:  # the interrupt was swallowed on its way up
        return report(command, KeyboardInterrupt())
    return code


def exit_process(code: int) -> None:
    """End the process with ``code``. After an interrupt (130) it leaves by ``os._exit``:
    CPython kills itself with SIGINT at exit when a KeyboardInterrupt once crossed a
    ``PyRun_String`` call of an extension module being imported (pybind11 modules do), even
    though the boundary caught it, which would replace exit code 130 by a signal death."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    if code == EXIT_CODES["interrupted"]:
        os._exit(code)
    sys.exit(code)
