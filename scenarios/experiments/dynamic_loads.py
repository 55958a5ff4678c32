"""Dynamic loads: EIFS vs EFOGM under a push step, sinusoidal pushes and an impact, per Kp.

EFOGM's momentum term is meant to matter when the load changes fast. For each push profile
(step; sine F_max/2 (1 − cos 2πft) at 0.5–5 Hz; a 50 ms half-sine impact) the 7-disc twin
(default lab noise, 500 g on cable 1, push along +X, 1.5 N peak) is run once; EIFS and
EFOGM at several gains Kp then estimate from the same log (oracle Lc, so the comparison is
about the dynamics, not the axial row). Printed as JSON: MAE of Fx and of |ΔF| over the
push, N, per case and observer. ``--calibration FILE`` gives the estimators a calibration
(``ctwin calibrate``): its E(β), μ, gauge correction and, with a step response, the identified
bending inertia and damping (docs/calibration.md); default: the nominal preset.

    python -m scenarios.experiments.dynamic_loads [--quick] [--seed N] [--calibration FILE]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys

from models import load_robot
from scenarios.experiments import push_pipeline as pp
from scenarios.experiments.estimator_params import corrected_log

__all__ = ["CASES", "KP", "run_case", "main"]

# name -> push config overrides (ramp_s = the profile's duration before the hold)
CASES = {"step": {"push_profile": "step", "ramp_s": 2.0},
         **{f"sine {f:g} Hz": {"push_profile": "sine", "push_frequency_hz": f, "ramp_s": max(2.0, 3.0 / f)}
            for f in (0.5, 1.0, 2.0, 5.0)},
         "impact 50 ms": {"push_profile": "impact", "impact_s": 0.05, "ramp_s": 1.0}}
KP = (3.0, 12.0, 48.0)


def run_case(overrides: dict, *, robot, seed: int, kps=KP, calibration: str = "") -> dict:
    """{"EIFS": {"x", "norm"}, "EFOGM Kp=k": {...}} MAE in N for one push profile; ``calibration``:
    a calibration TOML for the estimators ("": the nominal preset)."""
    config = pp.PushConfig(preroll_s=0.5, hold_s=0.5, simulate_model=False, estimators=("EIFS",),
                           lc_modes=("oracle",), frame_interval_s=100.0, calibration=calibration,
                           estimator_params="calibrated" if calibration else "nominal", **overrides)
    run = pp.simulate(config, robot=robot, seed=seed)
    params = pp.estimator_parameters(config, robot, run.material, seed)
    log, out = corrected_log(run.log, params), {}
    for kp in (None, *kps):
        cfg = config if kp is None else dataclasses.replace(config, estimators=("EFOGM",), kp=kp)
        for key, sc in pp.score(run, pp.estimate(log, pp.observers(cfg, params.model))).items():
            out["EIFS" if kp is None else f"EFOGM Kp={kp:g}"] = {"x": round(float(sc.mae[0]), 4),
                                                                "norm": round(sc.mae_norm, 4)}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m scenarios.experiments.dynamic_loads",
                                     description=__doc__.strip().splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="step and one sine only")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--calibration", default="", help="calibration TOML for the estimators")
    args = parser.parse_args(argv)
    robot = load_robot("paper-7disc")
    cases = {k: v for k, v in CASES.items() if not args.quick or k in ("step", "sine 2 Hz")}
    result = {}
    for name, o in cases.items():
        try:
            result[name] = run_case(o, robot=robot, seed=args.seed, calibration=args.calibration)
        except ValueError as err:   # e.g. the twin's gauges reading a cable far below 0 N
            result[name] = {"error": str(err)}
    print(json.dumps({"robot": robot.name, "seed": args.seed, "lc_mode": "oracle",
                      "estimator_params": args.calibration or "nominal", "mae_N": result}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
