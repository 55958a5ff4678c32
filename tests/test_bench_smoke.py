"""The benchmarks run and print JSON (smoke: --quick, one repeat; no timing is asserted)."""

import json

import pytest

from scenarios.cli.main import main as cli_main


@pytest.mark.parametrize("target", ["twin", "twin-ratio", "estimators",
                                    pytest.param("recording", marks=pytest.mark.slow),
                                    pytest.param("sweep", marks=pytest.mark.slow),
                                    pytest.param("calibration", marks=pytest.mark.slow)])
def test_bench_quick_prints_json(target, capsys):
    assert cli_main(["bench", target, "--quick", "--repeats", "1"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc


def test_bench_rejects_zero_repeats(capsys):
    assert cli_main(["bench", "twin", "--repeats", "0"]) == 2
    assert "--repeats = 0 is out of range" in capsys.readouterr().err


def test_every_bench_target_resolves_to_a_module_with_main():
    """The fast tier imports the slow benchmarks too (a broken import fails here, not at the end)."""
    import importlib

    from scenarios.bench.command import TARGETS

    assert sorted(TARGETS) == ["calibration", "estimators", "memory", "recording", "sweep", "twin",
                             "twin-ratio"]
    for module in TARGETS.values():
        assert callable(importlib.import_module(module).main), module
