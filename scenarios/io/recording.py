"""rerun (0.41) recordings of a scenario: sinks, live 3D while the twin runs, series, summary.

Layout (timeline ``sim_time``, a duration in s; entities and default blueprint in
``scenarios.io.recording_layout``):

- ``world`` (Z up): ``world/backbone`` (LineStrips3D), ``world/discs`` (Cylinders3D),
  ``world/cables`` (LineStrips3D), ``world/forces`` (Transform3D: the tip position),
  ``world/forces/true`` and ``world/forces/estimates`` (Arrows3D, one colour per
  estimator / Lc mode, labelled); sizes and colours static, a frame carries only poses;
- series: multi-series ``Scalars`` entities (``force/x/EIFS`` = every Lc mode of EIFS's
  Fx, ``error/norm/EIFS`` = its |ΔF|, ``q/beta`` …), one ``send_columns`` each;
- ``summary``: markdown TextDocument (tables, headline numbers), static.

Live: ``execute`` opens the recording before the run; a scenario calls ``stream_frame``
from its run loop, so ``--spawn``/``--connect``/``--serve`` show the robot moving while
the twin runs; series, estimated forces and the summary follow when the run ends.
Nothing is logged unless a sink is asked for (``--rrd``, ``--spawn``, ``--connect``,
``--serve``); no viewer is ever opened otherwise.

Size (x-push at its defaults, 22 s simulated): ≈ 3.8 MB per simulated minute — 3D at
30 Hz ≈ 1.7 MB/min (≈ 0.95 kB a frame: 45 polyline points, 7 disc poses, 10 arrows, and
16 B row id + 8 B time per entity row) and the series ≈ 2.1 MB/min (~70 columns at 30 Hz
in 26 entities). ``ctwin bench recording`` prints ``rrd_MB_per_sim_min``.

``python -m scenarios.io.recording`` benchmarks the logging of a synthetic x-push-sized result.
"""

from __future__ import annotations

import contextlib
import contextvars
import json
import os
import signal
import subprocess
import sys
import tempfile
import time as _time
import uuid
from pathlib import Path

import numpy as np

from scenarios.io.recording_layout import (SUMMARY, WORLD, color_for, default_blueprint,
                                           series_entities)
from scenarios.io.results import Frame, ScenarioResult

__all__ = [
    "TIMELINE", "APPLICATION_ID", "WORLD", "BACKBONE", "DISCS", "CABLES", "FORCES", "ESTIMATES", "SUMMARY",
    "LiveStream", "stream_frame", "color_for", "quat_xyzw", "default_blueprint", "series_entities",
    "benchmark", "synthetic_result", "decimate", "log_static_geometry", "summary_markdown", "open_recording", "close_recording", "log_result", "serve_url",
]

TIMELINE = "sim_time"
APPLICATION_ID = "continuum-twin"

BACKBONE = "world/backbone"
DISCS = "world/discs"
CABLES = "world/cables"
FORCES = "world/forces"  # translated to the tip; arrows below it start there
ESTIMATES = "world/forces/estimates"

DEFAULT_CONNECT_URL = "rerun+http://127.0.0.1:9876/proxy"
SPAWN_PORT = 9876
SERVE_GRPC_PORT = 9876
SERVE_WEB_PORT = 9090
LIVE_FLUSH_S = 1.0  # s of wall time between chunk flushes while a viewer watches
FILE_FLUSH_S = 10.0  # ... when only an .rrd is written
SERIES_RATE_HZ = 30.0  # recorded series: every k-th sample, >= 30 Hz (the CSV keeps them all)
_CABLE_COLORS = [(200, 60, 60), (60, 160, 60), (60, 90, 200)]


def serve_url(grpc_port: int = SERVE_GRPC_PORT, web_port: int = SERVE_WEB_PORT) -> str:
    """The web viewer's address for ``--serve`` (both servers on 127.0.0.1)."""
    return f"http://127.0.0.1:{web_port}/?url=rerun%2Bhttp://127.0.0.1:{grpc_port}/proxy"


def _start_server(grpc_port: int, web_port: int) -> subprocess.Popen:
    """``rerun --serve-web`` bound to 127.0.0.1 (the SDK's own server binds every interface)."""
    # its own process group: ``python -m rerun_cli`` runs the viewer binary as a child
    proc = subprocess.Popen([sys.executable, "-m", "rerun_cli", "--serve-web", "--bind", "127.0.0.1",
                             "--port", str(grpc_port), "--web-viewer-port", str(web_port)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    _time.sleep(1.0)
    if proc.poll() is not None:
        raise ValueError(f"--serve: rerun could not serve on 127.0.0.1 ports {grpc_port}, {web_port} "
                         "(already in use?)")
    return proc


def open_recording(*, rrd: str | Path | None = None, spawn: bool = False,
                   connect: str | None = None, serve: bool = False, name: str | None = None,
                   blueprint=None):
    """A fresh RecordingStream (never the global one) with the requested sinks, or None
    when none is requested. ``connect`` is a gRPC URL (``rerun+http://HOST:PORT/proxy``);
    ``serve`` starts a web viewer on 127.0.0.1 (``serve_url()``), stopped by
    ``close_recording(..., wait=...)``.

    Raises:
        ValueError: the .rrd directory does not exist / PATH is a directory, or a bad URL.
    """
    if rrd is None and not spawn and not connect and not serve:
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
    server = None
    if serve:
        server = _start_server(SERVE_GRPC_PORT, SERVE_WEB_PORT)
        sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{SERVE_GRPC_PORT}/proxy"))
    elif spawn:
        rr.spawn(port=SPAWN_PORT, connect=False)
        sinks.append(rr.GrpcSink(spawn_url))
    if connect and not ((spawn or serve) and connect == spawn_url):
        sinks.append(rr.GrpcSink(connect))
    # chunks of ≥ 1 s of wall time: the live 3D view updates every second, and the .rrd holds
    # ~10x fewer, larger chunks than rerun's 200 ms default (each chunk costs ~1 kB of schema)
    live_viewer = spawn or serve or bool(connect)
    batcher = rr.ChunkBatcherConfig(flush_tick=LIVE_FLUSH_S if live_viewer else FILE_FLUSH_S)
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4(), batcher_config=batcher)
    rec.set_log_tick_enabled(False)
    rec.set_log_time_enabled(False)
    rec.set_sinks(*sinks, default_blueprint=blueprint)
    rec._ctwin_server = server
    if name:
        rec.send_recording_name(name)
    rec._ctwin_arrows = {}
    rec.log(WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    return rec


def close_recording(rec, *, keep_serving: bool = False) -> None:
    """Flush and close every sink (finalises the .rrd footer); with ``keep_serving`` a
    ``--serve`` web viewer stays up until Ctrl-C."""
    if rec is None:
        return
    rec.flush()
    server = getattr(rec, "_ctwin_server", None)
    if server is not None and keep_serving:
        print(f"rerun web viewer: {serve_url()} (Ctrl-C to stop)", file=sys.stderr, flush=True)
        with contextlib.suppress(KeyboardInterrupt):
            while server.poll() is None:  # short sleeps: Ctrl-C lands between them
                _time.sleep(0.2)
    rec.disconnect()
    if server is not None and server.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(server.pid, signal.SIGTERM)  # the group started by _start_server
        server.wait(timeout=10)


def quat_xyzw(rotations: np.ndarray) -> np.ndarray:
    """(D, 3, 3) rotation matrices -> (D, 4) unit quaternions [x, y, z, w] (scipy's order)."""
    # imported here like rerun: scipy.spatial is ~half the start-up of `ctwin --help`
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(np.asarray(rotations, dtype=float).reshape(-1, 3, 3)).as_quat()


def _markdown_table(header, rows) -> str:
    def cell(v):
        return f"{v:.4g}" if isinstance(v, (float, np.floating)) else str(v)
    lines = ["| " + " | ".join(map(str, header)) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(lines)


_TABLE_TITLES = {"mae": "MAE of the force estimate (N), over the push"}


def summary_markdown(result: ScenarioResult) -> str:
    """The text view: title, every table, then the scalar headline numbers and the config."""
    robot = result.summary.get("robot", result.config.get("robot", ""))
    parts = [f"# {result.name} {robot}".rstrip()]
    for name, (header, rows) in result.tables.items():
        parts += [f"## {_TABLE_TITLES.get(name, name)}", _markdown_table(header, rows)]
    flat = {k: v for k, v in result.summary.items() if not isinstance(v, dict)}
    if flat:
        parts += ["## run", "\n".join(f"- **{k}**: {json.dumps(v, default=str)}" for k, v in flat.items())]
    parts += ["## config", "```json\n" + json.dumps(result.config, indent=1, default=str) + "\n```"]
    return "\n\n".join(parts)


def log_static_geometry(rec, *, disc_radius: float, disc_thickness: float, n_cables: int = 3) -> None:
    """Per-entity constants (sizes, colours) once, so a 3D frame carries only poses and points."""
    import rerun as rr

    rec.log(BACKBONE, rr.LineStrips3D.from_fields(colors=[(170, 170, 170)], radii=0.0015), static=True)
    rec.log(DISCS, rr.Cylinders3D.from_fields(lengths=[disc_thickness], radii=[disc_radius],
                                              colors=[(200, 200, 210)]), static=True)
    rec.log(CABLES, rr.LineStrips3D.from_fields(colors=_CABLE_COLORS[:n_cables], radii=0.0006), static=True)


def _log_arrows(rec, labels: list[str], vectors: list, force_scale: float) -> None:
    """``world/forces/true`` and ``world/forces/estimates`` (every other label, one arrow
    each), all starting at the tip (``world/forces``' translation)."""
    import rerun as rr

    for path, names in ((f"{FORCES}/true", [lb for lb in labels if lb == "true"]),
                        (ESTIMATES, [lb for lb in labels if lb != "true"])):
        if not names:
            continue
        if rec._ctwin_arrows.get(path) != names:  # origin, colour, label: static
            rec.log(path, rr.Arrows3D.from_fields(origins=np.zeros((len(names), 3)),
                                                  colors=[color_for(n) for n in names], labels=names,
                                                  show_labels=False, radii=0.0015), static=True)
            rec._ctwin_arrows[path] = names
        vec = [np.asarray(vectors[labels.index(n)]) * force_scale for n in names]
        rec.log(path, rr.Arrows3D.from_fields(vectors=vec))


def _log_frame(rec, frame: Frame, *, force_scale: float, labels=None, **_geometry) -> None:
    import rerun as rr

    rec.set_time(TIMELINE, duration=frame.time)
    if labels is None:
        rec.log(BACKBONE, rr.LineStrips3D.from_fields(strips=[frame.backbone]))
        if frame.disc_centers.shape[0]:
            rec.log(DISCS, rr.Cylinders3D.from_fields(centers=frame.disc_centers,
                                                      quaternions=quat_xyzw(frame.disc_rotations)))
        if frame.cables:
            rec.log(CABLES, rr.LineStrips3D.from_fields(strips=frame.cables))
        rec.log(FORCES, rr.Transform3D(translation=frame.tip_position))
    names = [lb for lb in frame.forces if labels is None or lb in labels]
    if names:
        _log_arrows(rec, names, [frame.forces[n][1] for n in names], force_scale)


def decimate(time: np.ndarray, rate: float | None) -> slice:
    """Every k-th sample, k = ⌊native rate / rate⌋ ≥ 1, so at least ``rate`` Hz remain
    (native rate = 1 / median sample interval); all samples if ``rate`` is None."""
    if rate is None or time.size < 3:
        return slice(None)
    dt = float(np.median(np.diff(time)))
    return slice(None, None, max(1, int(np.floor(1.0 / (dt * rate) + 1e-9)))) if dt > 0 else slice(None)


class LiveStream:
    """3D frames logged while a scenario runs (``with live.active(): run(...)``);
    marks each frame with the force labels that went out (``Frame.streamed``), so
    ``log_result`` adds only the rest; nothing per frame is kept here (memory flat in time)."""

    def __init__(self, recording, *, disc_radius: float = 0.03, disc_thickness: float = 0.003,
                 force_scale: float = 0.05) -> None:
        self.recording = recording
        self.geometry = {"disc_radius": disc_radius, "disc_thickness": disc_thickness,
                         "force_scale": force_scale}
        self.n_sent = 0

    @contextlib.contextmanager
    def active(self):
        token = _LIVE.set(self if self.recording is not None else None)
        try:
            yield self
        finally:
            _LIVE.reset(token)

    def send(self, frame: Frame) -> None:
        if not self.n_sent:
            log_static_geometry(self.recording, disc_radius=self.geometry["disc_radius"],
                                disc_thickness=self.geometry["disc_thickness"], n_cables=len(frame.cables))
        _log_frame(self.recording, frame, **self.geometry)
        frame.streamed = frozenset(frame.forces)
        self.n_sent += 1


_LIVE: contextvars.ContextVar = contextvars.ContextVar("ctwin_live_stream", default=None)


def stream_frame(frame: Frame) -> None:
    """Log ``frame`` now if a live recording is active (a no-op otherwise): call it from
    a scenario's run loop right after taking the snapshot, its time already final."""
    live = _LIVE.get()
    if live is not None:
        live.send(frame)


def log_result(result: ScenarioResult, recording, *, disc_radius: float = 0.03,
               disc_thickness: float = 0.003, force_scale: float = 0.05, robot_length: float = 0.4,
               series_rate: float | None = SERIES_RATE_HZ, live: LiveStream | None = None) -> None:
    """Log series (``send_columns`` on ``sim_time``, decimated to ≥ ``series_rate`` Hz),
    the 3D frames not yet streamed by ``live``, the summary, and make the full default
    blueprint active.

    Args:
        disc_radius, disc_thickness: m, drawn disc size.
        force_scale: m/N, arrow length per newton.
        robot_length: m, backbone length (frames the camera).
        series_rate: Hz, lowest rate the recorded series keep (None: every sample).
    """
    import rerun as rr

    if recording is None:
        return
    rec = recording
    entities = series_entities(result.series)
    for ent in entities:
        t = result.time_of(ent.keys[0])
        keep = decimate(t, series_rate)
        rec.log(ent.path, rr.SeriesLines(names=list(ent.names), colors=list(ent.colors),
                                            widths=list(ent.widths)), static=True)
        values = np.column_stack([result.series[k][keep] for k in ent.keys])
        rec.send_columns(ent.path, indexes=[rr.TimeColumn(TIMELINE, duration=t[keep])],
                         columns=rr.Scalars.columns(scalars=values))
    streamed = live is not None and live.n_sent > 0
    if result.frames and not streamed:
        log_static_geometry(rec, disc_radius=disc_radius, disc_thickness=disc_thickness,
                            n_cables=len(result.frames[0].cables))
    for frame in result.frames:
        done = frame.streamed if streamed else None
        _log_frame(rec, frame, force_scale=force_scale, labels=None if done is None else set(frame.forces) - done)
    rec.log(SUMMARY, rr.TextDocument(summary_markdown(result), media_type=rr.MediaType.MARKDOWN), static=True)
    rec.send_blueprint(default_blueprint(entities, robot_length=robot_length), make_active=True, make_default=True)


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
    true_f = {ax: np.linspace(0.0, 1.5, n) * (ax == "x") for ax in "xyz"}
    for ax in "xyz":
        series[f"force/{ax}/true"] = true_f[ax]
    estimates = {}
    for est in ("IFS", "EIFS", "EFOGM"):
        for mode in ("constant", "measured", "oracle"):
            noise = 100.0 if mode == "measured" and est != "IFS" else 0.05  # measured Lc: ~100 N
            if est == "IFS" and mode != "constant":
                estimates[(est, mode)] = estimates[(est, "constant")]  # IFS ignores the Lc mode
            else:
                estimates[(est, mode)] = {ax: true_f[ax] + rng.normal(scale=noise, size=n) for ax in "xyz"}
    for (est, mode), f in estimates.items():
        for ax in "xyz":
            series[f"force/{ax}/{est}/{mode}"] = f[ax]
            series[f"error/{ax}/{est}/{mode}"] = f[ax] - true_f[ax]
    for (est, mode), f in estimates.items():
        series[f"error/norm/{est}/{mode}"] = np.linalg.norm([f[a] - true_f[a] for a in "xyz"], axis=0)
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
            rec = open_recording(rrd=Path(tmp) / "bench.rrd")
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
