"""Cost per update of SAFE next to EIFS and EFOGM on the same twin log, one process (JSON).

    python -m scenarios.bench.shape [--case x_push] [--repeat 5]

The log: one case of :mod:`scenarios.experiments.shape_eval` (the whole twin run), one noise seed.
Per observer: the best of ``repeat`` runs of ``update`` over every sample (mean per update), the
median of all single updates over the runs, and each observer's worst single update. For SAFE
and SAFE-Fz0 also their ``batch`` over the log (one compiled call) against the step-by-step
Python path around the compiled linearisation (``SAFE._update_reference``), interleaved,
CPU time (``time.process_time``), medians of ``repeat``; both give the same numbers (checked).
And the construction: SAFE's smoothed moment table of the law (CPU ms, median), a SAFE
building its own and one given a shared table (as the observers of one run share it).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np


def _batch_against_reference(make, log, repeat: int) -> dict:
    """Median CPU s of ``make().batch(log)`` and of the ``_update_reference`` loop, interleaved."""
    samples = [log[i] for i in range(len(log))]
    fast, ref = [], []
    for _ in range(repeat):
        est = make()
        t0 = time.process_time()
        out = est.batch(log)
        fast.append(time.process_time() - t0)
        est.reset()
        t0 = time.process_time()
        loop = [est._update_reference(m) for m in samples]
        ref.append(time.process_time() - t0)
    if not np.array_equal(out.wrench, [e.wrench for e in loop]):
        raise RuntimeError("batch and the reference step loop disagree")
    t_fast, t_ref = statistics.median(fast), statistics.median(ref)
    return {"batch_s": t_fast, "batch_us_per_sample": 1e6 * t_fast / len(log),
            "reference_loop_s": t_ref, "batch_speedup_over_reference": t_ref / t_fast}


def _construction(make_table, make_safe, table, repeat: int) -> dict:
    """Median CPU ms of a moment-table build and of SAFE's constructor with and without a table."""
    def median_ms(fn):
        times = []
        for _ in range(repeat):
            t0 = time.process_time()
            fn()
            times.append(time.process_time() - t0)
        return 1e3 * statistics.median(times)

    return {"moment_table_build_ms": median_ms(make_table), "SAFE_init_ms": median_ms(make_safe),
            "SAFE_init_shared_table_ms": median_ms(lambda: make_safe(moment_table=table))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m scenarios.bench.shape", description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="x_push", help="a case of scenarios.experiments.shape_eval")
    ap.add_argument("--repeat", type=int, default=5, help="runs: best / median taken (>= 1)")
    args = ap.parse_args(argv)
    from ..experiments.shape_eval import CASES

    if args.case not in CASES or args.repeat < 1:
        ap.error(f"case = {args.case!r} must be one of {list(CASES)} and repeat = {args.repeat} >= 1")
    from estimators import AnalyticModel
    from estimators.observers import EFOGM, EIFS, SAFE_Fz0
    from estimators.shape import SAFE
    from models import load_robot

    from ..experiments.shape_eval import LAW, ROBOT, noisy_log, simulate

    times, truths = simulate(CASES[args.case])
    log = noisy_log(times, truths, 0)
    samples = [log[i] for i in range(len(log))]
    robot = load_robot(ROBOT)
    model = AnalyticModel(robot, modulus=LAW, friction=True, routing="chord")
    out = {"case": args.case, "samples": len(samples)}
    makers = {"EIFS": lambda: EIFS(model, q_source="orientation"),
              "EFOGM": lambda: EFOGM(model, q_source="orientation"),
              "SAFE": lambda: SAFE(robot, modulus=LAW),
              "SAFE-Fz0": lambda: SAFE_Fz0(robot, modulus=LAW)}
    for name, make in makers.items():
        best, worst, single = float("inf"), float("inf"), []
        for _ in range(args.repeat):
            est, slowest = make(), 0.0
            start = time.perf_counter()
            for m in samples:
                t0 = time.perf_counter()
                est.update(m)
                single.append(time.perf_counter() - t0)
                slowest = max(slowest, single[-1])
            best = min(best, (time.perf_counter() - start) / len(samples))
            worst = min(worst, slowest)
        out[f"{name}_ms_per_update"] = 1e3 * best
        out[f"{name}_median_update_ms"] = 1e3 * statistics.median(single)
        out[f"{name}_worst_update_ms"] = 1e3 * worst
    out["SAFE_over_EIFS"] = out["SAFE_ms_per_update"] / out["EIFS_ms_per_update"]
    for name in ("SAFE", "SAFE-Fz0"):
        out[f"{name}_batch"] = _batch_against_reference(makers[name], log, args.repeat)
    from estimators.shape.law import SmoothedMoment

    first = SAFE(robot, modulus=LAW)
    out["construction"] = _construction(lambda: SmoothedMoment(first.rod.law),
                                        lambda **kw: SAFE(robot, modulus=LAW, **kw), first.rod.moment, args.repeat)
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
