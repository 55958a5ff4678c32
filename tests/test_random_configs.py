"""Property: random valid push configs (seeded, short) always give a finite summary.json."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from models import load_robot
from scenarios.experiments import push
from scenarios.io.config import load_config
from scenarios.io.results import write_outputs


def _random_config(rng: np.random.Generator) -> dict:
    """A valid push config inside the documented ranges, small loads, under a second of pushing
    (hysteresis only with a non-linear material: a linear law has no loading branch). Gauge noise
    up to 0.02 N: above ~0.03 N a slack cable's readings (0 N + noise + the as-built offset) fall
    below the estimators' −0.1 N sanity bound within a second, and the run is rejected by design
    with a one-line error (tests/test_error_boundary.py), not a NaN."""
    config = _draw(rng)
    if config["material"] == "linear":
        config["hysteresis"] = False
    return config


def _draw(rng: np.random.Generator) -> dict:
    d = rng.normal(size=3)
    pick = lambda options: [str(o) for o in options if rng.random() < 0.6] or [str(rng.choice(options))]  # noqa: E731
    return {
        "direction": (d / np.linalg.norm(d)).tolist(), "force_max_N": float(rng.uniform(0.0, 1.5)),
        "preroll_s": float(rng.uniform(0.0, 0.2)), "ramp_s": float(rng.uniform(0.1, 0.4)),
        "hold_s": float(rng.uniform(0.0, 0.2)), "unload": bool(rng.random() < 0.5),
        "hanging_mass_kg": float(rng.uniform(0.0, 0.6)), "cable": int(rng.integers(1, 4)),
        "material": str(rng.choice(["linear", "eq44", "eq45", "eq46", "auto"])),
        "hysteresis": bool(rng.random() < 0.3), "friction": bool(rng.random() < 0.5),
        "gravity_on_robot": bool(rng.random() < 0.3), "mocap_rate": float(rng.uniform(60.0, 240.0)),
        "mocap_position_noise": float(rng.uniform(0.0, 5e-4)), "mocap_orientation_noise": float(rng.uniform(0.0, 1e-2)),
        "tension_noise": float(rng.uniform(0.0, 0.02)), "estimators": pick(["IFS", "EIFS", "EFOGM"]),
        "lc_modes": pick(["constant", "measured", "model", "oracle"]),
        "routing": str(rng.choice(["arc", "chord"])), "q_source": str(rng.choice(["position", "orientation"])),
        "prior": str(rng.choice(["paper", "force"])), "kp": float(rng.uniform(2.0, 40.0)),
        "velocity_cutoff_hz": float(rng.uniform(2.0, 30.0)), "simulate_model": bool(rng.random() < 0.4),
        "frame_interval_s": 0.5,
    }


def _numbers(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from _numbers(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _numbers(v)
    elif isinstance(obj, float):
        yield obj


@pytest.mark.parametrize("seed", range(5))
def test_random_valid_config_gives_finite_summary(seed, tmp_path):
    rng = np.random.default_rng(1000 + seed)
    config = load_config(push.CONFIG, None, _random_config(rng))
    robot = load_robot(str(rng.choice(["paper-3disc", "paper-7disc"])))
    result = push.run(config, robot=robot, seed=seed)
    write_outputs(result, tmp_path)  # json with allow_nan=False: a NaN would already fail here
    text = (tmp_path / "summary.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    doc = json.loads(text)
    values = list(_numbers(doc))
    assert values and all(math.isfinite(v) for v in values)
    assert all(np.all(np.isfinite(v)) for v in result.series.values())
    assert doc["mae_N"], "every configured estimator is scored"
