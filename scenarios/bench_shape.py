"""Cost per update of SAFE next to EIFS and EFOGM on the same twin log, one process (JSON).

    python -m scenarios.bench_shape [--samples 600] [--repeat 3]

The log: the twin's y-push of :mod:`scenarios.shape_eval` (first ``samples`` samples),
one noise seed. Times are the best of ``repeat`` runs of ``update`` over every sample.
"""

from __future__ import annotations

import argparse
import json
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="bench_shape", description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=600, help="samples timed (>= 10)")
    ap.add_argument("--repeat", type=int, default=3, help="runs, best taken (>= 1)")
    args = ap.parse_args(argv)
    if args.samples < 10 or args.repeat < 1:
        ap.error(f"samples = {args.samples} must be >= 10 and repeat = {args.repeat} >= 1")
    from estimators import AnalyticModel
    from estimators.observers import EFOGM, EIFS
    from estimators.shape import SAFE
    from models import load_robot

    from .shape_eval import CASES, LAW, ROBOT, noisy_log, simulate

    case = dict(CASES["y_push"], ramp=args.samples / 120.0)
    times, truths = simulate(case)
    log = noisy_log(times[: args.samples], truths[: args.samples], 0)
    samples = [log[i] for i in range(len(log))]
    robot = load_robot(ROBOT)
    model = AnalyticModel(robot, modulus=LAW, friction=True, routing="chord")
    out = {"samples": len(samples)}
    for name, make in (("EIFS", lambda: EIFS(model, q_source="orientation")),
                       ("EFOGM", lambda: EFOGM(model, q_source="orientation")),
                       ("SAFE", lambda: SAFE(robot, modulus=LAW))):
        best = float("inf")
        for _ in range(args.repeat):
            est = make()
            start = time.perf_counter()
            for m in samples:
                est.update(m)
            best = min(best, (time.perf_counter() - start) / len(samples))
        out[f"{name}_ms_per_update"] = 1e3 * best
    out["SAFE_over_EIFS"] = out["SAFE_ms_per_update"] / out["EIFS_ms_per_update"]
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
