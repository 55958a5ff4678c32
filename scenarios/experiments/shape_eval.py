"""SAFE (shape-aware) vs IFS / EIFS / EFOGM on the twin: x-push and four other load cases.

    python -m scenarios.experiments.shape_eval [--cases x_push,push_3d,...] [--seeds 5] [--cache DIR]

Each case runs the twin once (7 discs, eq 46 material, friction on); the lab noise is then
drawn for every seed from the recorded truth with :class:`twin.sensors.Lab` (the twin's own
sensor model: the truth does not depend on the noise, the push being open-loop). Prints
JSON: per case the MAE (Fx, Fy, Fz, |ΔF|, N) over the push window of every estimator on
the same logs (mean over seeds), SAFE's NEES over seeds and its cost per update. SAFE's
settings are its constructor defaults, chosen on the cases other than the x-push.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import time

import numpy as np

CASES = {
    # name: direction, peak N, kg on cable, cable, ramp s, hold s, unload
    "x_push": dict(direction=(1.0, 0.0, 0.0), force=1.5, mass=0.5, cable=1, ramp=20.0, hold=1.0, unload=False),
    "push_3d": dict(direction=(0.8, 0.3, -0.52), force=1.5, mass=0.5, cable=1, ramp=20.0, hold=1.0, unload=False),
    "y_push": dict(direction=(0.0, 1.0, 0.0), force=1.0, mass=0.5, cable=1, ramp=20.0, hold=1.0, unload=False),
    "load_unload_c3": dict(direction=(1.0, 0.0, 0.0), force=1.0, mass=0.8, cable=3, ramp=10.0, hold=1.0, unload=True),
    "dynamic": dict(direction=(0.6, -0.8, 0.0), force=1.0, mass=0.5, cable=1, ramp=2.0, hold=0.5, unload=True),
}
PREROLL = 1.0
NOISE = dict(position_noise=0.2e-3, orientation_noise=5e-3, tension_noise=0.01)
MOCAP_RATE = 120.0
ROBOT = "paper-7disc"
LAW = "eq46"


def profile(case: dict, t: np.ndarray) -> np.ndarray:
    """Push magnitude (N,) N at times t (s after the pre-roll start)."""
    s = np.asarray(t, dtype=float) - PREROLL
    f = case["force"] * np.clip(s / case["ramp"], 0, 1)
    if case["unload"]:
        f = f * (1 - np.clip((s - case["ramp"] - case["hold"]) / case["ramp"], 0, 1))
    return f


def duration(case: dict) -> float:
    return PREROLL + case["ramp"] * (2 if case["unload"] else 1) + case["hold"]


def simulate(case: dict):
    """Twin run: (times (N,) s after the push clock start, list of Truth)."""
    from twin import Twin

    masses = [0.0, 0.0, 0.0]
    masses[case["cable"] - 1] = case["mass"]
    twin = Twin.from_robot(ROBOT, material=LAW, friction=True, mocap_rate=MOCAP_RATE,
                           hanging_masses=tuple(masses), seed=0)
    twin.settle()
    t0 = twin.time
    d = np.asarray(case["direction"]) / np.linalg.norm(case["direction"])

    def on_sample(tw, m):
        f = profile(case, np.array([m.time - t0 + 0.5 / MOCAP_RATE]))[0]
        tw.set_tip_wrench(np.concatenate([f * d, np.zeros(3)]))

    samples = twin.run(duration(case), callback=on_sample)
    return np.array([m.time - t0 for m in samples]), [m.truth for m in samples]


def noisy_log(times, truths, seed: int, noise: dict = NOISE):
    """MeasurementLog of the lab's readings of ``truths`` with noise seed ``seed``."""
    from twin.sensors import Lab

    from .lab import to_log

    lab, rng = Lab(**noise), np.random.default_rng(seed)
    return to_log([lab.measure(rng, t, tr) for t, tr in zip(times, truths)])


def _mae(est: np.ndarray, true: np.ndarray, window: np.ndarray) -> dict:
    err = est[window] - true[window]
    return {**{ax: float(np.mean(np.abs(err[:, a]))) for a, ax in enumerate("xyz")},
            "norm": float(np.mean(np.linalg.norm(err, axis=1)))}


def _cc_estimators(log, robot, priors: dict):
    from estimators import AnalyticModel
    from estimators.observers import ESTIMATORS

    model = AnalyticModel(robot, modulus=LAW, friction=True, routing="chord")
    for prior_name, prior in priors.items():
        for name, cls in ESTIMATORS.items():
            for mode in cls.lc_modes:
                yield f"{name}/{mode}/{prior_name}", cls(model, lc_mode=mode, q_source="orientation",
                                                         prior=prior).batch(log).wrench[:, :3]


def evaluate(name: str, case: dict, seeds: int, cache: str | None) -> dict:
    from estimators.projection import PAPER_PRIOR, Prior
    from estimators.shape import FORCE_PRIOR, SAFE
    from models import load_robot

    robot = load_robot(ROBOT)
    path = os.path.join(cache, f"{name}.pkl") if cache else None
    if path and os.path.exists(path):
        with open(path, "rb") as fh:
            times, truths = pickle.load(fh)
    else:
        times, truths = simulate(case)
        if path:
            os.makedirs(cache, exist_ok=True)
            with open(path, "wb") as fh:
                pickle.dump((times, truths), fh)
    window = times >= PREROLL - 1e-9
    true_f = np.array([tr.wrench[:3] for tr in truths])
    cc_priors = {"force": FORCE_PRIOR}
    safe_priors = {"force": FORCE_PRIOR}
    if name == "x_push":
        cc_priors["paper"] = PAPER_PRIOR
    if case["direction"][2] == 0.0:  # IFS's prior Fz = 0 holds: SAFE with it too
        safe_priors["fz0"] = Prior(selection=np.diag([0.0, 0, 1, 1, 1, 1]), target=np.zeros(6))
    mae: dict = {}
    nees, cost = [], []
    for seed in range(seeds):
        log = noisy_log(times, truths, seed)
        for label, f in _cc_estimators(log, robot, cc_priors):
            mae.setdefault(label, []).append(_mae(f, true_f, window))
        for prior_name, prior in safe_priors.items():
            safe = SAFE(robot, modulus=LAW, prior=prior)
            start = time.perf_counter()
            out = safe.batch(log)
            if prior_name == "force":
                cost.append((time.perf_counter() - start) / len(log))
                err = out.wrench[:, :3] - true_f
                cov = out.covariance[:, :3, :3]
                nees.append(np.einsum("ni,ni->n", err, np.linalg.solve(cov, err[..., None])[..., 0]))
            mae.setdefault(f"SAFE/{prior_name}", []).append(_mae(out.wrench[:, :3], true_f, window))
    mean = {k: {ax: float(np.mean([v[ax] for v in vals])) for ax in vals[0]} for k, vals in mae.items()}
    cc = {k: v for k, v in mean.items() if not k.startswith("SAFE") and "/oracle/" not in k}
    best = min(cc, key=lambda k: cc[k]["norm"])
    # same information: Fz free (EIFS, EFOGM) vs SAFE/force; Fz = 0 (IFS) vs SAFE/fz0
    free = min((k for k in cc if not k.startswith("IFS/")), key=lambda k: cc[k]["norm"])
    ifs = min((k for k in cc if k.startswith("IFS/")), key=lambda k: cc[k]["norm"])
    ratios = {"SAFE/force over best EIFS/EFOGM": mean["SAFE/force"]["norm"] / cc[free]["norm"],
              "best SAFE over best CC": min(v["norm"] for k, v in mean.items() if k.startswith("SAFE"))
              / cc[best]["norm"]}
    if "SAFE/fz0" in mean:
        ratios["SAFE/fz0 over best IFS"] = mean["SAFE/fz0"]["norm"] / cc[ifs]["norm"]
    nees = np.array(nees)[:, window]
    avg = nees.mean(axis=0)                                # per sample, averaged over seeds
    from scipy.stats import chi2

    lo, hi = chi2.ppf([0.025, 0.975], 3 * seeds) / seeds
    return {"case": case, "n_samples": int(len(times)), "seeds": seeds, "mae_N": mean,
            "best_cc": best, "best_eifs_efogm": free, "best_ifs": ifs, "norm_ratios": ratios,
            "nees": {"mean": float(nees.mean()), "dof": 3, "interval_95_seed_mean": [float(lo), float(hi)],
                     "fraction_in_interval": float(np.mean((avg >= lo) & (avg <= hi)))},
            "safe_ms_per_update": 1e3 * float(np.median(cost))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m scenarios.experiments.shape_eval", description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES), help=f"comma-separated, from {', '.join(CASES)}")
    ap.add_argument("--seeds", type=int, default=5, help="noise seeds per case (>= 1)")
    ap.add_argument("--cache", default=None, help="directory for the twin runs (reused when present)")
    args = ap.parse_args(argv)
    names = [c for c in args.cases.split(",") if c]
    bad = [c for c in names if c not in CASES]
    if bad or args.seeds < 1:
        ap.error(f"unknown case(s) {bad} (allowed {list(CASES)}) or seeds = {args.seeds} < 1")
    out = {"robot": ROBOT, "material": LAW, "noise": NOISE, "mocap_rate_hz": MOCAP_RATE,
           "cases": {c: evaluate(c, CASES[c], args.seeds, args.cache) for c in names}}
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
