"""Sinks, paths and work bounds are checked before any simulation starts."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from models import load_robot
from models.mjcf_layout import MAX_ELEMENTS, ChainLayout
from models.params import MAX_DISCS
from scenarios.io.sinks import check_connect_url, check_out_dir, check_rrd_path
from scenarios.sweeps.sweep_points import MAX_POINTS, MAX_SEEDS, parse_param, plan_sweep, resolve_scenario

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
P7 = load_robot("paper-7disc")


def _ctwin(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "scenarios.cli", *args], capture_output=True, text=True,
                          env=ENV, cwd=cwd or ROOT, timeout=120)


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("value", ["", "   "])
def test_empty_paths_rejected(value):
    for check, flag in ((check_out_dir, "--out"), (check_rrd_path, "--rrd")):
        with pytest.raises(ValueError, match=f"{flag} .*non-empty"):
            check(value)


def test_rrd_directory_missing_parent_and_unwritable(tmp_path):
    with pytest.raises(ValueError, match="is a directory"):
        check_rrd_path(tmp_path)
    with pytest.raises(ValueError, match="does not exist"):
        check_rrd_path(tmp_path / "nope" / "x.rrd")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user who may write anywhere")
        with pytest.raises(ValueError, match="not writable"):
            check_rrd_path(locked / "x.rrd")
        with pytest.raises(ValueError, match="cannot create|not a writable"):
            check_out_dir(locked / "sub")
    finally:
        locked.chmod(0o700)
    assert check_rrd_path(tmp_path / "x.rrd") == tmp_path / "x.rrd"


def test_out_must_be_a_directory(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ValueError, match="--out"):
        check_out_dir(f)


@pytest.mark.parametrize("url, match", [
    ("", "give a URL"), ("http://127.0.0.1:9876/proxy", "scheme"), ("rerun+http://127.0.0.1/proxy", "HOST:PORT"),
    ("rerun+http://127.0.0.1:99999/proxy", "HOST:PORT"), ("127.0.0.1:9876", "scheme"),
])
def test_connect_url_syntax(url, match):
    with pytest.raises(ValueError, match=match):
        check_connect_url(url, probe=False)


def test_connect_to_closed_port_fails_fast():
    url = f"rerun+http://127.0.0.1:{_closed_port()}/proxy"
    with pytest.raises(ConnectionError, match="no rerun viewer answers"):
        check_connect_url(url)


@pytest.mark.parametrize("args, code, needle", [
    (["--out", ""], 2, "--out ''"),
    (["--rrd", ""], 2, "--rrd ''"),
    (["--rrd", "."], 2, "is a directory"),
    (["--connect", "http://x:1"], 2, "scheme"),
    (["--connect", "CLOSED"], 6, "no rerun viewer"),
])
def test_cli_rejects_bad_sinks_before_running(args, code, needle):
    args = [f"rerun+http://127.0.0.1:{_closed_port()}/proxy" if a == "CLOSED" else a for a in args]
    p = _ctwin("x-push", "--quiet", *args)
    assert p.returncode == code, p.stderr
    assert needle in p.stderr and "Traceback" not in p.stderr
    assert p.stdout == ""  # nothing ran: no table


@pytest.mark.parametrize("name", [None, 5, "", "../x", "a/b", ".hidden", "x" * 65, "a b"])
def test_robot_name_must_be_path_safe(name):
    with pytest.raises(ValueError, match="name = "):
        P7.replace(name=name)


def test_robot_name_from_toml_rejected(tmp_path):
    text = (ROOT / "models" / "presets" / "paper-7disc.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('name = "paper-7disc"', 'name = "../escape"'))
    with pytest.raises(ValueError, match="name = '../escape'"):
        load_robot(bad)


def test_disc_and_element_limits():
    with pytest.raises(ValueError, match="n_discs"):
        P7.replace(n_discs=MAX_DISCS + 1)
    thin = P7.replace(n_discs=MAX_ELEMENTS + 2, disc_thickness=1e-5)  # fine for the analytic model
    with pytest.raises(ValueError, match=f"at most {MAX_ELEMENTS}"):
        ChainLayout(thin, 1)
    with pytest.raises(ValueError, match=f"at most {MAX_ELEMENTS}"):
        ChainLayout(P7, 64)
    assert ChainLayout(P7.replace(n_discs=MAX_ELEMENTS + 1, disc_thickness=1e-5), 1).n_elements == MAX_ELEMENTS


@pytest.mark.parametrize("kw, match", [
    (dict(seeds=MAX_SEEDS + 1), "--seeds"),
    (dict(params=["kp=1:2"], random=MAX_POINTS + 1), "--random"),
    (dict(params=["kp=" + ",".join(str(i + 1) for i in range(101))], seeds=MAX_SEEDS), "at most"),
])
def test_sweep_size_limits(kw, match):
    with pytest.raises(ValueError, match=match):
        plan_sweep("x-push", **kw)


@pytest.mark.parametrize("text", ["kp=1:inf", "kp=-inf:1", "kp=nan:1", "kp=1:1e300"])
def test_sweep_bounds_must_be_finite(text):
    with pytest.raises(ValueError, match="finite"):
        parse_param(text)


def test_sweep_never_imports_an_unregistered_module(tmp_path):
    marker = tmp_path / "imported"
    (tmp_path / "evil_scenario.py").write_text(f"open({str(marker)!r}, 'w').close()\nCONFIG = None\n")
    env = {**ENV, "PYTHONPATH": f"{ROOT}{os.pathsep}{tmp_path}"}
    p = subprocess.run([sys.executable, "-m", "scenarios.cli", "sweep", "evil_scenario", "--out",
                        str(tmp_path / "o")], capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 2 and "neither a ctwin command" in p.stderr
    assert not marker.exists()
    with pytest.raises(ValueError, match="lacks"):
        resolve_scenario("os.path")  # loaded, but not a scenario: still checked
