"""Benchmark: the twin's step over bare ``mj_step`` on the same model, measured in one process.

paper-7disc (or ``--robot``), 500 g on cable 1, settled, then a slow 0.5 N push along +x so the
cables slide. Each variant's ``Twin.step(n)`` and ``mujoco.mj_step(model, data, nstep=n)`` on a
copy of the same state are timed in interleaved repeats; the JSON reports the median ratio and
the cold / warm start of the compiled kernels (import + first step).
``python -m scenarios.bench.twin_ratio`` = ``ctwin bench twin-ratio``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import mujoco

from models.validation import integer
from twin import Twin

__all__ = ["add_arguments", "bench_variant", "main"]

VARIANTS = {"defaults": {}, "friction": {"friction": True}, "niti": {"material": "niti"},
            "friction+niti": {"friction": True, "material": "niti"}}
TARGET = {"friction+niti": 1.6, "defaults": 1.1}


def bench_variant(robot: str, options: dict, *, steps: int, repeats: int) -> dict:
    """Median µs per step of ``Twin.step(steps)`` and of bare ``mj_step`` from the same states, and their ratio."""
    twin = Twin.from_robot(robot, hanging_masses=(0.5, 0.0, 0.0), **options)
    twin.settle()
    twin.set_tip_wrench([0.5, 0, 0, 0, 0, 0])
    twin.step(50)                                        # compiled, warm
    bare = mujoco.MjData(twin.model)
    t_twin, t_bare = [], []
    for _ in range(repeats):
        mujoco.mj_copyData(bare, twin.model, twin.data)
        t0 = time.perf_counter()
        mujoco.mj_step(twin.model, bare, nstep=steps)
        t_bare.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        twin.step(steps)
        t_twin.append(time.perf_counter() - t0)
    ratios = [a / b for a, b in zip(t_twin, t_bare)]
    return {"options": options, "steps": steps, "repeats": repeats,
            "twin_us_per_step": round(1e6 * statistics.median(t_twin) / steps, 2),
            "bare_us_per_step": round(1e6 * statistics.median(t_bare) / steps, 2),
            "ratio_median": round(statistics.median(ratios), 3), "ratio_min": round(min(ratios), 3)}


def _start_cost(cache_dir: str) -> dict:
    """Import + first friction+niti step in a fresh interpreter, numba cache in ``cache_dir``: wall and CPU s."""
    code = ("import time; t0, c0 = time.perf_counter(), time.process_time(); from twin import Twin; "
            "t = Twin.from_robot('paper-7disc', friction=True, material='niti', hanging_masses=(0.5, 0, 0)); "
            "t.step(1); print(time.perf_counter() - t0, time.process_time() - c0)")
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    wall, cpu = (float(v) for v in out.stdout.split())
    return {"wall": round(wall, 2), "cpu": round(cpu, 2)}


def add_arguments(parser) -> None:
    if not any(a.dest == "repeats" for a in parser._actions):
        parser.add_argument("--repeats", type=int, default=7, help="timed repeats (median reported)")
    if not any(a.dest == "quick" for a in parser._actions):
        parser.add_argument("--quick", action="store_true", help="short runs, no start measurement (smoke test)")
    parser.add_argument("--robot", default="paper-7disc")
    parser.add_argument("--steps", type=int, default=1000, help="steps per timed repeat")
    parser.add_argument("--no-start", action="store_true", help="skip the cold/warm start measurement")


def main(args) -> int:
    repeats, steps = int(getattr(args, "repeats", 7)), int(getattr(args, "steps", 1000))
    quick = bool(getattr(args, "quick", False))
    if quick:
        steps = min(steps, 100)
    integer("--repeats", repeats, 1)
    integer("--steps", steps, 1)
    robot = getattr(args, "robot", "paper-7disc")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    runs = {name: bench_variant(robot, opts, steps=steps, repeats=repeats) for name, opts in VARIANTS.items()}
    out = {"benchmark": "twin-ratio", "robot": robot, "runs": runs,
           "targets": {k: {"ratio": v, "met": runs[k]["ratio_median"] <= v} for k, v in TARGET.items()}}
    if not (quick or getattr(args, "no_start", False)):
        with tempfile.TemporaryDirectory() as cache:          # cold: empty JIT cache; warm: the same again
            out["start_s"] = {"cold": _start_cost(cache), "warm": _start_cost(cache)}
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(p)
    raise SystemExit(main(p.parse_args()))
