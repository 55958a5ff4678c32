"""``ctwin bench sweep``: sweep throughput (points/s) on 1 vs 2 local workers, JSON.

The same points (hanging-weights on paper-3disc, identical work, seeds 0..N-1) are swept
with 1 and with 2 worker processes, alternately, ``--repeats`` times. Reported: the median
throughput of each and their ratio (target >= 1.8; also best-of-repeats); the median
compute time of one point; the start-up of a fresh worker (imports, once per worker) and
the ratio it allows at most; how loaded the machine was: the 1-min load average before
each run and the CPU share the workers got (CPU s / (wall s x workers), below 1 when other
processes took the cores), with the ratio over the uncontended runs alone.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from scenarios.sweeps.sweep import run_sweep
from models.validation import integer
from scenarios.sweeps.sweep_points import plan_sweep

__all__ = ["add_arguments", "main", "TARGET_RATIO"]

TARGET_RATIO = 1.8
_UNCONTENDED = 0.95  # CPU share above which a run counts as not slowed by other processes


def add_arguments(parser) -> None:
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats (median reported)")
    parser.add_argument("--quick", action="store_true", help="few short points (smoke test)")
    parser.add_argument("--points", type=int, metavar="N", help="points per sweep, 2..1000 (default 24; quick 4)")


def _sweep_seconds(module, points, workers: int) -> tuple[float, list, float]:
    """(wall s, per-point wall s, CPU share of the workers)."""
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
        c0, t0 = os.times(), time.perf_counter()
        report = run_sweep(module, points, Path(tmp), workers=workers)
        dt, c1 = time.perf_counter() - t0, os.times()
    # CPU the (reaped) workers got, per worker and second: < 1 when others took the cores
    cpu = (c1.children_user + c1.children_system - c0.children_user - c0.children_system)
    share = cpu / (dt * workers)
    failed = [r for r in report.records if r["status"] != "ok"]
    if failed:
        raise RuntimeError(f"bench point failed: {failed[0]['error']}")
    return dt, [r["wall_s"] for r in report.records], share


def main(args) -> int:
    repeats = integer("--repeats", args.repeats, 1, 100)
    given = getattr(args, "points", None)
    n = (4 if args.quick else 24) if given is None else integer("--points", given, 2, 1000)
    weights = [100.0, 200.0] if args.quick else [100.0 * k for k in range(1, 9)]
    overrides = {"weights_g": weights, "measure_s": 0.1 if args.quick else 0.5}
    module, points = plan_sweep("hanging-weights", robots=["paper-3disc"], overrides=overrides,
                                seeds=n)
    load_before = os.getloadavg()
    times, loads, shares = {1: [], 2: []}, {1: [], 2: []}, {1: [], 2: []}
    point_s = []
    for k in range(repeats):
        for w in ((1, 2) if k % 2 == 0 else (2, 1)):  # alternate: equal share of load drift
            loads[w].append(os.getloadavg()[0])
            dt, walls, share = _sweep_seconds(module, points, w)
            times[w].append(dt)
            shares[w].append(share)
            # the first point of each worker includes its imports: steady-state points only
            point_s += sorted(walls)[: n - w]
    load_after = os.getloadavg()
    t_point = statistics.median(point_s)
    startup = _sweep_seconds(module, points[:1], 1)[0]
    startup -= t_point  # a 1-point sweep = worker start-up + one point
    rate = {w: n / statistics.median(ts) for w, ts in times.items()}
    ratio = rate[2] / rate[1]
    # the same ratio over the runs whose workers had the cores (CPU share >= 0.95) only
    free = {w: [t for t, c in zip(times[w], shares[w]) if c >= _UNCONTENDED] for w in times}
    ratio_free = (statistics.median(free[1]) / statistics.median(free[2])
                  if free[1] and free[2] else None)
    # ideal 2-worker gain with an equal start-up S in both: (S + N t) / (S + N t / 2)
    bound = (startup + n * t_point) / (startup + n * t_point / 2)
    out = {
        "scenario": "hanging-weights", "robot": "paper-3disc", "point_config": overrides,
        "points": n, "repeats": repeats, "cpu_count": os.cpu_count(),
        "points_per_s": {"1_worker": rate[1], "2_workers": rate[2]},
        "sweep_s": {"1_worker": times[1], "2_workers": times[2]},
        "loadavg_1min_at_start": {"1_worker": loads[1], "2_workers": loads[2]},
        "worker_cpu_share": {"1_worker": shares[1], "2_workers": shares[2]},
        "ratio": ratio, "ratio_best_of_repeats": min(times[1]) / min(times[2]),
        "ratio_uncontended_runs": ratio_free,
        "n_uncontended_runs": {"1_worker": len(free[1]), "2_workers": len(free[2])},
        "target_ratio": TARGET_RATIO, "meets_target": ratio >= TARGET_RATIO,
        "point_s_median": t_point, "worker_startup_s": startup,
        "ratio_bound_from_startup": bound,
        "loadavg_1min_before_after": [load_before[0], load_after[0]],
    }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(prog="python -m scenarios.bench.sweep", description=__doc__)
    add_arguments(parser)
    sys.exit(main(parser.parse_args()))
