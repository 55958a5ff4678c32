"""``ctwin sweep --executor ray`` on a local Ray the sweep starts with 2 CPUs
(``ray.init(num_cpus=2, include_dashboard=False)``): same records as the serial run,
failures isolated, single-threaded workers. Skipped when ray is not installed."""

from __future__ import annotations

import pytest

ray = pytest.importorskip("ray")

from scenarios.sweeps.sweep import run_sweep  # noqa: E402
from scenarios.sweeps.sweep_points import plan_sweep  # noqa: E402


def test_ray_sweep_equals_serial(tmp_path):
    log = tmp_path / "log"
    log.mkdir()
    module, points = plan_sweep("test_sweep", params=["a=1,2,3", "seed=0,1"],
                                overrides={"fail_at": 3.0, "log_dir": str(log)})
    assert not ray.is_initialized()
    on_ray = run_sweep(module, points, tmp_path / "ray", executor="ray", workers=2)
    assert not ray.is_initialized()  # the sweep shut down the Ray it started
    serial = run_sweep(module, points, tmp_path / "serial", executor="serial")
    assert len(list(log.glob("*.run"))) == 12
    assert on_ray.n_failed == serial.n_failed == 2
    for r, s in zip(on_ray.records, serial.records):
        assert (r["id"], r["status"], r["params"]) == (s["id"], s["status"], s["params"])
        if r["status"] == "ok":
            assert r["metrics"].pop("ray_cpus") == 2.0 and r["metrics"].pop("threads") == "1"
            s["metrics"].pop("threads")
            assert r["metrics"] == s["metrics"]  # bit-identical
        else:
            assert r["error"]["message"] == s["error"]["message"] == "fake failure at a=3.0"
