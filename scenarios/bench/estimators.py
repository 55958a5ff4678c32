"""Estimator benchmark: µs per ``update`` (steady state), batch samples per second (wall and
CPU time of the process: on a shared machine the CPU figure is the one that does not depend
on the other jobs), import time, the JIT start of the estimators and of the twin, and the
analytic simulation of the x-push profile.

Input: a synthetic 7-disc log from the analytic model (static poses under a slow push,
mocap-like noise), so no MuJoCo is involved in the throughput figures. JIT start is measured
in fresh interpreters with an empty ``NUMBA_CACHE_DIR`` (cold: compiles) and again with the
cache that run left (warm: loads): ``import estimators.observers``, the first calls (every
observer's update and batch, one RK4 simulation), and for the twin ``from twin import Twin``
plus the first friction + NiTi step (skipped with ``--quick``); ``stale_cache_check_ms`` is
the cost of :func:`models.jit_cache.clear_stale_cache` per package import on a warm cache. The x-push profile (paper-7disc, eq46, 500 g on cable 1, 0 → 1.5 N
along +X over 20 s) is simulated with the compiled RK4 the scenario uses and with
solve_ivp LSODA on the compiled right-hand side. Prints JSON (medians over repeats).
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

from estimators import AnalyticModel, MeasurementLog
from estimators.kinematics import tip_position, tip_rotation
from estimators.observers import ESTIMATORS
from models import jit_cache, load_robot

from scenarios.experiments.push_pipeline import push_profile
from scenarios.experiments.x_push import XPushConfig

__all__ = ["synthetic_log", "xpush_simulation", "main"]

_IMPORT = "import time; t = time.perf_counter(); import estimators.observers; print(time.perf_counter() - t)"
_FIRST_CALLS = """import time
import numpy as np
from estimators import AnalyticModel
from estimators.observers import ESTIMATORS
from models import load_robot
from scenarios.bench.estimators import synthetic_log
model = AnalyticModel(load_robot("paper-7disc"), modulus="eq46", hanging_masses=(0.5, 0, 0))
log = synthetic_log(model, 20)
t, c = time.perf_counter(), time.process_time()
for cls in ESTIMATORS.values():
    est = cls(model)
    est.update(log[0])
    est.batch(log)
model.simulate([0.0, 0.01], model.solve_static(np.zeros(3)), np.zeros(3), np.zeros(3),
               lambda s: np.zeros((np.size(s), 6)), method="RK4", step=1e-3, vectorized=True)
print(time.perf_counter() - t, time.process_time() - c)
"""
_TWIN_START = ("import time; t0, c0 = time.perf_counter(), time.process_time(); from twin import Twin; "
               "t = Twin.from_robot('paper-7disc', friction=True, material='niti', hanging_masses=(0.5, 0, 0)); "
               "t.step(1); print(time.perf_counter() - t0, time.process_time() - c0)")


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


def _median_time(fn, repeats: int) -> tuple[float, float]:
    """Median wall and median CPU (process) seconds of ``fn()``."""
    walls, cpus = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus)


def _fresh(code: str, env: dict) -> list[float]:
    """The numbers (s) ``code`` prints on its last line, run in a fresh interpreter."""
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True, text=True)
    return [float(v) for v in out.stdout.strip().splitlines()[-1].split()]


def _wall_cpu(runs: list[list[float]]) -> dict:
    return {"wall_s_median": statistics.median(r[0] for r in runs), "cpu_s_median": statistics.median(r[1] for r in runs)}


def startup(repeats: int, *, twin: bool = True) -> dict:
    """Median import time, first-call times with a cold and a warm numba cache (wall and CPU s),
    for the estimators and (``twin``) the twin; the stale-cache check per package import, ms."""
    imports, cold, warm, twin_cold, twin_warm = [], [], [], [], []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            imports.append(_fresh(_IMPORT, env)[0])
            cold.append(_fresh(_FIRST_CALLS, env))
            warm.append(_fresh(_FIRST_CALLS, env))
            if twin:
                twin_cold.append(_fresh(_TWIN_START, env))
                twin_warm.append(_fresh(_TWIN_START, env))
    out = {"import_estimators_s_median": statistics.median(imports),
           "first_calls_cold_cache_s_median": statistics.median(r[0] for r in cold),
           "first_calls_warm_cache_s_median": statistics.median(r[0] for r in warm), "startup_repeats": repeats,
           "estimators_first_calls": {"cold": _wall_cpu(cold), "warm": _wall_cpu(warm)},
           "twin_import_and_first_step": {"cold": _wall_cpu(twin_cold), "warm": _wall_cpu(twin_warm)} if twin else None,
           "stale_cache_check_ms": {}}
    root = os.path.dirname(os.path.dirname(os.path.abspath(sys.modules["estimators"].__file__)))
    for package in ("estimators", "twin"):
        init = os.path.join(root, package, "__init__.py")
        jit_cache.clear_stale_cache(init)
        out["stale_cache_check_ms"][package] = 1e3 * _median_time(lambda: jit_cache.clear_stale_cache(init), 5)[0]
    return out


def xpush_simulation(method: str, **kwargs):
    """The analytic simulation of the x-push profile (as scenarios.experiments.push_pipeline): Trajectory."""
    config = XPushConfig()
    model = AnalyticModel(load_robot("paper-7disc"), modulus="eq46", hanging_masses=(config.hanging_mass_kg, 0, 0),
                          friction=config.friction, routing=config.routing)
    n = int(round((config.ramp_s + config.hold_s) * config.mocap_rate))
    t = np.arange(n + 1) / config.mocap_rate

    def wrench(s):  # times (S,) → (S, 6) along +X
        w = np.zeros((np.size(s), 6))
        w[:, 0] = push_profile(config, np.atleast_1d(s))
        return w

    one = (lambda s: wrench(s)[0]) if method != "RK4" else wrench
    return model.simulate(t, model.solve_static(np.zeros(3)), np.zeros(3), np.zeros(3), one, method=method,
                          vectorized=method == "RK4", **kwargs)


def simulation(repeats: int) -> dict:
    out = {}
    for label, method, kw in (("rk4_step_1e-4", "RK4", {"step": 1e-4}),
                              ("lsoda_compiled_rhs", "LSODA", {"rtol": 1e-6, "atol": 1e-9})):
        xpush_simulation(method, **kw)  # compile / load first
        times, nfev = [], []
        for _ in range(repeats):
            t0 = time.perf_counter()
            nfev.append(xpush_simulation(method, **kw).nfev)
            times.append(time.perf_counter() - t0)
        out[label] = {"s_median": statistics.median(times), "s_min": min(times), "s_max": max(times),
                      "nfev": sorted(set(nfev))}
    return out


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

        est.batch(log_b)  # compiled / loaded
        t_loop, c_loop = _median_time(loop, args.repeats)
        t_batch, c_batch = _median_time(lambda: est.batch(log_b), args.repeats)
        out["estimators"][name] = {
            "update_us_median": 1e6 * t_loop / n_update, "update_us_cpu_median": 1e6 * c_loop / n_update,
            "batch_samples_per_s_median": n_batch / t_batch, "batch_samples_per_s_cpu_median": n_batch / c_batch,
            "target_update_us": 10.0, "target_batch_samples_per_s": 2e6,
        }
    out["load_average"] = os.getloadavg()
    out["startup"] = startup(1 if args.quick else min(args.repeats, 3), twin=not args.quick)
    out["xpush_analytic_simulation"] = simulation(1 if args.quick else min(args.repeats, 3))
    print(json.dumps(out, indent=2))
    return 0
