"""Sweep points: ``--param`` parsing, grid / random expansion, validation, stable ids.

A *point* is one scenario run: (scenario module, robot, seed, full scenario config). Its
id is a hash of exactly that, so a point is recognised on ``--resume`` whatever order or
spelling produced it (``Kp=12`` and ``Kp=12.0`` are the same point).

Grid: the cartesian product of every ``KEY=V1,V2,...`` axis (the last axis varies fastest).
Random: ``--random N`` draws N times, uniformly, every ``KEY=LO:HI`` parameter (integers
inclusive of both ends for int keys and ``seed``) from ``numpy.random.default_rng(sample_seed)``;
list axes are crossed with the N draws.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import itertools
import json
import math
import sys
import tomllib
import typing
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from models import load_robot
from models.validation import integer
from scenarios.cli.registry import COMMANDS
from scenarios.io.config import config_to_dict, load_config

__all__ = ["SweepPoint", "ParamAxis", "parse_param", "split_top_level", "resolve_scenario",
           "import_root", "plan_sweep", "point_id", "SPECIAL_KEYS", "MAX_POINTS", "MAX_SEEDS",
           "MAX_BOUND"]

OWN_MODULE = "module:"  # prefix of a scenario module outside the ctwin registry
MAX_POINTS = 10_000   # points per sweep (grid size x random draws x seeds x robots)
MAX_SEEDS = 1_000     # --seeds N
MAX_BOUND = 1e12      # |LO|, |HI| of a --param KEY=LO:HI

SPECIAL_KEYS = ("robot", "seed")


@dataclass(frozen=True)
class ParamAxis:
    """One ``--param``: ``values`` (a list axis) or ``bounds`` = (lo, hi) (random)."""

    key: str
    values: tuple = ()
    bounds: tuple[float, float] | None = None


@dataclass(frozen=True)
class SweepPoint:
    """One run of the sweep.

    Attributes:
        id: 16 hex digits, sha256 of the canonical (scenario, robot parameters, seed, config).
        index: position in the sweep (row order of the aggregated table).
        scenario: module name, e.g. "scenarios.experiments.x_push".
        params: {swept key: resolved value}, in ``--param`` order.
        robot: robot preset name; robot_params: RobotParams fields (JSON-able dict).
        seed: int >= 0; config: full resolved scenario config (nested dict).
    """

    id: str
    index: int
    scenario: str
    params: dict
    robot: str
    robot_params: dict
    seed: int
    config: dict


def _toml_value(text: str):
    """A TOML value, or the stripped text itself if it is not TOML (a bare word)."""
    raw = text.strip()
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw


def split_top_level(text: str, sep: str = ",") -> list[str]:
    """Split at ``sep`` outside brackets, braces and quotes: ``"[1,2],[3]"`` -> 2 parts."""
    parts, depth, quote, cur = [], 0, None, []
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == sep and depth == 0:
            parts.append("".join(cur))
            cur = []
            continue
        cur.append(ch)
    parts.append("".join(cur))
    return parts


def parse_param(text: str) -> ParamAxis:
    """``"KEY=V1,V2,..."`` (TOML values or bare words) or ``"KEY=LO:HI"`` (numbers)."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key or not raw.strip():
        raise ValueError(f"--param {text!r}: expected KEY=V1,V2,... or KEY=LO:HI")
    pieces = split_top_level(raw, ":")
    if len(pieces) == 2 and "," not in raw:
        lo, hi = (_toml_value(p) for p in pieces)
        ok = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (lo, hi))
        if ok:
            if not (math.isfinite(lo) and math.isfinite(hi) and abs(lo) <= MAX_BOUND and abs(hi) <= MAX_BOUND):
                raise ValueError(f"--param {text!r}: LO and HI must be finite numbers within +-{MAX_BOUND:g}")
            if not lo < hi:
                raise ValueError(f"--param {text!r}: LO:HI needs LO < HI")
            return ParamAxis(key, bounds=(lo, hi))
    values = tuple(_toml_value(p) for p in split_top_level(raw))
    if any(isinstance(v, str) and not v for v in values):
        raise ValueError(f"--param {text!r}: empty value in the list")
    return ParamAxis(key, values=values)


def _import_own(name: str) -> ModuleType:
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as err:
        if err.name is None or not (name + ".").startswith(err.name + "."):
            raise  # the module exists but one of its imports is missing
        raise ValueError(f"scenario {OWN_MODULE}{name}: no module {name!r} ({err})") from None


def resolve_scenario(scenario) -> ModuleType:
    """A scenario module from a module object, a ``ctwin`` command name (``x-push``), a
    registered module path (``scenarios.experiments.x_push`` or ``x_push``), a module already
    loaded, or ``module:NAME`` (an explicit request to import the caller's own module NAME).
    Any other name is rejected before anything is imported."""
    if isinstance(scenario, ModuleType):
        module = scenario
    else:
        name = str(scenario)
        registered = {mod for mod, _ in COMMANDS.values()}
        dotted = f"scenarios.experiments.{name.replace('-', '_')}"
        target = (COMMANDS[name][0] if name in COMMANDS else name if name in registered
                  else dotted if dotted in registered else None)
        if target is not None:
            module = importlib.import_module(target)
        elif name.startswith(OWN_MODULE) and name[len(OWN_MODULE):]:  # explicit: the caller's own module
            module = _import_own(name[len(OWN_MODULE):])
        elif name in sys.modules:  # already imported (a library caller's own scenario module)
            module = sys.modules[name]
        else:  # checked against the registry: an arbitrary name is never imported
            raise ValueError(f"scenario {name!r} is neither a ctwin command ({sorted(COMMANDS)}) "
                             f"nor a loaded scenario module (your own module: {OWN_MODULE}NAME)")
    missing = [a for a in ("CONFIG", "run") if not hasattr(module, a)]
    if missing:
        raise ValueError(f"scenario {module.__name__!r} lacks {missing} (the scenario protocol)")
    return module


def import_root(module: ModuleType) -> str | None:
    """The sys.path entry ``module`` was imported from (for workers in fresh processes)."""
    file = getattr(module, "__file__", None)
    if not file:
        return None
    path = Path(file).resolve()
    depth = module.__name__.count(".") + (path.name == "__init__.py")
    return str(path.parents[depth])


def _field_type(cls, key: str):
    """Type of the dotted config key ``key`` of config class ``cls`` (ValueError if unknown)."""
    tp = cls
    for part in key.split("."):
        hints = typing.get_type_hints(tp) if dataclasses.is_dataclass(tp) else {}
        if part not in hints:
            allowed = sorted(typing.get_type_hints(tp)) if dataclasses.is_dataclass(tp) else []
            raise ValueError(f"--param {key!r}: unknown config key; allowed: {list(SPECIAL_KEYS) + allowed}")
        tp = hints[part]
    return tp


def _draw(axis: ParamAxis, tp, rng):
    lo, hi = axis.bounds
    if tp is int:
        if not (float(lo).is_integer() and float(hi).is_integer()):
            raise ValueError(f"--param {axis.key}={lo}:{hi}: integer key needs integer bounds")
        return int(rng.integers(int(lo), int(hi), endpoint=True))
    if tp is float:
        return float(rng.uniform(float(lo), float(hi)))
    raise ValueError(f"--param {axis.key}={lo}:{hi}: LO:HI needs a number key, not {tp}")


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def point_id(scenario: str, robot_params: dict, seed: int, config: dict) -> str:
    """16 hex digits of sha256 over the canonical JSON of the point."""
    text = _canonical({"scenario": scenario, "robot": robot_params, "seed": seed, "config": config})
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _lookup(config: dict, key: str):
    node = config
    for part in key.split("."):
        node = node[part]
    return node


def plan_sweep(scenario, *, params=(), robots=None, config_file=None, overrides=None,
               random: int | None = None, sample_seed: int = 0,
               seeds: int | None = None, progress=None) -> tuple[ModuleType, list[SweepPoint]]:
    """Expand and validate every point before anything runs.

    Args:
        scenario: see ``resolve_scenario``.
        params: ``--param`` strings or ``ParamAxis``; keys are config keys (dotted),
            ``robot`` or ``seed``.
        robots: robot names / .toml paths (default ``module.DEFAULT_ROBOTS``); an axis.
        config_file, overrides: base config (``--config``, ``--set`` {key: value}).
        random: N draws of the LO:HI parameters (required iff there are any).
        sample_seed: seed of the sampling Generator.
        seeds: ``--seeds N`` = seed axis 0..N-1 (default: seed 0), N <= MAX_SEEDS.
        progress: ``Progress``-like; told the point count before a long expansion.

    Returns:
        (module, points in sweep order, duplicates removed). Raises ValueError naming the
        key (and the point) for anything invalid.
    """
    module = resolve_scenario(scenario)
    overrides = dict(overrides or {})
    axes = [a if isinstance(a, ParamAxis) else parse_param(a) for a in params]
    keys = [a.key for a in axes]
    for key in set(keys):
        if keys.count(key) > 1:
            raise ValueError(f"--param {key!r} is given more than once")
        if key in overrides:
            raise ValueError(f"{key!r} is given with both --set and --param")
    if "robot" in keys and robots is not None:
        raise ValueError("robot is given with both --robot and --param robot=...")
    if "seed" in keys and seeds is not None:
        raise ValueError("seed is given with both --seeds and --param seed=...")
    if seeds is not None:
        integer("--seeds", seeds, 1, MAX_SEEDS)
    types_ = {a.key: (str if a.key == "robot" else int if a.key == "seed" else
                      _field_type(module.CONFIG, a.key)) for a in axes}
    randoms = [a for a in axes if a.bounds is not None]
    if randoms and random is None:
        raise ValueError(f"--param {randoms[0].key}=LO:HI needs --random N")
    if random is not None:
        integer("--random", random, 1, MAX_POINTS)
    if random is not None and not randoms:
        raise ValueError("--random N needs at least one --param KEY=LO:HI")
    integer("--sample-seed", sample_seed, 0)

    rng = np.random.default_rng(sample_seed)
    draws = [{a.key: _draw(a, types_[a.key], rng) for a in randoms} for _ in range(random or 0)]
    lists = [a for a in axes if a.bounds is None]
    if "robot" not in keys:
        default = getattr(module, "DEFAULT_ROBOTS", ("paper-7disc",))
        lists.insert(0, ParamAxis("robot", tuple(robots or default)))
    if "seed" not in keys:
        lists.append(ParamAxis("seed", tuple(range(seeds)) if seeds else (0,)))
    robot_axis = next(a for a in lists if a.key == "robot")
    swept = keys + (["robot"] if "robot" not in keys and len(set(robot_axis.values)) > 1 else []) \
        + (["seed"] if seeds is not None else [])

    grids = [a.values for a in lists] + ([draws] if draws else [])
    total = math.prod(len(g) for g in grids)
    if total > MAX_POINTS:
        raise ValueError(f"the sweep has {total} points ({' x '.join(str(len(g)) for g in grids)}); "
                         f"allowed at most {MAX_POINTS}")
    if progress is not None and total > 100:
        progress.write(f"planning {total} points (each config validated) ...")
    robot_cache: dict = {}
    points, seen = [], set()
    for combo in itertools.product(*grids):
        values = dict(zip((a.key for a in lists), combo))
        if draws:
            values.update(combo[-1])
        label = ", ".join(f"{k}={values[k]!r}" for k in keys) or "defaults"
        rname, seed = values.pop("robot"), values.pop("seed")
        integer(f"point ({label}): seed", seed, 0)
        if str(rname) not in robot_cache:
            robot_cache[str(rname)] = load_robot(str(rname))
        robot = robot_cache[str(rname)]
        try:
            config = config_to_dict(load_config(module.CONFIG, config_file, {**overrides, **values}))
        except ValueError as err:
            raise ValueError(f"point ({label}): {err}") from None
        rparams = dataclasses.asdict(robot)
        pid = point_id(module.__name__, rparams, seed, config)
        if pid in seen:
            continue
        seen.add(pid)
        resolved = {k: robot.name if k == "robot" else seed if k == "seed" else _lookup(config, k)
                    for k in swept}
        points.append(SweepPoint(pid, len(points), module.__name__, resolved, robot.name,
                                 rparams, seed, config))
    return module, points
