"""``ctwin bench main-job``: the x-push job over bare ``mj_step`` for the same steps, one process.

In one process, JIT warm (a 0.5 s x-push first): ``x_push.run`` with the default config
(``--quick``: a 1 s ramp) and bare ``mujoco.mj_step`` on the same generated MJCF for exactly
the physics steps the job took (``Twin.steps_all_twins``: every twin it built and stepped,
settling and any calibration twin included), interleaved over ``--repeats``; medians. The bare
steps start from the job's settled state with the push at half its peak. Reported beside the
ratio: the job's stages (``scenarios.experiments.stage_clock``: wall and CPU s, each observer's
batch under "estimate"), writing the outputs (not part of ``run``), the import of the command
in a fresh interpreter (timed, and ``-X importtime``'s self times summed per top-level package)
and the cold vs warm start of the compiled kernels (a fresh interpreter with an empty
``NUMBA_CACHE_DIR``, then again with it filled: import + a 0.5 s x-push); ``--quick`` skips
the fresh interpreters. Target: job / bare <= 4.
``python -m scenarios.bench.main_job`` = ``ctwin bench main-job``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy as np

from models import load_robot
from models.validation import integer
from scenarios.experiments import x_push
from scenarios.experiments.materials import twin_material
from scenarios.experiments.stage_clock import collect
from scenarios.io.config import load_config
from scenarios.io.results import write_outputs
from twin import Twin

__all__ = ["add_arguments", "main", "TARGET_RATIO", "bare_floor", "time_job", "importtime_by_package"]

TARGET_RATIO = 4.0
QUICK_RAMP_S, WARM_RAMP_S = 1.0, 0.5

_START = """
import json, sys, time
t0, c0 = time.perf_counter(), time.process_time()
from models import load_robot
from scenarios.experiments import x_push
from scenarios.io.config import load_config
t1, c1 = time.perf_counter(), time.process_time()
x_push.run(load_config(x_push.CONFIG, None, {"ramp_s": %r}), robot=load_robot("paper-7disc"), seed=0)
t2, c2 = time.perf_counter(), time.process_time()
print(json.dumps({"import_wall": t1 - t0, "import_cpu": c1 - c0, "first_run_wall": t2 - t1, "first_run_cpu": c2 - c1}))
"""


def time_job(config, robot, seed: int = 0, out_dir: str | None = None) -> dict:
    """One ``x_push.run``: wall and CPU s, the physics steps of every twin, stage times; and
    ``write_outputs`` into ``out_dir`` (timed apart) if given."""
    before = Twin.steps_all_twins
    with collect() as stages:
        wall, cpu = time.perf_counter(), time.process_time()
        result = x_push.run(config, robot=robot, seed=seed)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    out = {"wall": wall, "cpu": cpu, "steps": Twin.steps_all_twins - before, "stages": stages,
           "samples": len(result.time)}
    if out_dir is not None:
        t0 = time.perf_counter()
        write_outputs(result, out_dir)
        out["write_outputs"] = time.perf_counter() - t0
    return out


def bare_floor(config, robot, seed: int = 0):
    """(model, data) of the job's generated MJCF, settled under the weight, push at half its peak:
    the start state of the bare ``mj_step`` runs (the same twin options as the job's simulate stage)."""
    masses = np.zeros(3)
    masses[config.cable - 1] = config.hanging_mass_kg
    twin = Twin.from_robot(robot, as_built=None if config.as_built < 0 else config.as_built,
                           material=twin_material(config.material, robot), hysteresis=config.hysteresis,
                           friction=config.friction, gravity_on_robot=config.gravity_on_robot,
                           hanging_masses=tuple(masses), seed=seed)
    twin.settle()
    d = np.asarray(config.direction, dtype=float)
    twin.set_tip_wrench(np.concatenate([0.5 * config.force_max_N * d / np.linalg.norm(d), np.zeros(3)]))
    return twin.model, twin.data


def _time_bare(model, start, steps: int) -> tuple[float, float, bool]:
    data = mujoco.MjData(model)
    mujoco.mj_copyData(data, model, start)
    wall, cpu = time.perf_counter(), time.process_time()
    mujoco.mj_step(model, data, nstep=steps)
    return time.perf_counter() - wall, time.process_time() - cpu, bool(np.all(np.isfinite(data.qvel)))


def importtime_by_package(stderr: str, top: int = 8) -> dict[str, float]:
    """``python -X importtime`` output -> {top-level package: summed self time s}, the ``top`` slowest.

    Each line reads ``import time: <self us> | <cumulative us> | <module>``; summing the self
    times per package counts every module once, however deep it was imported."""
    by_package: dict[str, int] = {}
    for line in stderr.splitlines():
        parts = line.split("|")
        own = parts[0].rpartition(":")[2].strip()
        if len(parts) == 3 and own.isdigit():
            root = parts[2].strip().split(".")[0]
            by_package[root] = by_package.get(root, 0) + int(own)
    ranked = sorted(by_package.items(), key=lambda kv: -kv[1])[:top]
    return {name: round(us * 1e-6, 3) for name, us in ranked}


def _import_time() -> dict:
    """Import of the x-push command in a fresh interpreter: wall and CPU s, self time per package."""
    code = ("import time; t0, c0 = time.perf_counter(), time.process_time(); import scenarios.experiments.x_push; "
            "print(time.perf_counter() - t0, time.process_time() - c0)")
    plain = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    wall, cpu = (float(v) for v in plain.stdout.split())
    prof = subprocess.run([sys.executable, "-X", "importtime", "-c", "import scenarios.experiments.x_push"],
                          capture_output=True, text=True, check=True)
    return {"wall": round(wall, 3), "cpu": round(cpu, 3),
            "importtime_self_s_by_package": importtime_by_package(prof.stderr)}


def _start(cache_dir: str) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache_dir}
    out = subprocess.run([sys.executable, "-c", _START % WARM_RAMP_S], capture_output=True, text=True, check=True,
                         env=env)
    return {k: round(v, 2) for k, v in json.loads(out.stdout.strip().splitlines()[-1]).items()}


def _median(values) -> float:
    return float(statistics.median(values))


def add_arguments(parser) -> None:
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats (median reported)")
    parser.add_argument("--quick", action="store_true",
                        help=f"{QUICK_RAMP_S:g} s ramp; no import or cold / warm start measurement")


def main(args) -> int:
    repeats, quick = int(getattr(args, "repeats", 3)), bool(getattr(args, "quick", False))
    integer("--repeats", repeats, 1)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    robot = load_robot("paper-7disc")
    config = load_config(x_push.CONFIG, None, {"ramp_s": QUICK_RAMP_S} if quick else None)
    x_push.run(load_config(x_push.CONFIG, None, {"ramp_s": WARM_RAMP_S}), robot=robot, seed=0)  # JIT warm
    model, start = bare_floor(config, robot)
    _time_bare(model, start, 100)
    jobs, bare = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(repeats):                          # interleaved, alternating order
            if r % 2 == 0:
                jobs.append(time_job(config, robot, out_dir=tmp))
                bare.append(_time_bare(model, start, jobs[-1]["steps"]))
            else:
                bare.append(_time_bare(model, start, jobs[-1]["steps"]))
                jobs.append(time_job(config, robot, out_dir=tmp))
    steps = jobs[0]["steps"]
    if any(j["steps"] != steps for j in jobs):
        raise RuntimeError(f"the job's step count varies over repeats: {[j['steps'] for j in jobs]}")
    job_wall, bare_wall = _median(j["wall"] for j in jobs), _median(b[0] for b in bare)
    stages: dict = {}
    for name in jobs[0]["stages"]:
        wall, cpu = (_median(j["stages"][name][i] for j in jobs) for i in (0, 1))
        entry = {"wall": round(wall, 3), "cpu": round(cpu, 3), "over_bare": round(wall / bare_wall, 3)}
        parent, _, child = name.partition(": ")       # "estimate: EIFS/constant": one observer's batch
        if child:
            stages.setdefault(parent, {}).setdefault("observers", {})[child] = entry
        else:
            stages.setdefault(name, {}).update(entry)
    ratios = [j["wall"] / b[0] for j, b in zip(jobs, bare)]
    out = {"benchmark": "main-job", "robot": robot.name, "quick": quick, "ramp_s": config.ramp_s,
           "repeats": repeats, "steps": steps, "samples": jobs[0]["samples"],
           "job_s": {"wall": round(job_wall, 3), "cpu": round(_median(j["cpu"] for j in jobs), 3)},
           "bare_mj_step_s": {"wall": round(bare_wall, 3), "cpu": round(_median(b[1] for b in bare), 3),
                              "us_per_step": round(1e6 * bare_wall / steps, 2),
                              "state_finite": all(b[2] for b in bare)},
           "ratio": round(job_wall / bare_wall, 3), "ratio_of_repeats": [round(x, 3) for x in ratios],
           "ratio_cpu": round(_median(j["cpu"] for j in jobs) / _median(b[1] for b in bare), 3),
           "target": {"ratio": TARGET_RATIO, "met": job_wall / bare_wall <= TARGET_RATIO},
           "stages": stages,
           "write_outputs_s": round(_median(j["write_outputs"] for j in jobs), 3),
           "import_s": None, "start_s": None}                # --quick: no fresh interpreters
    if not quick:
        out["import_s"] = _import_time()
        with tempfile.TemporaryDirectory() as cache:      # cold: empty JIT cache; warm: the same dir again
            out["start_s"] = {"cold": _start(cache), "warm": _start(cache), "ramp_s": WARM_RAMP_S}
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(p)
    raise SystemExit(main(p.parse_args()))
