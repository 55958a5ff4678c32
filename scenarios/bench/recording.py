"""Logging-overhead benchmark: x-push run time with and without rerun logging to an .rrd.

Targets: logging must not make a run more than 2x slower; the .rrd at most 1 MB per
simulated minute. Prints JSON with the median run time, the median logging time, the
ratio (run + log) / run and the recording's size per simulated minute.
"""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path

from models import load_robot
from scenarios.experiments import x_push
from scenarios.io.config import load_config
from scenarios.io.recording import close_recording, log_result, open_recording

__all__ = ["main"]


def main(args) -> int:
    robot = load_robot("paper-7disc")
    ramp = 1.0 if args.quick else 5.0
    config = load_config(x_push.CONFIG, None, {"ramp_s": ramp, "simulate_model": False})
    import rerun  # noqa: F401  (import cost excluded)

    runs, logs, size = [], [], 0
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        result = x_push.run(config, robot=robot, seed=0)
        runs.append(time.perf_counter() - t0)
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "x-push.rrd"
            t0 = time.perf_counter()
            rec = open_recording(rrd=path)
            log_result(result, rec, disc_radius=robot.disc_radius, disc_thickness=robot.disc_thickness)
            close_recording(rec)
            logs.append(time.perf_counter() - t0)
            size = path.stat().st_size
    run_s, log_s = statistics.median(runs), statistics.median(logs)
    print(json.dumps({"scenario": "x-push", "ramp_s": ramp, "samples": len(result.time),
                      "series": len(result.series), "frames": len(result.frames), "repeats": args.repeats,
                      "run_s_median": run_s, "log_s_median": log_s, "rrd_MB": size / 1e6,
                      "rrd_MB_per_sim_min": size / 1e6 / ((result.time[-1] - result.time[0]) / 60.0),
                      "target_MB_per_sim_min_max": 1.0,
                      "slowdown_ratio": (run_s + log_s) / run_s, "target_ratio_max": 2.0}, indent=2))
    return 0
