"""sweep: a grid or random sweep of any scenario over config keys, robot and seed.

``ctwin sweep x-push --param kp=6,12,24 --seeds 3 --out runs/kp`` runs every point in
parallel (one single-threaded process per core by default, or on a Ray cluster with
``--executor ray``). Each finished point is written at once, atomically, to
``DIR/points/<id>.json`` (its parameters, status, wall time and the scenario summary
flattened to dotted keys, e.g. ``mae_N.EIFS.constant.x``); a failed point keeps its
parameters and error and loses nothing else. ``--resume`` re-uses the points already
done (status ok) and re-runs the rest, so an interrupted sweep continues where it
stopped. At the end: ``DIR/sweep.csv`` and ``DIR/sweep.json`` (one row per point, in
sweep order) and a short table; the exit code is 1 if any point failed.
"""

from __future__ import annotations

import csv
import io
import json
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass
from fnmatch import fnmatch
from pathlib import Path

from models.validation import integer
from scenarios.cli.common import Progress, script_main
from scenarios.io.config import parse_override
from scenarios.io.results import atomic_write, format_text_table
from scenarios.sweeps.sweep_exec import EXECUTORS, task_of
from scenarios.io.sinks import check_out_dir
from scenarios.sweeps.sweep_points import MAX_POINTS, MAX_SEEDS, import_root, plan_sweep

__all__ = ["SweepReport", "run_sweep", "read_point", "format_sweep_table", "POINTS_DIR",
           "add_arguments", "main"]

POINTS_DIR = "points"
_MAX_ROWS = 30


@dataclass
class SweepReport:
    """What ``run_sweep`` did.

    Attributes:
        records: one per point, sweep order (see ``sweep_exec.run_point``).
        params: swept keys (columns); n_run: points computed now; n_reused: taken from
        ``--resume``; n_failed: records with status "failed"; wall_s: s, whole sweep.
    """

    records: list
    params: list
    n_run: int
    n_reused: int
    n_failed: int
    wall_s: float


def _write(path: Path, text: str) -> None:
    try:
        atomic_write(path, text)
    except OSError as err:
        raise ValueError(f"--out: {str(path)!r} cannot be written: {err.strerror or err}") from None


def read_point(out_dir, point_id: str) -> dict | None:
    """The stored record of ``point_id`` in ``out_dir/points``, or None (absent/unreadable)."""
    path = Path(out_dir) / POINTS_DIR / f"{point_id}.json"
    try:
        rec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return rec if isinstance(rec, dict) and rec.get("id") == point_id else None


def run_sweep(scenario, points, out_dir, *, workers: int | None = None, executor: str = "local",
              ray_address: str | None = None, resume: bool = False, progress=None) -> SweepReport:
    """Run ``points`` (from ``plan_sweep``) of ``scenario`` and aggregate them in ``out_dir``.

    Args:
        scenario: the resolved scenario module.
        workers: parallel processes / Ray CPUs (default ``os.cpu_count()``).
        executor: "local" (processes), "ray", or "serial" (this process, for debugging).
        resume: re-use ``points/<id>.json`` with status ok; without it, an existing
            non-empty ``points/`` is an error.
        progress: ``Progress``-like (``__call__(fraction, message)`` and ``write(text)``).

    Returns:
        SweepReport. Raises ValueError for bad arguments or an unwritable ``out_dir``.
    """
    workers = (os.cpu_count() or 1) if workers is None else workers
    integer("--workers", workers, 1)
    if executor not in EXECUTORS:
        raise ValueError(f"--executor = {executor!r} is not one of {sorted(EXECUTORS)}")
    out = Path(out_dir)
    pdir = out / POINTS_DIR
    if pdir.is_dir() and not resume and any(pdir.glob("*.json")):
        raise ValueError(f"--out {str(out)!r} already holds point results; pass --resume "
                         "to continue that sweep or choose another directory")
    try:
        pdir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"--out {str(out)!r} cannot be created: {err.strerror or err}") from None
    t0 = time.perf_counter()
    records: dict[str, dict] = {}
    if resume:
        for p in points:
            rec = read_point(out, p.id)
            if rec is not None and rec.get("status") == "ok":
                records[p.id] = rec
    n_reused = len(records)
    todo = [p for p in points if p.id not in records]
    roots = list(dict.fromkeys(r for r in (import_root(scenario), import_root(sys.modules[__name__]))
                               if r))
    counts = {"ok": 0, "failed": 0}

    def on_done(rec: dict) -> None:
        _write(pdir / f"{rec['id']}.json", json.dumps(rec, indent=1, allow_nan=False) + "\n")
        records[rec["id"]] = rec
        counts[rec["status"]] += 1
        if progress is not None:
            done = sum(counts.values())
            if rec["status"] != "ok":
                progress.write(f"point {rec['id']} {rec['params']} failed: "
                               f"{rec['error']['type']}: {rec['error']['message']}")
            progress(done / len(todo), f"{done}/{len(todo)} points ({counts['failed']} failed)")

    if progress is not None:
        progress.write(f"{len(points)} points, {n_reused} re-used, {len(todo)} to run "
                       f"({executor}, {workers} workers)")
    if todo:
        EXECUTORS[executor]([task_of(p, roots) for p in todo], on_done=on_done,
                            workers=workers, address=ray_address)
    ordered = [records[p.id] for p in points]
    report = SweepReport(records=ordered, params=list(points[0].params) if points else [],
                         n_run=len(todo), n_reused=n_reused,
                         n_failed=sum(r["status"] != "ok" for r in ordered),
                         wall_s=time.perf_counter() - t0)
    _write_aggregate(out, scenario.__name__, report)
    return report


def _columns(report: SweepReport) -> tuple[list[str], list[str]]:
    """(base columns, metric keys in first-seen order)."""
    base = ["id", "status", "robot", "seed", *[k for k in report.params if k not in ("robot", "seed")],
            "wall_s"]
    metrics = list(dict.fromkeys(k for r in report.records for k in r["metrics"]))
    return base, metrics


def _cell(v):
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, dict)):
        return json.dumps(v, separators=(",", ":"))
    return "" if v is None else v


def _write_aggregate(out: Path, scenario: str, report: SweepReport) -> None:
    """sweep.csv (parameters, metrics, status, error) and sweep.json, one row per point."""
    base, metrics = _columns(report)
    mcols = [f"summary.{k}" if k in base else k for k in metrics]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*base, *mcols, "error_type", "error_message"])
    for r in report.records:
        row = {**r["params"], **{k: r[k] for k in ("id", "status", "robot", "seed", "wall_s")}}
        err = r.get("error") or {}
        w.writerow([_cell(row.get(c)) for c in base] + [_cell(r["metrics"].get(k)) for k in metrics]
                   + [err.get("type", ""), err.get("message", "")])
    rows = [{k: r.get(k) for k in ("id", "status", "robot", "seed", "params", "wall_s", "metrics")}
            | ({"error": {k: r["error"][k] for k in ("type", "message")}} if r.get("error") else {})
            for r in report.records]
    doc = {"scenario": scenario, "params": report.params, "n_points": len(rows),
           "n_ok": len(rows) - report.n_failed, "n_failed": report.n_failed,
           "n_run": report.n_run, "n_reused": report.n_reused, "points": rows}
    _write(out / "sweep.csv", buf.getvalue())
    _write(out / "sweep.json", json.dumps(doc, indent=1, allow_nan=False) + "\n")


def format_sweep_table(report: SweepReport, *, show=(), max_metrics: int = 4) -> str:
    """Plain-text table: status, robot, seed, swept keys, wall time and the metrics
    ``show`` (fnmatch patterns; default the first ``max_metrics`` numeric ones that
    differ between points, else the first numeric ones)."""
    base, metrics = _columns(report)

    def values(k):
        return [r["metrics"].get(k) for r in report.records]

    numeric = [k for k in metrics if any(isinstance(v, (int, float)) and not isinstance(v, bool)
                                         for v in values(k))]
    varying = [k for k in numeric if len({json.dumps(v) for v in values(k)}) > 1]
    chosen = ([k for k in metrics if any(fnmatch(k, pat) for pat in show)] if show
              else (varying or numeric)[:max_metrics])
    cols = base[1:]
    rows = [[{**r["params"], **r}.get(c) for c in cols] + [r["metrics"].get(k) for k in chosen]
            for r in report.records]
    notes = []
    if len(rows) > _MAX_ROWS:
        notes.append(f"... {len(rows) - _MAX_ROWS} more rows in sweep.csv")
        rows = rows[:_MAX_ROWS]
    failed = [r for r in report.records if r["status"] != "ok"]
    notes += [f"failed {r['id']} {r['params'] or ''}: {r['error']['type']}: {r['error']['message']}"
              for r in failed[:10]]
    title = (f"sweep: {len(report.records)} points, {report.n_run} run, {report.n_reused} re-used, "
             f"{report.n_failed} failed, {report.wall_s:.1f} s")
    header = cols + [f"summary.{k}" if k in base else k for k in chosen]
    return format_text_table(header, rows, title=title, float_format="{:.4g}", notes=notes)


def add_arguments(parser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO",
                        help="a scenario command (x-push, push, hanging-weights ...), its registered module "
                             "path, or module:NAME to import your own scenario module NAME")
    parser.add_argument("--robot", nargs="+", metavar="R",
                        help="robot preset name(s) or .toml path(s), an axis of the grid "
                             "(default: the scenario's default robots)")
    parser.add_argument("--config", metavar="FILE", help="base scenario config TOML")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override one base config key (TOML value); repeatable")
    parser.add_argument("--param", action="append", default=[], metavar="KEY=V1,V2|KEY=LO:HI",
                        help="sweep axis: a list of TOML values (grid = cartesian product) or, "
                             "with --random, a uniform range; KEY is a config key, robot or seed")
    parser.add_argument("--random", type=int, metavar="N",
                        help=f"N random draws of the LO:HI params (N <= {MAX_POINTS}; LO, HI finite)")
    parser.add_argument("--sample-seed", type=int, default=0, metavar="N",
                        help="seed of the --random sampler (default 0)")
    parser.add_argument("--seeds", type=int, metavar="N",
                        help=f"seed axis 0..N-1, N <= {MAX_SEEDS} (default: seed 0); "
                             f"at most {MAX_POINTS} points per sweep in all")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, metavar="N",
                        help="parallel worker processes / Ray CPUs (default: os.cpu_count())")
    parser.add_argument("--executor", choices=("local", "ray"), default="local",
                        help="local processes (default) or a Ray cluster (extra [ray])")
    parser.add_argument("--ray-address", metavar="ADDR",
                        help="Ray cluster address (default: start a local Ray with --workers CPUs)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="points/<id>.json, sweep.csv and sweep.json go here")
    parser.add_argument("--resume", action="store_true",
                        help="re-use finished points in DIR, re-run failed and missing ones")
    parser.add_argument("--show", action="append", default=[], metavar="PATTERN",
                        help="metric(s) to print (fnmatch, e.g. 'mae_N.*.constant.x'); repeatable")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


EXIT_POINTS_FAILED = 7  # scenarios.cli.errors: the sweep finished, some points failed


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def main(args) -> int:
    if args.ray_address and args.executor != "ray":
        raise ValueError("--ray-address needs --executor ray")
    overrides = dict(parse_override(s) for s in args.set)
    check_out_dir(args.out)
    progress = Progress("sweep", quiet=args.quiet)
    module, points = plan_sweep(args.scenario, params=args.param, robots=args.robot,
                                config_file=args.config, overrides=overrides, random=args.random,
                                sample_seed=args.sample_seed, seeds=args.seeds, progress=progress)
    main_thread = threading.current_thread() is threading.main_thread()
    # kill (SIGTERM) -> the same clean stop as Ctrl-C: workers terminated, resumable
    previous = signal.signal(signal.SIGTERM, _raise_interrupt) if main_thread else None
    try:
        report = run_sweep(module, points, args.out, workers=args.workers, executor=args.executor,
                           ray_address=args.ray_address, resume=args.resume, progress=progress)
    except KeyboardInterrupt:
        done = len(list((Path(args.out) / POINTS_DIR).glob("*.json")))
        print(f"sweep: interrupted; {done} point file(s) in {args.out}/{POINTS_DIR}, "
              "run again with --resume to continue", file=sys.stderr)
        raise
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)
    print(format_sweep_table(report, show=args.show), flush=True)
    if report.n_failed:
        print(f"sweep: {report.n_failed} of {len(report.records)} points failed "
              f"(see {args.out}/sweep.csv)", file=sys.stderr)
        return EXIT_POINTS_FAILED
    return 0


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
