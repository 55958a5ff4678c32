"""Robot presets: TOML files in ``models/presets/``, loaded by name or path."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

from .params import RobotParams
from .validation import integer, number

__all__ = ["PRESET_DIR", "available_robots", "load_robot"]

PRESET_DIR = Path(__file__).resolve().parent / "presets"


def available_robots() -> list[str]:
    """Names of the bundled presets, sorted."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml"))


def load_robot(name_or_path: str | Path) -> RobotParams:
    """Load a robot by preset name (``"paper-7disc"``) or by a TOML file path.

    Raises:
        ValueError: unknown preset, unreadable/invalid TOML, unknown or missing keys,
            or a value outside its allowed range (message names the field).
    """
    if isinstance(name_or_path, RobotParams):
        return name_or_path
    path = Path(name_or_path)
    if path.suffix != ".toml":
        if str(name_or_path) not in available_robots():
            raise ValueError(
                f"robot = {str(name_or_path)!r} is not a preset; choose one of "
                f"{available_robots()} or give a .toml path"
            )
        path = PRESET_DIR / f"{name_or_path}.toml"
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"robot file {str(path)!r} does not exist") from None
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ValueError(f"robot file {str(path)!r} cannot be read: {err}") from None
    fields = {f.name: f for f in dataclasses.fields(RobotParams)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ValueError(f"robot file {str(path)!r}: unknown key(s) {unknown}; allowed {sorted(fields)}")
    data.setdefault("name", path.stem)
    missing = sorted(
        k for k, f in fields.items()
        if k not in data and f.default is dataclasses.MISSING
    )
    if missing:
        raise ValueError(f"robot file {str(path)!r}: missing key(s) {missing}")
    integer("n_discs", data["n_discs"])
    for key, value in data.items():
        if key not in ("name", "n_discs"):
            data[key] = number(key, value)
    return RobotParams(**data)
