"""Analytic dynamics benchmark: CPU µs per fixed RK4 step of the compiled loop
(``estimators._dynamics._rk4``, four right-hand sides per step) on the x-push profile, the
same over the whole ``AnalyticModel.simulate`` call (forcing at the stage times included),
µs per right-hand side of a batch (``forward_batch``), and the cold and warm JIT start of the
dynamics alone (fresh interpreters: ``import estimators`` plus one RK4 simulation and one
``forward_dynamics``, with an empty ``NUMBA_CACHE_DIR`` and then with the cache that run
left; skipped with ``--quick``).

Input: the x-push analytic simulation (``scenarios.bench.estimators.xpush_simulation``:
paper-7disc, eq46, 500 g on cable 1, 0 → 1.5 N along +X over 20 s, step 1e-4 s), and the same
with lab-like tensions (``rk4_measured_tensions``: every cable's tension with N(0, 0.01 N)
noise per 120 Hz sample, clipped at 0 and interpolated, as the simulated Lc integrates a lab
log: cables 2 and 3 mostly non-zero and γ moving, so the right-hand side's shortcuts for zero
tensions and a fixed γ rarely apply). CPU time (``time.process_time``), medians over
repeats. Prints JSON.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from estimators import AnalyticModel, _dynamics
from models import load_robot
from scenarios.bench.estimators import xpush_simulation
from scenarios.experiments.push_pipeline import push_profile
from scenarios.experiments.x_push import XPushConfig

__all__ = ["rk4_loop", "main"]

STEP = 1e-4  # s, the push experiments' RK4 step
_START = """import time
t, c = time.perf_counter(), time.process_time()
import numpy as np
from estimators import AnalyticModel
from models import load_robot
m = AnalyticModel(load_robot("paper-7disc"), modulus="eq46", hanging_masses=(0.5, 0, 0))
q0 = m.solve_static(np.zeros(3))
m.simulate([0.0, 0.01], q0, np.zeros(3), np.zeros(3), lambda s: np.zeros((np.size(s), 6)), method="RK4", step=1e-3,
           vectorized=True)
m.forward_dynamics(q0, np.zeros(3), np.ones(3))
print(time.perf_counter() - t, time.process_time() - c)
"""


def _median_cpu(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        c = time.process_time()
        fn()
        times.append(time.process_time() - c)
    return statistics.median(times)


def _measured_tensions_simulation():
    """The x-push analytic simulation with lab-like tensions (seeded noise, see the module doc)."""
    config = XPushConfig()
    model = AnalyticModel(load_robot("paper-7disc"), modulus="eq46", hanging_masses=(config.hanging_mass_kg, 0, 0),
                          friction=config.friction, routing=config.routing)
    n = int(round((config.ramp_s + config.hold_s) * config.mocap_rate))
    t = np.arange(n + 1) / config.mocap_rate
    noise = np.random.default_rng(0).normal(scale=0.01, size=(n + 1, 3)).clip(0.0)

    def tensions(s):  # times (S,) → (S, 3) N
        return np.stack([np.interp(s, t, noise[:, j]) for j in range(3)], axis=1)

    def wrench(s):  # times (S,) → (S, 6) along +X
        w = np.zeros((np.size(s), 6))
        w[:, 0] = push_profile(config, np.atleast_1d(s))
        return w

    return model.simulate(t, model.solve_static(np.zeros(3)), np.zeros(3), tensions, wrench, method="RK4", step=STEP,
                          vectorized=True)


def rk4_loop(repeats: int, quick: bool, simulation=None) -> dict:
    """µs per RK4 step: the compiled loop alone (its captured arguments) and the whole simulate."""
    simulation = simulation or (lambda: xpush_simulation("RK4", step=STEP))
    calls = []
    original = _dynamics._rk4

    def capture(*args):  # copies: the caller shifts y (its y0 rows) in place after the run
        calls.append(tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args))
        return original(*args)

    _dynamics._rk4 = capture
    try:
        traj = simulation()
    finally:
        _dynamics._rk4 = original
    if quick:
        calls = calls[:1]
    steps = sum(int(np.sum(args[3])) for args in calls)
    loop = _median_cpu(lambda: [original(*args) for args in calls], repeats)
    whole = _median_cpu(simulation, 1 if quick else repeats)
    return {"step_s": STEP, "steps": steps, "runs": len(calls), "rk4_loop_us_per_step": loop / steps * 1e6,
            "simulate_us_per_step": whole / (traj.nfev // 4) * 1e6, "simulate_nfev": int(traj.nfev)}


def rhs_batch(repeats: int, n: int) -> dict:
    """µs per right-hand side evaluated by forward_batch over n random states."""
    model = AnalyticModel(load_robot("paper-7disc"), modulus="eq46", hanging_masses=(0.5, 0, 0))
    rng = np.random.default_rng(0)
    q = np.stack([rng.uniform(0.1, 0.6, n), rng.uniform(-np.pi, np.pi, n), np.full(n, model.params.length)], axis=1)
    qd, f = rng.normal(scale=[0.5, 2.0, 1e-3], size=(n, 3)), rng.uniform(0, 10, (n, 3))
    w = np.zeros((n, 6))
    w[:, 0] = 1.0
    par = model.record.packed
    _dynamics.forward_batch(par, q, qd, f, w, True)
    cpu = _median_cpu(lambda: _dynamics.forward_batch(par, q, qd, f, w, True), repeats)
    return {"states": n, "forward_us_per_state": cpu / n * 1e6}


def jit_start() -> dict:
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold", "warm"):
            res = subprocess.run([sys.executable, "-c", _START], env=env, check=True, capture_output=True, text=True)
            wall, cpu = (float(x) for x in res.stdout.split()[-2:])
            out[label] = {"wall_s": wall, "cpu_s": cpu}
    return out


def main(args) -> int:
    repeats = args.repeats
    report = {"rk4": rk4_loop(repeats, args.quick),
              "rk4_measured_tensions": rk4_loop(repeats, args.quick, _measured_tensions_simulation),
              "rhs": rhs_batch(repeats, 2000 if args.quick else 20000)}
    if not args.quick:
        report["jit_start_dynamics"] = jit_start()
    print(json.dumps(report, indent=2))
    return 0
