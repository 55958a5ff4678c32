"""rerun (0.41) streaming of a `ScenarioResult`: entity paths, default blueprint, sinks.

Layout of a recording (timeline ``sim_time``, a duration in s):

- series: every ``ScenarioResult.series`` key is its own entity (``q/beta/true``,
  ``force/x/EIFS/constant``, ...), sent in one ``send_columns`` call per key;
- 3D (subsampled frames): ``world/backbone`` (LineStrips3D), ``world/discs``
  (Cylinders3D), ``world/cables`` (three LineStrips3D), ``world/tip`` (Transform3D +
  axes), ``world/forces/<label>`` (Arrows3D, one colour per estimator / Lc mode);
- ``tables/<name>`` and ``summary``: markdown TextDocuments (static).

Nothing is logged unless a sink is asked for (``--rrd``, ``--spawn``, ``--connect``);
no viewer is ever opened otherwise.

``python -m scenarios.io.recording`` benchmarks the logging of a synthetic x-push-sized result.
"""

from __future__ import annotations

import json
import tempfile
import time as _time
import uuid
import zlib
from pathlib import Path

import numpy as np

from scenarios.io.results import Frame, ScenarioResult

__all__ = [
    "TIMELINE", "APPLICATION_ID", "WORLD", "BACKBONE", "DISCS", "CABLES", "TIP", "FORCES",
    "TABLES", "SUMMARY", "GROUP_Q", "GROUP_TENSION", "GROUP_FORCE", "GROUP_ERROR",
    "color_for", "quat_xyzw", "default_blueprint", "benchmark", "synthetic_result", "open_recording", "close_recording", "log_result",
]

TIMELINE = "sim_time"
APPLICATION_ID = "continuum-twin"

WORLD = "world"
BACKBONE = "world/backbone"
DISCS = "world/discs"
CABLES = "world/cables"
TIP = "world/tip"
FORCES = "world/forces"
TABLES = "tables"
SUMMARY = "summary"

GROUP_Q = "q"
GROUP_TENSION = "tension"
GROUP_FORCE = "force"
GROUP_ERROR = "error"

DEFAULT_CONNECT_URL = "rerun+http://127.0.0.1:9876/proxy"
SPAWN_PORT = 9876

# base colours (RGB) per source / estimator; variants (Lc modes) are shades of it
_BASE_COLORS = {
    "true": (220, 50, 50), "measured": (40, 120, 220), "model": (150, 80, 210),
    "formula": (30, 170, 170), "IFS": (40, 120, 220), "EIFS": (40, 170, 70),
    "EFOGM": (240, 150, 20), "analytic": (150, 80, 210),
}
_SHADES = {"constant": 1.0, "measured": 0.8, "model": 0.62, "oracle": 0.45, "real-time": 0.8}
_CABLE_COLORS = [(200, 60, 60), (60, 160, 60), (60, 90, 200)]


def color_for(label: str) -> tuple[int, int, int]:
    """Stable RGB for a series/force label like ``"true"`` or ``"EIFS/constant"``."""
    parts = label.split("/")
    base = next((_BASE_COLORS[p] for p in parts if p in _BASE_COLORS), None)
    if base is None:
        h = zlib.crc32(parts[0].encode())
        base = (60 + h % 180, 60 + (h >> 8) % 180, 60 + (h >> 16) % 180)
    shade = next((_SHADES[p] for p in parts[1:] if p in _SHADES), 1.0)
    return tuple(int(round(c * shade)) for c in base)


# views: (origin, name); a group not listed gets its own view
_STANDARD_VIEWS = (
    ("q/beta", "β (rad)"), ("q/gamma", "γ (rad)"), ("q/Lc", "Lc (m)"),
    ("tension", "cable tensions (N)"),
    ("force/x", "Fx (N)"), ("force/y", "Fy (N)"), ("force/z", "Fz (N)"),
    ("error", "estimation error (N)"),
)


def default_blueprint(series_keys=()):
    """3D view beside tabs of time-series views (β, γ, Lc, tensions, Fx, Fy, Fz, error,
    plus one per other series group present in ``series_keys``)."""
    import rerun.blueprint as rrb

    origins = [o for o, _ in _STANDARD_VIEWS]
    views = [rrb.TimeSeriesView(origin=o, name=n) for o, n in _STANDARD_VIEWS]
    for group in dict.fromkeys(k.split("/", 1)[0] for k in series_keys):
        if not any(o == group or o.startswith(group + "/") for o in origins):
            views.append(rrb.TimeSeriesView(origin=group, name=group))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(rrb.Spatial3DView(origin=WORLD, name="robot"),
                         rrb.TextDocumentView(origin=TABLES, name="tables")),
            rrb.Grid(*views),
            column_shares=[2, 3],
        ),
        collapse_panels=True,
    )


def open_recording(*, rrd: str | Path | None = None, spawn: bool = False,
                   connect: str | None = None, name: str | None = None,
                   blueprint=None):
    """A fresh RecordingStream (never the global one) with the requested sinks, or None
    when none is requested. ``connect`` is a gRPC URL (``rerun+http://HOST:PORT/proxy``).

    Raises:
        ValueError: the .rrd directory does not exist / PATH is a directory, or a bad URL.
    """
    if rrd is None and not spawn and not connect:
        return None
    import rerun as rr

    sinks = []
    if rrd is not None:
        path = Path(rrd)
        if path.is_dir():
            raise ValueError(f"--rrd {str(path)!r} is a directory; give a file path")
        if not path.parent.is_dir():
            raise ValueError(f"--rrd {str(path)!r}: directory {str(path.parent)!r} does not exist")
        sinks.append(rr.FileSink(str(path)))
    spawn_url = f"rerun+http://127.0.0.1:{SPAWN_PORT}/proxy"
    if connect and not connect.startswith(("rerun://", "rerun+http://", "rerun+https://")):
        raise ValueError(f"--connect {connect!r}: URL must start with rerun+http:// "
                         f"(e.g. {DEFAULT_CONNECT_URL})")
    if spawn:
        rr.spawn(port=SPAWN_PORT, connect=False)
        sinks.append(rr.GrpcSink(spawn_url))
    if connect and not (spawn and connect == spawn_url):
        sinks.append(rr.GrpcSink(connect))
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
    rec.set_log_tick_enabled(False)
    rec.set_log_time_enabled(False)
    rec.set_sinks(*sinks, default_blueprint=blueprint)
    if name:
        rec.send_recording_name(name)
    return rec


def close_recording(rec) -> None:
    """Flush and close every sink (finalises the .rrd footer)."""
    if rec is not None:
        rec.flush()
        rec.disconnect()


def quat_xyzw(rotations: np.ndarray) -> np.ndarray:
    """(D, 3, 3) rotation matrices -> (D, 4) unit quaternions [x, y, z, w] (scipy's order)."""
    # imported here like rerun: scipy.spatial is ~half the start-up of `ctwin --help`
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(np.asarray(rotations, dtype=float).reshape(-1, 3, 3)).as_quat()


def _markdown_table(header, rows) -> str:
    def cell(v):
        return f"{v:.6g}" if isinstance(v, (float, np.floating)) else str(v)
    lines = ["| " + " | ".join(map(str, header)) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(lines)


def _series_label(key: str) -> str:
    """Legend name: the part after the view origin (``force/x/EIFS/constant`` -> ``EIFS/constant``)."""
    for origin, _ in _STANDARD_VIEWS:
        if key.startswith(origin + "/"):
            return key[len(origin) + 1:]
    return key.split("/", 1)[-1]


def log_result(result: ScenarioResult, recording, *, disc_radius: float = 0.03,
               disc_thickness: float = 0.003, force_scale: float = 0.05) -> None:
    """Log series (send_columns on ``sim_time``), 3D frames, tables and summary.

    Args:
        disc_radius, disc_thickness: m, drawn disc size.
        force_scale: m/N, arrow length per newton.
    """
    import rerun as rr

    if recording is None:
        return
    rec = recording
    for key, values in result.series.items():
        label = _series_label(key)
        rec.log(key, rr.SeriesLines(names=label, colors=[color_for(label)]), static=True)
        rec.send_columns(key, indexes=[rr.TimeColumn(TIMELINE, duration=result.time_of(key))],
                         columns=rr.Scalars.columns(scalars=values))
    rec.log(TIP, rr.TransformAxes3D(0.03), static=True)
    for frame in result.frames:
        rec.set_time(TIMELINE, duration=frame.time)
        rec.log(BACKBONE, rr.LineStrips3D([frame.backbone], colors=[(90, 90, 90)], radii=0.0015))
        n_discs = frame.disc_centers.shape[0]
        if n_discs:
            rec.log(DISCS, rr.Cylinders3D(
                centers=frame.disc_centers, quaternions=quat_xyzw(frame.disc_rotations),
                lengths=np.full(n_discs, disc_thickness), radii=np.full(n_discs, disc_radius),
                colors=[(200, 200, 210)]))
        if frame.cables:
            rec.log(CABLES, rr.LineStrips3D(
                frame.cables, colors=_CABLE_COLORS[:len(frame.cables)], radii=0.0006,
                labels=[f"cable {j + 1}" for j in range(len(frame.cables))], show_labels=False))
        rec.log(TIP, rr.Transform3D(translation=frame.tip_position, mat3x3=frame.tip_rotation))
        for label, (origin, vector) in frame.forces.items():
            rec.log(f"{FORCES}/{label}", rr.Arrows3D(
                origins=[origin], vectors=[vector * force_scale], colors=[color_for(label)],
                labels=[label], radii=0.0015))
    for name, (header, rows) in result.tables.items():
        rec.log(f"{TABLES}/{name}", rr.TextDocument(_markdown_table(header, rows),
                                                    media_type=rr.MediaType.MARKDOWN), static=True)
    text = "```json\n" + json.dumps(result.summary, indent=2, default=str) + "\n```"
    rec.log(SUMMARY, rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)


def synthetic_result(n: int = 2000, n_frames: int = 50, *, seed: int = 0) -> ScenarioResult:
    """A result with every standard group and ``n_frames`` frames (tests, benchmark)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 10.0, n)
    series = {}
    for k in ("beta", "gamma", "Lc"):
        for src in ("true", "measured"):
            series[f"q/{k}/{src}"] = rng.normal(size=n)
    for j in (1, 2, 3):
        series[f"tension/{j}/true"] = rng.normal(size=n)
    for ax in "xyz":
        series[f"force/{ax}/true"] = rng.normal(size=n)
        for est in ("EIFS", "EFOGM"):
            for mode in ("constant", "oracle"):
                series[f"force/{ax}/{est}/{mode}"] = rng.normal(size=n)
                series[f"error/{ax}/{est}/{mode}"] = rng.normal(size=n)
    s = np.linspace(0, 1, 30)
    frames = []
    for i in range(n_frames):
        bend = 0.3 * i / max(n_frames - 1, 1)
        backbone = np.stack([0.1 * bend * s**2, 0 * s, 0.37 * s], axis=1)
        frames.append(Frame(
            time=t[i * (n - 1) // max(n_frames - 1, 1)], backbone=backbone,
            disc_centers=backbone[::5], disc_rotations=np.repeat(np.eye(3)[None], 6, axis=0),
            cables=[backbone + [0.025 * np.cos(a), 0.025 * np.sin(a), 0] for a in (0, 2.1, 4.2)],
            tip_position=backbone[-1], tip_rotation=np.eye(3),
            forces={"true": (backbone[-1], [1.0, 0, 0]), "EIFS/constant": (backbone[-1], [0.9, 0.1, 0])}))
    return ScenarioResult(name="synthetic", config={"seed": seed}, time=t, series=series,
                          frames=frames, summary={"n": n},
                          tables={"demo": (["a", "b"], [[1, 2.5], [3, 4.5]])})


def benchmark(sizes=((10_000, 200), (50_000, 400))) -> list[dict]:
    """Wall time to log synthetic x-push-sized results to an .rrd (rerun import excluded).

    Compare with a scenario's own run time (``run … s, rerun logging … s`` on stderr):
    logging must stay below the run time (at most 2x slower in total).
    """
    t0 = _time.perf_counter()
    import rerun  # noqa: F401

    import_s = _time.perf_counter() - t0
    out = []
    for n, n_frames in sizes:
        result = synthetic_result(n, n_frames)
        with tempfile.TemporaryDirectory() as tmp:
            t0 = _time.perf_counter()
            rec = open_recording(rrd=Path(tmp) / "bench.rrd",
                                 blueprint=default_blueprint(result.series))
            log_result(result, rec)
            close_recording(rec)
            dt = _time.perf_counter() - t0
            size = (Path(tmp) / "bench.rrd").stat().st_size
        out.append({"series": len(result.series), "samples": n, "frames": n_frames,
                    "log_s": round(dt, 4), "rrd_MB": round(size / 1e6, 2),
                    "rerun_import_s": round(import_s, 3)})
    return out


if __name__ == "__main__":
    print(json.dumps(benchmark(), indent=2))
