"""Scenario configuration: frozen dataclasses with built-in defaults, read from TOML.

A scenario declares its configuration as a frozen dataclass whose fields carry their
defaults, and, in ``field(metadata=...)``:

- ``"range": (lo, hi)``: allowed closed interval (``None`` for an open end); for
  sequences every element is checked;
- ``"gt": lo``: strict lower bound (e.g. ``gt=0.0`` for a positive duration);
- ``"choices": (...)``: allowed values (strings);
- ``"unit"`` and ``"help"``: shown in ``--help`` and in error messages.

Supported field types: ``bool``, ``int``, ``float`` (ints accepted), ``str``,
``tuple[T, ...]`` (a TOML array) and nested config dataclasses (a TOML table).

A run's config file (``--config``, :func:`load_run_config`) may also name the ``robot``
(a preset name or TOML path, or a list of them) and the ``seed``; it is either flat (the
keys at the top level, as :func:`config_to_toml` writes) or a ``summary.json``'s
``config`` — ``{"scenario": {...}, "robot": ..., "seed": ...}`` — so a finished run
replays from its ``summary.json`` (JSON) or from that structure in TOML.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
import typing
from pathlib import Path
from typing import Any

__all__ = ["load_config", "config_from_dict", "config_to_dict", "check_config",
           "parse_override", "describe_config", "load_run_config", "config_to_toml", "RUN_KEYS"]

RUN_KEYS = ("robot", "seed")  # a run's keys beside the scenario config

_SCALARS = (bool, int, float, str)


def _hints(cls) -> dict[str, Any]:
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise TypeError(f"{cls!r} is not a config dataclass")
    return typing.get_type_hints(cls)


def _type_name(tp) -> str:
    if typing.get_origin(tp) is tuple:
        return f"array of {_type_name(typing.get_args(tp)[0])}"
    if dataclasses.is_dataclass(tp):
        return "table"
    return {bool: "boolean", int: "integer", float: "number", str: "string"}.get(tp, str(tp))


def _coerce(key: str, tp, value):
    """``value`` as type ``tp`` or ValueError naming ``key``."""
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ValueError(f"config key {key!r} must be a table, got {value!r}")
        return config_from_dict(tp, value, prefix=f"{key}.")
    if typing.get_origin(tp) is tuple:
        args = typing.get_args(tp)
        if len(args) != 2 or args[1] is not Ellipsis:
            raise TypeError(f"config key {key!r}: only tuple[T, ...] is supported")
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"config key {key!r} must be an {_type_name(tp)}, got {value!r}")
        return tuple(_coerce(f"{key}[{i}]", args[0], v) for i, v in enumerate(value))
    ok = (
        (tp is bool and isinstance(value, bool))
        or (tp is int and isinstance(value, int) and not isinstance(value, bool))
        or (tp is float and isinstance(value, (int, float)) and not isinstance(value, bool))
        or (tp is str and isinstance(value, str))
    )
    if not ok:
        raise ValueError(
            f"config key {key!r} must be a {_type_name(tp)}, got {value!r} ({type(value).__name__})"
        )
    if tp is float:
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"config key {key!r} = {value!r} must be finite")
    return value


def _check_value(key: str, value, meta) -> None:
    if isinstance(value, tuple):
        for i, v in enumerate(value):
            _check_value(f"{key}[{i}]", v, meta)
        return
    unit = f" {meta['unit']}" if "unit" in meta else ""
    if "choices" in meta and value not in meta["choices"]:
        raise ValueError(f"config key {key!r} = {value!r} is not one of {list(meta['choices'])}")
    if "range" in meta:
        lo, hi = meta["range"]
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise ValueError(
                f"config key {key!r} = {value!r}{unit} is out of range [{lo}, {hi}]"
            )
    if "gt" in meta and not value > meta["gt"]:
        raise ValueError(f"config key {key!r} = {value!r}{unit} is out of range: must be > {meta['gt']}")


def check_config(config, *, prefix: str = "") -> None:
    """Check every field of a config instance against its metadata (ValueError naming the key)."""
    hints = _hints(type(config))
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        key = prefix + f.name
        if dataclasses.is_dataclass(hints[f.name]):
            check_config(value, prefix=f"{key}.")
        else:
            _coerce(key, hints[f.name], value)
            _check_value(key, value, f.metadata)


def config_from_dict(cls, data: dict, *, prefix: str = ""):
    """Build ``cls`` from a (possibly partial) nested dict; missing keys keep their defaults.

    Raises:
        ValueError: unknown key, wrong type or out-of-range value (message names the key).
    """
    hints = _hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ValueError(
            f"unknown config key(s) {[prefix + k for k in unknown]}; allowed: "
            f"{[prefix + k for k in sorted(fields)]}"
        )
    values = {}
    for name, value in data.items():
        key = prefix + name
        tp = hints[name]
        if dataclasses.is_dataclass(tp) and isinstance(value, dict):
            # a partial nested table overrides the nested defaults
            base = config_to_dict(_default_of(fields[name]))
            value = _deep_merge(base, value)
        values[name] = _coerce(key, tp, value)
        if not dataclasses.is_dataclass(tp):
            _check_value(key, values[name], fields[name].metadata)
    config = cls(**values)
    check_config(config, prefix=prefix)
    return config


def _default_of(f: dataclasses.Field):
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    raise TypeError(f"config field {f.name!r} has no default")


def _deep_merge(base: dict, top: dict) -> dict:
    out = dict(base)
    for k, v in top.items():
        out[k] = _deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _expand_dotted(overrides: dict) -> dict:
    """``{"ramp.duration": 2}`` -> ``{"ramp": {"duration": 2}}``."""
    out: dict = {}
    for key, value in overrides.items():
        parts = str(key).split(".")
        node = out
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ValueError(f"config override {key!r} conflicts with a non-table value")
        node[parts[-1]] = _expand_dotted(value) if isinstance(value, dict) else value
    return out


def _read_file(path: str | Path) -> dict:
    """A TOML config, or (``.json``) a summary.json whose ``config`` it returns."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
        if p.suffix.lower() == ".json":
            doc = json.loads(text)
            if not (isinstance(doc, dict) and isinstance(doc.get("config"), dict)):
                raise ValueError("a JSON config must be a summary.json with a 'config' object")
            return doc["config"]
        return tomllib.loads(text)
    except FileNotFoundError:
        raise ValueError(f"config file {str(p)!r} does not exist") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, json.JSONDecodeError, ValueError) as err:
        raise ValueError(f"config file {str(p)!r} cannot be read: {err}") from None


def _split_run_keys(data: dict, where: str) -> tuple[dict, dict]:
    """(scenario keys, {robot, seed} given) of a flat or ``{"scenario": {...}, ...}`` dict."""
    data = dict(data)
    run = {k: data.pop(k) for k in RUN_KEYS if k in data}
    if isinstance(data.get("scenario"), dict):
        scenario = data.pop("scenario")
        if data:
            raise ValueError(f"{where}: key(s) {sorted(data)} beside the [scenario] table; allowed there: "
                             f"{list(RUN_KEYS)}")
        data = scenario
    if "robot" in run:
        r = run["robot"]
        if isinstance(r, str):
            run["robot"] = [r]
        elif not (isinstance(r, list) and r and all(isinstance(x, str) for x in r)):
            raise ValueError(f"{where}: 'robot' = {r!r} must be a preset name or TOML path, or a list of them")
    if "seed" in run and (isinstance(run["seed"], bool) or not isinstance(run["seed"], int)):
        raise ValueError(f"{where}: 'seed' = {run['seed']!r} must be an integer")
    return data, run


def load_run_config(cls, path: str | Path | None = None, overrides: dict | None = None):
    """(config of type ``cls``, {"robot": [names], "seed": int} as far as given) from
    defaults, then the file ``path`` (TOML, or a summary.json to replay), then ``overrides``
    (``robot`` and ``seed`` may be among them)."""
    data, run = ({}, {}) if path is None else _split_run_keys(_read_file(path), f"config file {str(path)!r}")
    top, top_run = _split_run_keys(_expand_dotted(overrides or {}), "--set")
    return config_from_dict(cls, _deep_merge(data, top)), {**run, **top_run}


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ValueError(f"{v!r} ({type(v).__name__}) has no TOML form here")


def _toml_lines(config, prefix: str = "") -> list[str]:
    lines, tables = [], []
    for f in dataclasses.fields(config):
        v = getattr(config, f.name)
        if dataclasses.is_dataclass(v):
            tables.append((f.name, v))
            continue
        note = ", ".join(x for x in (f.metadata.get("unit"), f.metadata.get("help")) if x)
        lines.append(f"{f.name} = {_toml_value(v)}" + (f"  # {note}" if note else ""))
    for name, v in tables:
        lines += ["", f"[{prefix}{name}]", *_toml_lines(v, f"{prefix}{name}.")]
    return lines


def config_to_toml(config, *, robot=None, seed: int | None = None, header: str = "") -> str:
    """The config (and the run's ``robot`` list and ``seed``) as TOML that
    :func:`load_run_config` reads back to the same values (floats as ``repr``: exact)."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    if robot is not None:
        lines.append(f"robot = {_toml_value(list(robot))}")
    if seed is not None:
        lines.append(f"seed = {_toml_value(int(seed))}")
    return "\n".join(lines + _toml_lines(config)) + "\n"


def load_config(cls, path: str | Path | None = None, overrides: dict | None = None):
    """The config of type ``cls``: defaults, then the TOML file ``path``, then ``overrides``.

    Args:
        cls: a config dataclass type.
        path: TOML file or None (defaults only).
        overrides: ``{key: value}``; keys may be dotted (``"ramp.duration"``) for nested tables.

    Raises:
        ValueError: unreadable file, bad TOML, unknown key, wrong type, out-of-range value.
    """
    data: dict = {}
    if path is not None:
        p = Path(path)
        try:
            data = tomllib.loads(p.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ValueError(f"config file {str(p)!r} does not exist") from None
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
            raise ValueError(f"config file {str(p)!r} cannot be read: {err}") from None
    if overrides:
        data = _deep_merge(data, _expand_dotted(overrides))
    return config_from_dict(cls, data)


def config_to_dict(config) -> dict:
    """Nested plain dict (tuples as lists), JSON- and TOML-able."""
    out = {}
    for f in dataclasses.fields(config):
        v = getattr(config, f.name)
        if dataclasses.is_dataclass(v):
            v = config_to_dict(v)
        elif isinstance(v, tuple):
            v = list(v)
        out[f.name] = v
    return out


def parse_override(text: str) -> tuple[str, Any]:
    """``"key=value"`` with a TOML value (``duration=2.5``, ``weights_g=[100, 200]``,
    ``mode="x"``); a bare word that is not TOML is taken as a string."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ValueError(f"--set {text!r}: expected KEY=VALUE")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value


def describe_config(cls, *, prefix: str = "") -> list[str]:
    """One line per key: name, type, default, unit, range, help (for ``--help``)."""
    hints = _hints(cls)
    lines = []
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            lines.extend(describe_config(tp, prefix=f"{prefix}{f.name}."))
            continue
        default = _default_of(f)
        meta = f.metadata
        extra = []
        if "range" in meta:
            extra.append(f"range {list(meta['range'])}")
        if "gt" in meta:
            extra.append(f"> {meta['gt']}")
        if "choices" in meta:
            extra.append(f"one of {list(meta['choices'])}")
        unit = f" {meta['unit']}" if "unit" in meta else ""
        text = f"{prefix}{f.name} ({_type_name(tp)}, default {default!r}{unit}"
        text += (", " + ", ".join(extra) if extra else "") + ")"
        if "help" in meta:
            text += f": {meta['help']}"
        lines.append(text)
    return lines
