"""Worker pools never outlive their parent: the error budget killed with -9 leaves no worker."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scenarios.cli.pool import PARENT_POLL_S, terminate, worker_pool

ROOT = Path(__file__).resolve().parents[1]


def _children(pid: int) -> list[int]:
    """Live processes whose parent is ``pid`` (from /proc)."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"


def _square(x):
    return x * x


def test_pool_runs_and_terminates():
    pool = worker_pool(2)
    assert list(pool.map(_square, range(5))) == [0, 1, 4, 9, 16]
    terminate(pool)


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_killed_error_budget_leaves_no_worker():
    argv = [sys.executable, "-m", "scenarios.cli", "error-budget", "--quiet", "--set", "workers=2",
            "--set", "seeds=1", "--set", "ramp_s=30", "--set", "hold_s=0", "--set", "unload=false",
            "--set", "sources=['friction', 'mocap_noise']"]
    proc = subprocess.Popen(argv, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline, workers = time.monotonic() + 120, []
    while time.monotonic() < deadline and len(workers) < 2 and proc.poll() is None:
        time.sleep(0.2)
        workers = _children(proc.pid)
    assert len(workers) >= 2, "the error budget did not start its workers"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    deadline = time.monotonic() + 10 * PARENT_POLL_S + 5
    while time.monotonic() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.1)
    survivors = [w for w in workers if _alive(w)]
    for w in survivors:  # do not leave them behind even if the test fails
        os.kill(w, signal.SIGKILL)
    assert survivors == []
