"""On-disk cache of separate calibration runs: a lab calibrates its robot once and reuses it.

A cached calibration is the TOML of :meth:`estimators.calibration.Calibration.to_toml`, named
by a key: the SHA-256 of the nominal preset's parameters, the as-built robot's seed, the
calibration run's noise seed, the ``calibrate`` protocol's config and a digest of the source
that produced it (``twin/``, ``models/``, ``estimators/`` and the protocol module), so any change
of the physics, the presets or the fit gives a new key. Location: ``$CTWIN_CACHE_DIR``, else
``$XDG_CACHE_HOME/continuum-twin``, else ``~/.cache/continuum-twin``; files are written
atomically (a temporary file in the same directory, then a rename), so concurrent runs never
read a partial file. A file that cannot be read is identified again and replaced.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from estimators.calibration import Calibration, load_calibration

__all__ = ["CACHE_ENV", "cache_dir", "source_digest", "calibration_key", "cache_path", "load", "store"]

CACHE_ENV = "CTWIN_CACHE_DIR"
_ROOT = Path(__file__).resolve().parents[2]
_SOURCES = ("twin", "models", "estimators", "scenarios/experiments/calibrate.py")
_SUFFIXES = (".py", ".toml", ".xml", ".json")


def cache_dir() -> Path:
    """The cache directory (module doc); not created here."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    if os.environ.get("XDG_CACHE_HOME"):
        return Path(os.environ["XDG_CACHE_HOME"]) / "continuum-twin"
    return Path.home() / ".cache" / "continuum-twin"


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """SHA-256 over the path and bytes of every source file the calibration depends on."""
    h = hashlib.sha256()
    for entry in _SOURCES:
        base = _ROOT / entry
        files = [base] if base.is_file() else sorted(
            p for p in base.rglob("*") if p.is_file() and p.suffix in _SUFFIXES and "__pycache__" not in p.parts)
        for p in files:
            h.update(p.relative_to(_ROOT).as_posix().encode())
            h.update(b"\0")
            h.update(p.read_bytes())
            h.update(b"\0")
    return h.hexdigest()


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return repr(value)


def calibration_key(robot, *, as_built: int, seed: int, config) -> str:
    """Hex SHA-256 naming one calibration run: ``robot`` (RobotParams), the as-built seed (-1:
    as drawn), the run's noise ``seed`` and the protocol ``config`` (a CalibrateConfig)."""
    doc = {"robot": dataclasses.asdict(robot), "as_built": int(as_built), "seed": int(seed),
           "protocol": dataclasses.asdict(config), "source": source_digest()}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=_jsonable).encode()).hexdigest()


def cache_path(robot_name: str, key: str) -> Path:
    """Where the calibration ``key`` of robot ``robot_name`` is cached."""
    return cache_dir() / "calibration" / f"{robot_name}-{key[:24]}.toml"


def load(path: Path) -> Calibration | None:
    """The cached calibration at ``path``, or None if there is none (or it cannot be read)."""
    if not path.is_file():
        return None
    try:
        return load_calibration(path)
    except ValueError:
        return None


def store(path: Path, calibration: Calibration) -> Path | None:
    """Write ``calibration`` to ``path`` atomically; None if the directory is not writable."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(calibration.to_toml())
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError:
        return None
    return path
