"""What a scenario run returns (`ScenarioResult`) and how it is written to disk.

Series keys are entity-path-like, ``<group>/<quantity>/<source>[/<variant>]``, e.g.
``q/beta/true``, ``q/Lc/measured``, ``tension/1/true``, ``force/x/true``,
``force/x/EIFS/constant``, ``error/x/EIFS/constant``. The first component is the
*group*: one CSV per group, one time base per group (``time`` unless ``group_time``
gives the group its own).
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa

from models.validation import integer, number
from scenarios.io import names
from scenarios.io.series_files import atomic_stream, write_group_csv, write_tidy
from scenarios.io.spool import SeriesSpool

__all__ = ["Frame", "ScenarioResult", "FrameSampler", "FrameKeeper", "write_outputs", "atomic_write", "to_jsonable",
           "format_text_table", "tidy_table",
           "SUMMARY_FILE", "TIDY_FILE"]

SUMMARY_FILE = "summary.json"
TIDY_FILE = "series.parquet"  # every series in long form
_RESERVED = ("scenario", "config", "tables", "files", "warnings")


def _arr(name: str, value, shape: tuple) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, a.shape)):
        raise ValueError(f"{name} must have shape {shape} (None = any), got {a.shape}")
    return a


def _force_part(key: str, part: str, value) -> np.ndarray:
    """:func:`_arr` (f"forces[{key}] {part}", value, (3,)); a float64 (3,) array is that array itself
    (as np.asarray gives it)."""
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (3,):
        return value
    return _arr(f"forces[{key}] {part}", value, (3,))


@dataclass
class Frame:
    """One 3D snapshot of the robot, base frame, SI.

    Attributes:
        time: s.
        backbone: (K, 3) m, primary-backbone polyline from base to tip.
        disc_centers: (D, 3) m.
        disc_rotations: (D, 3, 3), columns = disc axes (z = disc normal).
        cables: list of three (M_j, 3) m polylines (secondary backbones).
        tip_position: (3,) m, end-disc centre.
        tip_rotation: (3, 3), columns = end-disc axes.
        forces: {label: (origin (3,) m, vector (3,) N)}, e.g. "true", "EIFS/constant".
    """

    time: float
    backbone: np.ndarray
    disc_centers: np.ndarray
    disc_rotations: np.ndarray
    cables: list
    tip_position: np.ndarray
    tip_rotation: np.ndarray
    forces: dict = field(default_factory=dict)
    # the force labels already logged by a live stream (None: not streamed), LiveStream.send
    streamed: frozenset | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.time = float(self.time)
        self.backbone = _arr("backbone", self.backbone, (None, 3))
        self.disc_centers = _arr("disc_centers", self.disc_centers, (None, 3))
        self.disc_rotations = _arr("disc_rotations", self.disc_rotations,
                                   (self.disc_centers.shape[0], 3, 3))
        self.cables = [_arr(f"cables[{j}]", c, (None, 3)) for j, c in enumerate(self.cables)]
        self.tip_position = _arr("tip_position", self.tip_position, (3,))
        self.tip_rotation = _arr("tip_rotation", self.tip_rotation, (3, 3))
        self.forces = {str(k): (_arr(f"forces[{k}] origin", o, (3,)), _arr(f"forces[{k}] vector", v, (3,)))
                       for k, (o, v) in self.forces.items()}

    @classmethod
    def from_twin(cls, twin, *, forces: dict | None = None) -> "Frame":
        """Snapshot of a ``twin.Twin`` now (true geometry, not the noisy lab readings)."""
        frame = object.__new__(cls)   # the twin's readouts are float64 arrays of the field shapes: no re-check
        state = frame.__dict__
        state["time"] = float(twin.time)
        state.update(twin.geometry())
        state["streamed"] = None
        state["forces"] = {str(k): (_force_part(k, "origin", o), _force_part(k, "vector", v))
                           for k, (o, v) in (forces or {}).items()}
        return frame


class FrameSampler:
    """Decides when to keep a 3D snapshot: the first sample in each ``interval``-long slot
    of sim time [k·interval, (k+1)·interval), so at most one per slot and no drift."""

    def __init__(self, interval: float) -> None:
        self.interval = number("frame interval", interval, 0.0, lo_open=True)
        self._next = -math.inf

    def threshold(self) -> tuple[float, float]:
        """(start s of the next slot, slack s): :meth:`due` (t) is True when t + slack >= start."""
        return self._next, 1e-9 * self.interval

    def due(self, t: float) -> bool:
        """True (and re-armed for the next slot) if ``t`` s opens a new slot."""
        slack = 1e-9 * self.interval
        if t + slack < self._next:
            return False
        self._next = (math.floor((t + slack) / self.interval) + 1) * self.interval
        return True


class FrameKeeper(list):
    """The 3D frames a run keeps for its result: at most ``limit``, evenly thinned once more are
    offered (every 2^k-th frame offered, k doubling the spacing each time the limit is reached),
    so a long run's frames take bounded memory. The frames offered but not kept may still have
    been streamed live (``scenarios.io.recording.stream_frame``)."""

    def __init__(self, limit: int = 1024) -> None:
        super().__init__()
        self.limit = integer("frame limit", limit, 2)
        self.stride, self.offered = 1, 0

    def offer(self, frame: "Frame") -> bool:
        """Keep ``frame`` if it falls on the current spacing; True if kept."""
        i, self.offered = self.offered, self.offered + 1
        if i % self.stride:
            return False
        if len(self) == self.limit:  # keep every other one: offered indices 0, 2s, 4s, ...
            del self[1::2]
            self.stride *= 2
            if i % self.stride:
                return False
        self.append(frame)
        return True


@dataclass
class ScenarioResult:
    """Everything a scenario run produced.

    Attributes:
        name: scenario name, e.g. "hanging-weights".
        config: JSON-able description of the run (scenario config, robot, seed).
        time: (N,) s, the default time base of ``series``.
        series: {key: (N,) or (M_g,) array}; aligned with ``time`` or with
            ``group_time[group]`` if the key's group has its own base. A long run's
            series may be a :class:`~scenarios.io.spool.SeriesSpool` (columns on disk).
        frames: subsampled 3D snapshots, increasing time.
        summary: JSON-able headline numbers (written at the top level of summary.json).
        tables: {name: (header list[str], rows list[list])}, printed and written as CSV.
        group_time: {group: (M_g,) s}, optional per-group time bases.
        warnings: one line per way the run left the model's validity (e.g. beta beyond
            0.2 n); printed by the CLI and written as ``"warnings"`` in summary.json (the
            key is present only when there are any).
        attachments: {file name: text}, further files written beside summary.json
            (e.g. a calibration TOML).
        lab_log: the lab's ``estimators.MeasurementLog`` the estimators ran on, if the scenario
            has one (``--save-log``); not written by :func:`write_outputs`.
    """

    name: str
    config: dict
    time: np.ndarray
    series: dict = field(default_factory=dict)
    frames: list = field(default_factory=list)
    summary: dict = field(default_factory=dict)
    tables: dict = field(default_factory=dict)
    group_time: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    attachments: dict = field(default_factory=dict)
    lab_log: object = None

    def __post_init__(self) -> None:
        self.warnings = [str(w) for w in self.warnings]
        for fname, text in self.attachments.items():
            if not (isinstance(fname, str) and re.fullmatch(r"[A-Za-z0-9_\-][A-Za-z0-9_.\-]*", fname)
                    and fname != SUMMARY_FILE and isinstance(text, str)):
                raise ValueError(f"attachment {fname!r} must be a plain file name with text")
        self.time = _arr("time", self.time, (None,))
        self.group_time = {g: _arr(f"group_time[{g}]", t, (None,)) for g, t in self.group_time.items()}
        for g, t in [("(default)", self.time), *self.group_time.items()]:
            if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
                raise ValueError(f"time base {g!r} must be finite and non-decreasing")
        spooled = isinstance(self.series, SeriesSpool)  # on disk: checked by size, not read
        series = {}
        for key in self.series:
            if not isinstance(key, str) or not re.fullmatch(r"[A-Za-z0-9_.\-]+(/[A-Za-z0-9_.\-]+)*", key):
                raise ValueError(f"series key {key!r} must be like 'group/quantity/source'")
            base = self.time_of(key)
            if spooled:
                if self.series.size(key) != base.size:
                    raise ValueError(f"series[{key}] must have shape ({base.size},), got ({self.series.size(key)},)")
            else:
                series[key] = _arr(f"series[{key}]", self.series[key], (base.size,))
        if not spooled:
            self.series = series
        for name, table in self.tables.items():
            header, rows = table
            if any(len(r) != len(header) for r in rows):
                raise ValueError(f"table {name!r}: every row must have {len(header)} cells")

    @staticmethod
    def group_of(key: str) -> str:
        return key.split("/", 1)[0]

    def time_of(self, key: str) -> np.ndarray:
        """(M,) s, the time base of series ``key``."""
        return self.group_time.get(self.group_of(key), self.time)

    def groups(self) -> dict[str, list[str]]:
        """{group: [keys in insertion order]}."""
        out: dict[str, list[str]] = {}
        for key in self.series:
            out.setdefault(self.group_of(key), []).append(key)
        return out


def to_jsonable(obj, *, path: str = "summary"):
    """Plain JSON types (numpy scalars/arrays converted); ValueError naming the path of
    a NaN/inf or a value JSON cannot hold."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v, path=f"{path}.{k}") for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v, path=f"{path}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist(), path=path)
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        if not math.isfinite(obj):
            raise ValueError(f"{path} = {obj!r} is not finite; JSON cannot hold it")
        return float(obj)
    if obj is None or isinstance(obj, str):
        return obj
    raise ValueError(f"{path} = {obj!r} ({type(obj).__name__}) is not JSON-able")


def _safe_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.\-]+", "_", name)


def atomic_write(path: Path, text: str | bytes) -> None:
    """Write via a temp file in the same directory + rename: readers never see half a file."""
    atomic_stream(path, lambda fh: fh.write(text), binary=isinstance(text, bytes))


def _csv_text(header: list, rows) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def _fmt(v) -> str | object:
    return repr(float(v)) if isinstance(v, (float, np.floating)) else v


def tidy_table(result: ScenarioResult) -> pa.Table:
    """Every series in long (tidy) form, one row per sample: ``group``, ``quantity``, ``unit``,
    ``source`` (strings, as ``scenarios.io.names.describe`` splits the key), ``time_s`` and
    ``value`` (float64, SI)."""
    cols: dict[str, list] = {k: [] for k in ("group", "quantity", "unit", "source", "time_s", "value")}
    for key, value in result.series.items():
        quantity, unit, source = names.describe(key)
        n = value.size
        for col, v in (("group", result.group_of(key)), ("quantity", quantity), ("unit", unit), ("source", source)):
            cols[col].append(np.full(n, v, dtype=object))
        cols["time_s"].append(result.time_of(key))
        cols["value"].append(value)
    empty = {"time_s": np.zeros(0), "value": np.zeros(0)}
    arrays = {k: np.concatenate(v) if v else empty.get(k, np.zeros(0, dtype=object)) for k, v in cols.items()}
    return pa.table({k: (pa.array(v, type=pa.string()).dictionary_encode() if v.dtype == object
                         else pa.array(v, type=pa.float64())) for k, v in arrays.items()})


def write_outputs(result: ScenarioResult, out_dir: str | Path) -> dict[str, Path]:
    """Write ``summary.json``, ``<group>.csv`` per series group (wide), ``series.parquet``
    (every series in long form, :func:`tidy_table`) and ``table_<name>.csv``.

    summary.json = {"scenario", "config", **result.summary, ["warnings",] "tables", "files"}.
    CSV: first column ``time_s``, one column per series key, named with its unit by
    ``scenarios.io.names.column`` (full precision).
    The summary and tables are serialised before anything is written; the series are streamed
    (CSV rows and Parquet row groups a block at a time, so a long run's series are never all
    in memory); every file is replaced atomically.

    Returns:
        {file name: path} of the files written. Raises ValueError if ``out_dir`` cannot be created or written,
        or if the summary is not JSON-able.
    """
    out = Path(out_dir)
    clash = sorted(set(result.summary) & set(_RESERVED))
    if clash:
        raise ValueError(f"summary key(s) {clash} are reserved in {SUMMARY_FILE}")
    files: dict[str, str] = {}
    texts: dict[str, str | bytes] = {}
    streams: dict[str, tuple] = {}  # series files, written row block by row block
    for group, keys in result.groups().items():
        fname = f"{_safe_name(group)}.csv"
        header = [names.column(k) for k in keys]
        if len(set(header)) != len(header):
            raise ValueError(f"series group {group!r}: keys {keys} give clashing CSV columns {header}")
        streams[fname] = (lambda fh, keys=keys: write_group_csv(fh, result, keys), False)
        files[f"series/{group}"] = fname
    if result.series:
        streams[TIDY_FILE] = (lambda fh: write_tidy(fh, result), True)
        files["series/long"] = TIDY_FILE
    for name, (header, rows) in result.tables.items():
        fname = f"table_{_safe_name(name)}.csv"
        texts[fname] = _csv_text(list(header), ([_fmt(v) for v in r] for r in rows))
        files[f"table/{name}"] = fname
    doc = {
        "scenario": result.name,
        "config": to_jsonable(result.config, path="config"),
        **to_jsonable(result.summary),
        **({"warnings": list(result.warnings)} if result.warnings else {}),
        "tables": {n: {"header": list(h), "rows": to_jsonable(r, path=f"tables.{n}")}
                   for n, (h, r) in result.tables.items()},
        "files": files,
    }
    for fname, text in result.attachments.items():
        texts[fname] = text
        files[f"attachment/{fname}"] = fname
    texts[SUMMARY_FILE] = json.dumps(doc, indent=2, allow_nan=False) + "\n"
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r} is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(f"--out {str(out)!r} cannot be created: {err.strerror or err}") from None
    written = {}
    try:
        # series and tables first, summary last: a complete summary.json means a complete run
        for fname, (write, binary) in streams.items():
            atomic_stream(out / fname, write, binary=binary)
            written[fname] = out / fname
        for fname in sorted(texts, key=lambda n: n == SUMMARY_FILE):
            atomic_write(out / fname, texts[fname])
            written[fname] = out / fname
    except OSError as err:
        raise ValueError(f"--out {str(out)!r} cannot be written: {err.strerror or err}") from None
    return written


def format_text_table(header, rows, *, title: str | None = None, float_format: str = "{:.4f}",
                      notes=()) -> str:
    """Aligned plain-text table (floats with ``float_format``, None as "n/a")."""
    def cell(v):
        if v is None:
            return "n/a"
        if isinstance(v, (float, np.floating)):
            return float_format.format(v)
        return str(v)

    cells = [[cell(v) for v in r] for r in rows]
    widths = [max([len(str(h))] + [len(r[i]) for r in cells]) for i, h in enumerate(header)]
    line = "  ".join(str(h).rjust(w) for h, w in zip(header, widths))
    out = ([title] if title else []) + [line, "-" * len(line)]
    out += ["  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in cells]
    return "\n".join(out + list(notes))
