"""Replayable configs: example TOMLs, robot and seed in the file, --show-config, summary.json replay."""

import importlib
import tomllib
from pathlib import Path

import pytest

from scenarios.cli.main import main as ctwin
from scenarios.cli.registry import COMMANDS
from scenarios.io.config import config_to_toml, load_run_config

CONFIGS = Path(__file__).parents[1] / "scenarios" / "configs"
SCENARIOS = ("x-push", "push", "hanging-weights", "step-response", "error-budget", "estimate", "calibrate",
             "monte-carlo")


@pytest.mark.parametrize("command", SCENARIOS)
def test_example_config_per_scenario_holds_its_defaults(command):
    module = importlib.import_module(COMMANDS[command][0])
    config, run = load_run_config(module.CONFIG, CONFIGS / f"{command}.toml")
    assert config == module.CONFIG()
    assert run == {"robot": list(module.DEFAULT_ROBOTS), "seed": 0}


def test_show_config_round_trips_exactly(capsys, tmp_path):
    from scenarios.experiments.x_push import CONFIG

    args = ["x-push", "--show-config", "--robot", "paper-3disc", "--seed", "7", "--set", "ramp_s=2.5",
            "--set", "mocap_position_noise=1.2345678901234567e-4", "--set", 'lc_modes=["model"]']
    assert ctwin(args) == 0
    text = capsys.readouterr().out
    config, run = load_run_config(CONFIG, _write(tmp_path / "c.toml", text))
    assert run == {"robot": ["paper-3disc"], "seed": 7}
    assert config.mocap_position_noise == 1.2345678901234567e-4 and config.ramp_s == 2.5
    assert config == CONFIG(ramp_s=2.5, mocap_position_noise=1.2345678901234567e-4, lc_modes=("model",))
    doc = tomllib.loads(text)
    assert doc["robot"] == ["paper-3disc"] and doc["seed"] == 7
    assert tomllib.loads(config_to_toml(config)) == {k: v for k, v in doc.items() if k not in ("robot", "seed")}


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


def test_file_robot_and_seed_yield_to_the_command_line(tmp_path):
    from scenarios.experiments.x_push import CONFIG

    path = _write(tmp_path / "c.toml", 'robot = "paper-3disc"\nseed = 5\nramp_s = 3.0\n')
    config, run = load_run_config(CONFIG, path, {"seed": 9})
    assert run == {"robot": ["paper-3disc"], "seed": 9} and config.ramp_s == 3.0


@pytest.mark.parametrize("text, message", [
    ('seed = "x"\n', "'seed' = 'x' must be an integer"),
    ("robot = 3\n", "'robot' = 3 must be a preset name"),
    ('extra = 1\n[scenario]\nramp_s = 1.0\n', r"key\(s\) \['extra'\] beside the \[scenario\] table"),
    ("rampp_s = 1.0\n", "unknown config key"),
])
def test_bad_run_keys(tmp_path, text, message):
    from scenarios.experiments.x_push import CONFIG

    with pytest.raises(ValueError, match=message):
        load_run_config(CONFIG, _write(tmp_path / "c.toml", text))


def test_summary_json_replays_the_run_bit_identically(tmp_path):
    """Run a short x-push, then replay it from its summary.json alone (robot and seed from the
    file): every output file is byte-identical; the show-config TOML replays it too."""
    first = tmp_path / "first"
    assert ctwin(["x-push", "--robot", "paper-7disc", "--seed", "4", "--set", "preroll_s=0.1",
                  "--set", "ramp_s=0.3", "--set", "hold_s=0.0", "--set", "simulate_model=false",
                  "--set", "mocap_position_noise=3e-4", "--out", str(first), "--quiet"]) == 0
    assert ctwin(["x-push", "--config", str(first / "summary.json"), "--out", str(tmp_path / "again"),
                  "--quiet"]) == 0
    files = sorted(p.name for p in first.iterdir())
    assert "force.csv" in files and files == sorted(p.name for p in (tmp_path / "again").iterdir())
    for name in files:
        assert (first / name).read_bytes() == (tmp_path / "again" / name).read_bytes(), name
    other = tmp_path / "other"
    assert ctwin(["x-push", "--config", str(first / "summary.json"), "--seed", "5", "--out", str(other),
                  "--quiet"]) == 0
    assert (first / "force.csv").read_bytes() != (other / "force.csv").read_bytes()   # the seed matters
