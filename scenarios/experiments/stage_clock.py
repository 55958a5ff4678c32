"""Wall and CPU time per pipeline stage, collected only while a benchmark asks for it.

``with stage("simulate"): ...`` (or ``timed("simulate", fn, ...)``) in a pipeline costs a
list check when nobody collects; ``with collect() as times:`` (``ctwin bench main-job``)
gathers {stage: [wall s, CPU s]}, summed over repeated entries of the same stage.
"""

from __future__ import annotations

import time
from contextlib import contextmanager

__all__ = ["stage", "timed", "collect"]

_SINKS: list[dict] = []


@contextmanager
def stage(name: str):
    """Time the block as stage ``name`` into every active :func:`collect`."""
    if not _SINKS:
        yield
        return
    wall, cpu = time.perf_counter(), time.process_time()
    try:
        yield
    finally:
        dw, dc = time.perf_counter() - wall, time.process_time() - cpu
        for sink in _SINKS:
            acc = sink.setdefault(name, [0.0, 0.0])
            acc[0] += dw
            acc[1] += dc


def timed(name: str, fn, /, *args, **kwargs):
    """``fn(*args, **kwargs)`` timed as stage ``name``."""
    with stage(name):
        return fn(*args, **kwargs)


@contextmanager
def collect():
    """{stage name: [wall s, CPU s]} of the stages run inside the block."""
    sink: dict = {}
    _SINKS.append(sink)
    try:
        yield sink
    finally:
        _SINKS.remove(sink)
