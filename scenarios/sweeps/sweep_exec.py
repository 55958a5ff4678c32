"""Running sweep points: the worker function and the serial / local-process / Ray executors.

A task is a plain dict (``task_of(point, sys_path)``) so it crosses process and machine
boundaries without pickling any scenario class; the worker rebuilds config and robot,
runs the scenario, and returns a plain record. Exceptions inside a point become a
``failed`` record; a worker process that dies (segfault, OOM kill) fails only the point
it was running: the points in flight with it are re-run one by one in fresh processes.

Workers are single-threaded (OMP/OPENBLAS/MKL/... = 1, set before numpy loads; a sleeping
watchdog thread ends them if the driver is killed) and ignore SIGINT: the driver alone
handles Ctrl-C / SIGTERM and terminates them.

This module imports no numpy at import time (spawned workers import it first).
"""

from __future__ import annotations

import importlib
import os
import sys
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, wait
from concurrent.futures.process import BrokenProcessPool

from scenarios.cli.pool import terminate, worker_pool

__all__ = ["THREAD_ENV", "task_of", "run_point", "flatten_metrics", "failed_record",
           "run_serial", "run_local", "run_ray", "EXECUTORS"]

THREAD_ENV = {k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                               "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS")}
_RECORD_KEYS = ("id", "index", "scenario", "params", "robot", "seed", "config")


def task_of(point, sys_path: list[str]) -> dict:
    """The picklable, JSON-able description of ``point`` a worker needs."""
    return {"id": point.id, "index": point.index, "scenario": point.scenario,
            "params": point.params, "robot": point.robot, "robot_params": point.robot_params,
            "seed": point.seed, "config": point.config, "sys_path": list(sys_path)}


def flatten_metrics(summary, prefix: str = "") -> dict:
    """Nested dicts / lists -> {dotted key: scalar}: ``{"mae_N": {"EIFS": {"x": 0.1}}}`` ->
    ``{"mae_N.EIFS.x": 0.1}``; list items get their index (``slope.0``)."""
    if isinstance(summary, dict):
        items = summary.items()
    elif isinstance(summary, list):
        items = enumerate(summary)
    else:
        return {prefix: summary}
    out: dict = {}
    for k, v in items:
        out.update(flatten_metrics(v, f"{prefix}.{k}" if prefix else str(k)))
    return out


def failed_record(task: dict, err: BaseException, *, wall_s: float = 0.0, tb: str = "") -> dict:
    """The record of a point that raised ``err``."""
    rec = {k: task[k] for k in _RECORD_KEYS}
    rec.update(status="failed", wall_s=wall_s, metrics={},
               error={"type": type(err).__name__, "message": str(err), "traceback": tb})
    return rec


def run_point(task: dict) -> dict:
    """Run one point (in any process): record with status "ok" and flattened summary
    ``metrics``, or status "failed" with the error type, message and traceback."""
    for entry in task["sys_path"]:
        if entry and entry not in sys.path and os.path.isdir(entry):
            sys.path.append(entry)
    t0 = time.perf_counter()
    try:
        from models import RobotParams

        from scenarios.io.config import config_from_dict
        from scenarios.io.results import to_jsonable

        module = importlib.import_module(task["scenario"])
        config = config_from_dict(module.CONFIG, task["config"])
        robot = RobotParams(**task["robot_params"])
        result = module.run(config, robot=robot, seed=task["seed"])
        metrics = flatten_metrics(to_jsonable(result.summary))
    except Exception as err:  # a failed point is a result, not a crash of the sweep
        return failed_record(task, err, wall_s=time.perf_counter() - t0, tb=traceback.format_exc())
    rec = {k: task[k] for k in _RECORD_KEYS}
    rec.update(status="ok", wall_s=time.perf_counter() - t0, metrics=metrics)
    if getattr(result, "warnings", None):
        rec["warnings"] = list(result.warnings)
    return rec


def run_serial(tasks: list[dict], *, on_done, workers: int = 1, address=None) -> None:
    """In this process, in order (debugging; thread counts are not changed)."""
    for task in tasks:
        on_done(run_point(task))


def _pool_pass(tasks: list[dict], workers: int, on_done) -> tuple[list[dict], list[dict]]:
    """Run ``tasks`` on ``workers`` spawned processes, ``workers + 1`` in flight (a queued
    task keeps every worker busy while the driver writes results).

    Returns (suspects, rest): if a worker died, the tasks in flight then (one of them
    killed it) and those not started; both empty otherwise."""
    pool = worker_pool(workers, env=THREAD_ENV, context="spawn")
    queue, running, suspects = list(reversed(tasks)), {}, []
    try:
        while (queue or running) and not suspects:
            while queue and len(running) < workers + 1:
                task = queue.pop()
                running[pool.submit(run_point, task)] = task
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            for fut in done:
                task = running.pop(fut)
                try:
                    rec = fut.result()
                except BrokenProcessPool:
                    suspects.append(task)
                    continue
                on_done(rec)
        suspects += list(running.values())
    except BaseException:
        terminate(pool)
        raise
    pool.shutdown(wait=True)
    return suspects, list(reversed(queue))


def run_local(tasks: list[dict], *, on_done, workers: int, address=None) -> None:
    """``workers`` single-threaded processes on this machine (spawn start method)."""
    todo = list(tasks)
    while todo:
        suspects, todo = _pool_pass(todo, min(workers, len(todo)), on_done)
        for task in suspects:  # isolate: the one that kills its process again is failed
            if _pool_pass([task], 1, on_done)[0]:
                on_done(failed_record(task, RuntimeError(
                    "the worker process died running this point (crash or kill)")))


def run_ray(tasks: list[dict], *, on_done, workers: int, address: str | None = None) -> None:
    """On a Ray cluster: ``ray.init(address)``, or a local one with ``num_cpus=workers``
    (reused if Ray is already initialised). One CPU per point."""
    try:
        import ray
    except ImportError:
        raise ValueError("--executor ray needs the 'ray' package: pip install "
                         "'continuum-twin[ray]' (or pip install 'ray[default]')") from None
    import logging

    started = not ray.is_initialized()
    if started:
        paths = [p for p in dict.fromkeys([*(e for t in tasks for e in t["sys_path"]), *sys.path])
                 if p and os.path.isdir(p)]
        env = {"env_vars": {**THREAD_ENV, "PYTHONPATH": os.pathsep.join(paths)}}
        kwargs = ({"address": address} if address else
                  {"num_cpus": workers, "include_dashboard": False})
        ray.init(runtime_env=env, logging_level=logging.WARNING, **kwargs)
    remote = ray.remote(num_cpus=1, max_retries=0)(run_point)
    refs = {remote.remote(t): t for t in tasks}
    pending = list(refs)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                try:
                    rec = ray.get(ref)
                except ray.exceptions.RayError as err:  # worker died, task cancelled ...
                    rec = failed_record(refs[ref], err)
                on_done(rec)
    except BaseException:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
    finally:
        if started:
            ray.shutdown()


EXECUTORS = {"serial": run_serial, "local": run_local, "ray": run_ray}
