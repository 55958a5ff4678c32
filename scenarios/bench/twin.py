"""Benchmark the digital twin: steps per second and real-time factor, both presets, default settings.

Single thread, no lab sampling or logging: ``Twin.step`` only, from rest under a 500 g weight
on cable 1 (the paper's force-sensing load). Each repeat simulates ``--duration`` seconds;
the JSON reports the median over ``--repeats``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np

from models.validation import integer, number
from twin import Twin

__all__ = ["add_arguments", "main", "bench_one"]

PRESETS = ("paper-7disc", "paper-3disc")
TARGET_REAL_TIME = 50.0  # issue 3: paper-7disc at >= 50x real time


def add_arguments(parser) -> None:
    if not any(a.dest == "repeats" for a in parser._actions):
        parser.add_argument("--repeats", type=int, default=5, help="timed repeats (median reported)")
    if not any(a.dest == "quick" for a in parser._actions):
        parser.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated seconds per repeat")
    parser.add_argument("--variants", action="store_true",
                        help="also time friction=True and material='eq46' (per-step Python work)")
    parser.add_argument("--kernels", action="store_true",
                        help="also time the per-step ball-joint torque kernel: numba vs vectorised numpy")
    parser.add_argument("--lab-blocks", action="store_true",
                        help="also time x-push's simulate stage: lab samples in compiled blocks vs one Python "
                             "callback per sample (interleaved, CPU medians)")


def bench_one(robot: str, *, duration: float, repeats: int, **options) -> dict:
    """Median steps/s and real-time factor of ``repeats`` runs of ``duration`` s."""
    twin = Twin.from_robot(robot, hanging_masses=(0.5, 0.0, 0.0), **options)
    h = twin.model.opt.timestep
    n = max(1, round(duration / h))
    rates = []
    for _ in range(repeats):
        twin.reset()
        t0 = time.perf_counter()
        twin.step(n)
        rates.append(n / (time.perf_counter() - t0))
    rate = statistics.median(rates)
    return {"robot": robot, "options": options, "timestep_s": h, "elements": twin.layout.n_elements,
            "nv": twin.model.nv, "steps": n, "repeats": repeats, "steps_per_s": round(rate, 1),
            "real_time_factor": round(rate * h, 2), "min_real_time_factor": round(min(rates) * h, 2)}


def _numpy_torsion_torques(qpos, qadr, dk, vadr, qfrc) -> None:
    """Vectorised numpy version of ``twin.elastic.torsion_torques`` (the comparison)."""
    q = qpos[qadr[:, None] + np.arange(4)]
    q = np.where(q[:, :1] < 0.0, -q, q)
    s = np.linalg.norm(q[:, 1:], axis=1)
    f = np.where(s > 1e-7, 2.0 * np.arctan2(s, q[:, 0]) / np.maximum(s, 1e-300), 2.0 / q[:, 0])
    phi = f[:, None] * q[:, 1:]
    t2 = np.einsum("ij,ij->i", phi, phi)
    t = np.sqrt(t2)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.where(t2 < 1e-6, 1.0 / 12.0 + t2 / 720.0, 1.0 / t2 - (1.0 + np.cos(t)) / (2.0 * t * np.sin(t)))
    frc = np.zeros_like(phi)
    frc[:, 2] = -dk * phi[:, 2]
    a = np.cross(phi, frc)
    qfrc[vadr[:, None] + np.arange(3)] = frc - 0.5 * a + c[:, None] * np.cross(phi, a)


def bench_kernels(robot: str = "paper-7disc", calls: int = 20000) -> dict:
    """µs per call of the per-step torsion torque: numba kernel vs numpy, same twin state."""
    from twin import Twin
    from twin.elastic import torsion_torques

    twin = Twin.from_robot(robot, hanging_masses=(1.5, 0.0, 0.0))
    twin.set_tip_wrench([0.0, 0.3, 0.0, 0.0, 0.0, 0.02])
    twin.settle()
    d, args = twin.data, (twin._ball_q, twin._dk, twin._ball_v)
    out = {}
    for name, fn in (("numba", torsion_torques), ("numpy", _numpy_torsion_torques)):
        fn(d.qpos, *args, d.qfrc_applied)
        ref = d.qfrc_applied.copy()
        t0 = time.perf_counter()
        for _ in range(calls):
            fn(d.qpos, *args, d.qfrc_applied)
        out[name + "_us_per_call"] = round(1e6 * (time.perf_counter() - t0) / calls, 2)
        out.setdefault("reference", ref)
        out[name + "_max_difference"] = float(np.max(np.abs(d.qfrc_applied - out["reference"])))
    del out["reference"]
    return {"robot": robot, "elements": twin.layout.n_elements, **out}


def bench_lab_blocks(repeats: int, ramp_s: float = 20.0) -> dict:
    """x-push's simulate stage (default config, ``ramp_s``) in one process, CPU s, medians of
    ``repeats`` interleaved runs: ``Twin.run_push`` (lab samples in compiled blocks) against the
    per-sample path (``Twin.run`` with a Python callback that sets the push), and the per-sample
    path's time inside the compiled step loop (``run_steps``): the rest is the Python around it."""
    from unittest import mock

    import twin.twin as twin_module
    from models import load_robot
    from scenarios.experiments import push_pipeline, x_push
    from scenarios.io.config import load_config
    from twin.lab_run import TipPush

    robot = load_robot("paper-7disc")
    config = load_config(x_push.CONFIG, None, {"ramp_s": ramp_s})
    inside = [0.0]
    steps = twin_module.run_steps

    def timed_steps(*a):
        c = time.process_time()
        out = steps(*a)
        inside[0] += time.process_time() - c
        return out

    def run(blocks: bool) -> tuple[float, float]:
        inside[0] = 0.0
        with mock.patch.object(TipPush, "PROFILES", TipPush.PROFILES if blocks else ()), \
                mock.patch.object(twin_module, "run_steps", timed_steps):
            c = time.process_time()
            push_pipeline.simulate(config, robot=robot, seed=0)
            return time.process_time() - c, inside[0]

    run(True), run(False)                                      # JIT warm
    times: dict = {"blocks": [], "per_sample": [], "per_sample_in_run_steps": []}
    for r in range(repeats):
        for blocks in ((True, False) if r % 2 == 0 else (False, True)):
            total, steps_s = run(blocks)
            times["blocks" if blocks else "per_sample"].append(total)
            if not blocks:
                times["per_sample_in_run_steps"].append(steps_s)
    med = {k: statistics.median(v) for k, v in times.items()}
    around = med["per_sample"] - med["per_sample_in_run_steps"]
    return {"ramp_s": ramp_s, "repeats": repeats, "cpu_s": {k: round(v, 3) for k, v in med.items()},
            "blocks_over_per_sample": round(med["blocks"] / med["per_sample"], 3),
            "python_around_steps_s": {"per_sample": round(around, 3),
                                      "blocks": round(med["blocks"] - med["per_sample_in_run_steps"], 3)}}


def main(args) -> int:
    repeats = int(getattr(args, "repeats", 5))
    duration = float(getattr(args, "duration", 2.0))
    if getattr(args, "quick", False):
        duration = min(duration, 0.2)
    integer("--repeats", repeats, 1)
    number("--duration", duration, 0.0, 600.0, lo_open=True)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    runs = [bench_one(r, duration=duration, repeats=repeats) for r in PRESETS]
    if getattr(args, "variants", False):
        for extra in ({"friction": True}, {"material": "eq46"}):
            runs += [bench_one(r, duration=duration, repeats=repeats, **extra) for r in PRESETS]
    kernels = bench_kernels() if getattr(args, "kernels", False) else None
    blocks = (bench_lab_blocks(repeats, 1.0 if getattr(args, "quick", False) else 20.0)
              if getattr(args, "lab_blocks", False) else None)
    seven = next(r for r in runs if r["robot"] == "paper-7disc" and not r["options"])
    print(json.dumps({
        "benchmark": "twin", "threads": 1, "machine": platform.processor() or platform.machine(),
        "python": platform.python_version(), "runs": runs, **({"kernels": kernels} if kernels else {}),
        **({"lab_blocks": blocks} if blocks else {}),
        "target": {"robot": "paper-7disc", "real_time_factor": TARGET_REAL_TIME,
                   "met": seven["real_time_factor"] >= TARGET_REAL_TIME},
    }, indent=2))
    return 0


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(p)
    raise SystemExit(main(p.parse_args()))
