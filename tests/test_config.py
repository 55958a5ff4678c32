"""Scenario configs: defaults, TOML, overrides, and rejection of bad keys/types/ranges."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from scenarios.io.config import (check_config, config_from_dict, config_to_dict, describe_config,
                              load_config, parse_override)


@dataclass(frozen=True)
class Ramp:
    duration: float = field(default=10.0, metadata={"gt": 0.0, "unit": "s", "help": "ramp time"})
    peak: float = field(default=1.5, metadata={"range": (0.0, 20.0), "unit": "N"})


@dataclass(frozen=True)
class Cfg:
    weight: float = field(default=0.5, metadata={"range": (0.0, 5.0), "unit": "kg"})
    steps: int = field(default=3, metadata={"range": (1, 100)})
    unload: bool = False
    mode: str = field(default="step", metadata={"choices": ("step", "impulse")})
    weights_g: tuple[float, ...] = field(default=(100.0, 200.0), metadata={"range": (0.0, 5000.0)})
    ramp: Ramp = field(default_factory=Ramp)


def _write(tmp_path, text):
    p = tmp_path / "c.toml"
    p.write_text(text, encoding="utf-8")
    return p


def test_defaults_without_file():
    assert load_config(Cfg) == Cfg()
    check_config(Cfg())


def test_file_then_overrides(tmp_path):
    p = _write(tmp_path, 'weight = 1\nmode = "impulse"\nweights_g = [100, 300.5]\n[ramp]\npeak = 2.0\n')
    c = load_config(Cfg, p, {"steps": 7, "ramp.duration": 4.0})
    assert c.weight == 1.0 and isinstance(c.weight, float)
    assert c.mode == "impulse" and c.steps == 7 and c.weights_g == (100.0, 300.5)
    # a partial nested table keeps the other nested defaults; dotted override reaches in
    assert c.ramp == Ramp(duration=4.0, peak=2.0)
    # overrides win over the file
    assert load_config(Cfg, p, {"weight": 2.0}).weight == 2.0


@pytest.mark.parametrize("data, key", [
    ({"wieght": 1.0}, "wieght"),
    ({"ramp": {"peek": 1.0}}, "ramp.peek"),
])
def test_unknown_key_named(data, key):
    with pytest.raises(ValueError, match=f"unknown config key.*'{key}'"):
        config_from_dict(Cfg, data)


@pytest.mark.parametrize("data, key", [
    ({"weight": "heavy"}, "weight"),
    ({"weight": True}, "weight"),
    ({"steps": 2.5}, "steps"),
    ({"steps": True}, "steps"),
    ({"unload": 1}, "unload"),
    ({"mode": 3}, "mode"),
    ({"weights_g": 100.0}, "weights_g"),
    ({"weights_g": [100.0, "x"]}, r"weights_g\[1\]"),
    ({"ramp": 3.0}, "ramp"),
])
def test_wrong_type_named(data, key):
    with pytest.raises(ValueError, match=f"config key '{key}' must be"):
        config_from_dict(Cfg, data)


@pytest.mark.parametrize("data, key", [
    ({"weight": 5.01}, "weight"),
    ({"weight": -0.1}, "weight"),
    ({"steps": 0}, "steps"),
    ({"weights_g": [100.0, 6000.0]}, r"weights_g\[1\]"),
    ({"ramp": {"duration": 0.0}}, "ramp.duration"),
    ({"ramp": {"peak": 21.0}}, "ramp.peak"),
])
def test_out_of_range_named(data, key):
    with pytest.raises(ValueError, match=f"config key '{key}' = .* out of range"):
        config_from_dict(Cfg, data)


def test_bounds_are_inclusive():
    c = config_from_dict(Cfg, {"weight": 5.0, "steps": 100, "ramp": {"peak": 0.0}})
    assert (c.weight, c.steps, c.ramp.peak) == (5.0, 100, 0.0)


def test_choices_and_non_finite():
    with pytest.raises(ValueError, match="'mode' = 'ramp' is not one of"):
        config_from_dict(Cfg, {"mode": "ramp"})
    with pytest.raises(ValueError, match="'weight' = nan must be finite"):
        config_from_dict(Cfg, {"weight": float("nan")})


def test_bad_files(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_config(Cfg, tmp_path / "missing.toml")
    with pytest.raises(ValueError, match="cannot be read"):
        load_config(Cfg, _write(tmp_path, "weight = = 1\n"))
    with pytest.raises(ValueError, match="unknown config key"):
        load_config(Cfg, _write(tmp_path, "[extra]\na = 1\n"))


def test_to_dict_round_trip():
    c = Cfg(weight=1.25, weights_g=(1.0, 2.0), ramp=Ramp(duration=3.0))
    d = config_to_dict(c)
    assert d["weights_g"] == [1.0, 2.0] and d["ramp"] == {"duration": 3.0, "peak": 1.5}
    assert config_from_dict(Cfg, d) == c


def test_parse_override():
    assert parse_override("ramp.duration=2.5") == ("ramp.duration", 2.5)
    assert parse_override("weights_g=[100, 200]") == ("weights_g", [100, 200])
    assert parse_override('mode="impulse"') == ("mode", "impulse")
    assert parse_override("mode=impulse") == ("mode", "impulse")
    assert parse_override("unload=true") == ("unload", True)
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_override("duration")


def test_describe_lists_every_key():
    text = "\n".join(describe_config(Cfg))
    for key in ("weight", "steps", "unload", "mode", "weights_g", "ramp.duration", "ramp.peak"):
        assert key in text
    assert "range [0.0, 5.0]" in text and "> 0.0" in text and "ramp time" in text
