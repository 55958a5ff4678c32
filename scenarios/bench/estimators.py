"""Estimator benchmark: µs per ``update`` (steady state) and batch samples per second.

Input: a synthetic 7-disc log from the analytic model (static poses under a slow push,
mocap-like noise), so no MuJoCo is involved. Prints JSON.
"""

from __future__ import annotations

import json
import statistics
import time

import numpy as np

from estimators import AnalyticModel, MeasurementLog
from estimators.kinematics import tip_position, tip_rotation
from estimators.observers import ESTIMATORS
from models import load_robot

__all__ = ["synthetic_log", "main"]


def synthetic_log(model, n: int, *, rate: float = 120.0, seed: int = 0) -> MeasurementLog:
    """n samples at ``rate`` Hz: a pose sweep with 0.2 mm tip noise; (N,) arrays."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    q = np.stack([0.3 + 0.1 * np.sin(0.5 * t), 0.05 * np.cos(0.3 * t),
                  np.full(n, model.params.length - 5e-6)], axis=1)
    pos = tip_position(q) + rng.normal(scale=2e-4, size=(n, 3))
    rot = tip_rotation(q)
    tensions = np.column_stack([np.full(n, 4.905), np.zeros(n), np.zeros(n)]) + rng.normal(scale=0.01, size=(n, 3)).clip(0)
    return MeasurementLog(time=t, tip_position=pos, tip_rotation=rot, tensions=np.abs(tensions))


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(args) -> int:
    model = AnalyticModel(load_robot("paper-7disc"), modulus="eq46")
    n_update = 200 if args.quick else 2000
    n_batch = 10_000 if args.quick else 200_000
    log_u = synthetic_log(model, n_update)
    samples = [log_u[i] for i in range(n_update)]
    log_b = synthetic_log(model, n_batch)
    out = {"robot": "paper-7disc", "update_samples": n_update, "batch_samples": n_batch,
           "repeats": args.repeats, "estimators": {}}
    for name, cls in ESTIMATORS.items():
        est = cls(model, lc_mode="constant")

        def loop():
            est.reset()
            for m in samples:
                est.update(m)

        t_loop = _median_time(loop, args.repeats)
        t_batch = _median_time(lambda: est.batch(log_b), args.repeats)
        out["estimators"][name] = {
            "update_us_median": 1e6 * t_loop / n_update,
            "batch_samples_per_s_median": n_batch / t_batch,
            "target_update_us": 10.0, "target_batch_samples_per_s": 1e6,
        }
    print(json.dumps(out, indent=2))
    return 0
