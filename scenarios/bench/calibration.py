"""``ctwin bench calibration``: what the calibrated default costs, JSON (one process, one run each).

* ``protocols``: the ``calibrate`` default protocol and the separate run's
  (``estimator_params.SEPARATE_PROTOCOL``) on the as-built robot 0, noise seed 1000: CPU and wall
  seconds, and where the simulated time goes (settling vs the averaging windows, summed over
  the levels) with the wall time of each;
* ``cache``: reading the separate run back from a fresh on-disk cache (a temporary directory);
* ``x-push``: the default x-push (``--quick``: a 2 s ramp) with ``nominal`` parameters, with
  ``calibrated`` ones from the warm cache, and with a cold cache (the separate run included).

The machine is shared: compare the numbers of one invocation with each other, not across runs.
"""

from __future__ import annotations

import json
import os
import tempfile
import time

from models import load_robot
from scenarios.experiments import calibrate, estimator_params, x_push
from scenarios.experiments.calibration_cache import CACHE_ENV
from scenarios.experiments.materials import twin_material
from scenarios.io.config import load_config
from twin import Twin

__all__ = ["main"]


def _timed(fn):
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return out, {"wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu}


def _protocol(robot, config, seed: int) -> dict:
    """The protocol on a fresh twin (as ``calibrate.identify``), settle and window time separated."""
    material = twin_material(config.material, robot)
    twin = Twin.from_robot(robot, as_built=config.as_built, material=material, friction=config.friction,
                           mocap_rate=config.mocap_rate, mocap_position_noise=config.mocap_position_noise,
                           mocap_orientation_noise=config.mocap_orientation_noise,
                           tension_noise=config.tension_noise, seed=seed)
    spent = {"settle": [0.0, 0.0, 0], "window": [0.0, 0.0, 0]}   # simulated s, wall s, calls
    settle, run = twin.settle, twin.run

    def timed(kind, fn, *args, **kwargs):
        t0, sim0 = time.perf_counter(), twin.time
        out = fn(*args, **kwargs)
        spent[kind][0] += twin.time - sim0
        spent[kind][1] += time.perf_counter() - t0
        spent[kind][2] += 1
        return out

    twin.settle = lambda **kw: timed("settle", settle, **kw)
    twin.run = lambda d, **kw: timed("window", run, d, **kw)
    data, cost = _timed(lambda: calibrate.collect(twin, config))
    _, fit = _timed(lambda: calibrate.calibrate_hanging_weights(robot, data, routing=config.routing))
    return {**cost, "fit_wall_s": fit["wall_s"], "levels": int(len(data.mass)),
            **{f"{k}_simulated_s": v[0] for k, v in spent.items()},
            **{f"{k}_wall_s": v[1] for k, v in spent.items()}, "settles": spent["settle"][2]}


def main(args) -> int:
    robot = load_robot("paper-7disc")
    material = twin_material("auto", robot)
    out: dict = {"robot": robot.name, "seed": 1000, "protocols": {}}
    separate = estimator_params.separate_protocol(material=material, friction=True, routing="arc", as_built=0)
    cases = {"separate": separate} if args.quick else {"default": calibrate.CalibrateConfig(material=material),
                                                       "separate": separate}
    for name, config in cases.items():
        out["protocols"][name] = _protocol(robot, config, 1000)
    saved = os.environ.get(CACHE_ENV)
    with tempfile.TemporaryDirectory() as tmp:
        os.environ[CACHE_ENV] = tmp
        try:
            ramp = 2.0 if args.quick else 20.0
            config = load_config(x_push.CONFIG, None, {"ramp_s": ramp})
            nominal = load_config(x_push.CONFIG, None, {"ramp_s": ramp, "estimator_params": "nominal"})
            warm_up = {"preroll_s": 0.1, "ramp_s": 0.3, "hold_s": 0.0, "estimator_params": "nominal"}
            x_push.run(load_config(x_push.CONFIG, None, warm_up), robot=robot, seed=0)   # numba caches loaded
            estimator_params._CACHE.clear()
            _, cold = _timed(lambda: x_push.run(config, robot=robot, seed=0))
            estimator_params._CACHE.clear()   # a new process: the calibration comes from disk
            _, read = _timed(lambda: estimator_params.separate_calibration(robot, seed=0, material=material,
                                                                           friction=True, routing="arc"))
            _, warm = _timed(lambda: x_push.run(config, robot=robot, seed=0))
            _, nom = _timed(lambda: x_push.run(nominal, robot=robot, seed=0))
        finally:
            if saved is None:
                del os.environ[CACHE_ENV]
            else:
                os.environ[CACHE_ENV] = saved
    out["cache"] = {"read_wall_s": read["wall_s"]}
    out["x-push"] = {"ramp_s": ramp, "nominal": nom, "calibrated_warm_cache": warm, "calibrated_cold_cache": cold,
                     "warm_over_nominal_wall": warm["wall_s"] / nom["wall_s"],
                     "cold_over_nominal_wall": cold["wall_s"] / nom["wall_s"]}
    print(json.dumps(out, indent=1))
    return 0
