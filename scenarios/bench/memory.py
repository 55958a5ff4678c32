"""``ctwin bench memory``: peak RSS of a long simulated x-push against a short one, JSON.

Each case runs in a fresh process (peak RSS = ``ru_maxrss`` of that process):

* ``simulate``: the twin's part alone (settle, push, the lab samples as a MeasurementLog);
* ``x-push``: the whole scenario run (simulate, every estimator, scoring, result series);
* ``job``: the main job as the CLI runs it, ``ctwin x-push --out DIR --rrd FILE`` (the run,
  the CSV / Parquet files and the rerun recording, with its live 3D frames).

Durations: the default x-push (ramp 20 s, 22 s in all) and ``--minutes`` of simulated time
(default 10; ``--quick``: 1). Target: each long case within 50 MB of its short one
(``<stage>_within_target``). Example: ``nice ctwin bench memory --stages x-push job``.
Also reported, from a 5 s run with tracemalloc: bytes per sample held by the twin's
``LabRecord`` and by the same samples as a list of ``LabSample`` objects.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tracemalloc

from models import load_robot
from models.validation import number

__all__ = ["add_arguments", "main", "TARGET_MB"]

TARGET_MB = 50.0
STAGES = ("simulate", "x-push", "job")

_CHILD = """
import contextlib, io, json, resource, sys
from models import load_robot
from scenarios.experiments import x_push
from scenarios.experiments.push_pipeline import simulate
from scenarios.io.config import load_config
stage, ramp = sys.argv[1], float(sys.argv[2])
config = load_config(x_push.CONFIG, None, {"ramp_s": ramp})
robot = load_robot("paper-7disc")
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
if stage == "simulate":
    n = len(simulate(config, robot=robot, seed=0).log)
elif stage == "x-push":
    n = len(x_push.run(config, robot=robot, seed=0).time)
else:
    import tempfile
    from pathlib import Path
    from scenarios.cli.main import main
    with tempfile.TemporaryDirectory() as d, contextlib.redirect_stdout(io.StringIO()):
        rc = main(["x-push", "--set", f"ramp_s={ramp!r}", "--out", d, "--rrd", str(Path(d) / "x.rrd"), "--quiet"])
        n = json.loads((Path(d) / "summary.json").read_text())["n_samples"] if rc == 0 else -1
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"samples": n, "peak_rss_MB": peak / 1024, "rss_after_imports_MB": base / 1024}))
"""


def add_arguments(parser) -> None:
    parser.add_argument("--minutes", type=float, default=10.0, help="simulated minutes of the long run (0.5..60)")
    parser.add_argument("--stages", nargs="+", default=list(STAGES), choices=STAGES,
                        help="cases to measure (default all)")


def _child(stage: str, ramp_s: float) -> dict:
    out = subprocess.run([sys.executable, "-c", _CHILD, stage, repr(ramp_s)], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def per_sample_bytes(duration_s: float = 5.0) -> dict:
    """Bytes per sample held by a LabRecord and by the same samples as LabSample objects."""
    from twin import Twin

    twin = Twin.from_robot(load_robot("paper-7disc"), hanging_masses=(0.5, 0.0, 0.0))
    record = twin.run(duration_s)
    n = len(record)
    held = sum(getattr(record, k).nbytes for k in record._SHAPES)
    tracemalloc.start()
    a = tracemalloc.get_traced_memory()[0]
    samples = list(record)  # the same samples as objects (how Twin.run used to return them)
    b = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    del samples
    return {"samples": n, "lab_record_B_per_sample": held / n, "lab_sample_list_B_per_sample": (b - a) / n}


def main(args) -> int:
    minutes = 1.0 if getattr(args, "quick", False) else number("--minutes", args.minutes, 0.5, 60.0)
    short, long_ = 20.0, minutes * 60.0 - 2.0  # preroll 1 s + ramp + hold 1 s
    out = {"robot": "paper-7disc", "short_ramp_s": short, "long_ramp_s": long_, "target_MB": TARGET_MB,
           "per_sample": per_sample_bytes()}
    for stage in getattr(args, "stages", None) or STAGES:
        s = _child(stage, short)
        print(json.dumps({stage: {"short": s}}), file=sys.stderr, flush=True)  # partial results as they come
        lg = _child(stage, long_)
        out[stage] = {"short": s, "long": lg, "growth_MB": lg["peak_rss_MB"] - s["peak_rss_MB"]}
        out[f"{stage}_within_target"] = out[stage]["growth_MB"] <= TARGET_MB
        print(json.dumps({stage: out[stage]}), file=sys.stderr, flush=True)
    print(json.dumps(out, indent=2))
    return 0
