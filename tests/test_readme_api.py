"""The README's Python API example runs as printed (the code block is executed)."""

import re
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).parents[1] / "README.md"


def _api_block() -> str:
    text = README.read_text(encoding="utf-8")
    section = text.split("## Python API", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1, "the Python API section holds one python block"
    return blocks[0]


def test_readme_python_api_example_runs(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    import matplotlib
    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    exec(compile(_api_block(), str(README), "exec"), ns)
    ns["plt"].close("all")
    assert (tmp_path / "lab.csv").is_file() and (tmp_path / "fx.png").stat().st_size > 1000
    log, eifs, efogm = ns["log"], ns["eifs"], ns["efogm"]
    assert eifs.wrench.shape == efogm.wrench.shape == (len(log), 6)
    # a static 1 N push: both near it (measured, seed 0: EIFS 0.916 N, EFOGM 0.836 N; the model-Lc
    # |ΔF| MAE of x-push is 0.27 / 0.37 N)
    assert abs(np.mean(eifs.wrench[:, 0]) - 1.0) < 0.3
    assert abs(np.mean(efogm.wrench[-60:, 0]) - 1.0) < 0.3
