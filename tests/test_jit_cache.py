"""The stale-numba-cache guard (models/jit_cache.py) on a throw-away project with fake cache files."""

import os
from pathlib import Path

import pytest

from models import jit_cache

KERNEL = "import numba\nfrom .helper import SCALE\nfrom . import other_kernel\n\n@numba.njit(cache=True)\ndef f(x):\n    return SCALE * x\n"
HELPER = "from shared.constants import BASE\n\nSCALE = 2.0 * BASE\n"


@pytest.fixture
def project(tmp_path, monkeypatch):
    """root/pkg: a numba module, a helper it imports, an unrelated module; root/shared: a constant."""
    pkg, shared = tmp_path / "pkg", tmp_path / "shared"
    pkg.mkdir()
    shared.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "kernel.py").write_text(KERNEL)
    (pkg / "other_kernel.py").write_text("from numba import njit\n")
    (pkg / "helper.py").write_text(HELPER)
    (pkg / "unrelated.py").write_text("import json\nimport kernel_free_thing\n")
    (shared / "__init__.py").write_text("")
    (shared / "constants.py").write_text("BASE = 1.0\n")
    (shared / "unused.py").write_text("X = 1\n")
    from numba.core import config
    monkeypatch.setattr(config, "CACHE_DIR", "")
    return pkg


def _fake_cache(directory: Path) -> list[Path]:
    directory.mkdir(parents=True, exist_ok=True)
    files = [directory / "kernel.f-5.py311.nbi", directory / "kernel.f-5.py311.1.nbc", directory / "kernel.cpython-311.pyc"]
    for f in files:
        f.write_bytes(b"x")
    return files


def test_kernel_sources_follow_imports_across_files_and_packages(project):
    names = {p.relative_to(project.parent).as_posix() for p in jit_cache.kernel_sources(project)}
    assert names == {"pkg/kernel.py", "pkg/other_kernel.py", "pkg/helper.py", "shared/constants.py"}


def test_a_changed_callee_clears_the_package_cache_and_nothing_else(project):
    nbi, nbc, pyc = _fake_cache(project / "__pycache__")
    assert set(jit_cache.clear_stale_cache(project / "__init__.py")) == {nbi, nbc}   # no stamp yet: stale
    assert pyc.exists() and (project / "__pycache__" / jit_cache.STAMP_NAME).exists()
    nbi, nbc, pyc = _fake_cache(project / "__pycache__")
    assert jit_cache.clear_stale_cache(project / "__init__.py") == []                  # unchanged: kept
    (project / "unrelated.py").write_text("import json  # edited\n")
    (project.parent / "shared" / "unused.py").write_text("X = 2\n")
    assert jit_cache.clear_stale_cache(project / "__init__.py") == []                  # not a kernel source
    (project.parent / "shared" / "constants.py").write_text("BASE = 3.0\n")              # a callee's constant
    assert set(jit_cache.clear_stale_cache(project / "__init__.py")) == {nbi, nbc}
    assert pyc.exists() and not nbi.exists() and not nbc.exists()
    _fake_cache(project / "__pycache__")
    (project / "other_kernel.py").write_text("from numba import njit  # edited\n")
    assert len(jit_cache.clear_stale_cache(project / "__init__.py")) == 2


def test_numba_cache_dir_is_guarded_too(project, tmp_path, monkeypatch):
    from numba.core import config
    from numba.core.caching import _CacheLocator

    cache = tmp_path / "numba-cache"
    monkeypatch.setattr(config, "CACHE_DIR", str(cache))
    subpath = _CacheLocator.get_suitable_cache_subpath(str(project / "kernel.py"))
    assert jit_cache.numba_subpath(project) == subpath                                   # numba's own layout
    nbi, nbc, _ = _fake_cache(cache / subpath)
    jit_cache.clear_stale_cache(project / "__init__.py")
    assert not nbi.exists() and not nbc.exists()
    assert (cache / subpath / jit_cache.STAMP_NAME).read_text().strip() == jit_cache.sources_digest(project)


def test_a_fresh_cache_dir_is_stamped_before_numba_writes_to_it(project, tmp_path, monkeypatch):
    """A cache numba starts after the check must survive the next check (warm start stays warm)."""
    from numba.core import config

    cache = tmp_path / "fresh-cache"
    monkeypatch.setattr(config, "CACHE_DIR", str(cache))
    assert jit_cache.clear_stale_cache(project / "__init__.py") == []
    nbi, nbc, _ = _fake_cache(cache / jit_cache.numba_subpath(project))                # numba compiles
    assert jit_cache.clear_stale_cache(project / "__init__.py") == []
    assert nbi.exists() and nbc.exists()


def test_the_real_packages_are_guarded():
    root = Path(__file__).resolve().parents[1]
    est = {p.relative_to(root).as_posix() for p in jit_cache.kernel_sources(root / "estimators")}
    assert {"estimators/_kernels.py", "estimators/_observer_kernels.py", "estimators/kinematics.py"} <= est
    assert "estimators/observers.py" not in est
    twin = {p.relative_to(root).as_posix() for p in jit_cache.kernel_sources(root / "twin")}
    assert {"twin/step_kernel.py", "twin/cable_kernel.py", "twin/niti.py"} <= twin
    for package in ("estimators", "estimators/shape", "twin"):
        assert "clear_stale_cache(__file__)" in (root / package / "__init__.py").read_text()


@pytest.mark.parametrize("guarded", [False, True])
def test_real_numba_cache_after_a_callee_edit(tmp_path, guarded):
    """numba alone serves the stale callee from its cache (the failure the guard exists for); with
    the guard in the package's __init__ the edited callee is compiled afresh."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    pkg = tmp_path / "jitpkg"
    pkg.mkdir()
    guard = "from models.jit_cache import clear_stale_cache\nclear_stale_cache(__file__)\n" if guarded else ""
    (pkg / "__init__.py").write_text(guard)
    (pkg / "outer.py").write_text("from numba import njit\nfrom .inner import g\n\n"
                                  "@njit(cache=True)\ndef f(x):\n    return g(x) + 1.0\n")
    inner = "from numba import njit\n\n@njit(cache=True)\ndef g(x):\n    return {} * x\n"
    (pkg / "inner.py").write_text(inner.format(2.0))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(root)])}
    env.pop("NUMBA_CACHE_DIR", None)
    run = [sys.executable, "-c", "from jitpkg.outer import f; print(f(1.0))"]
    assert subprocess.run(run, env=env, capture_output=True, text=True, check=True).stdout.strip() == "3.0"
    (pkg / "inner.py").write_text(inner.format(5.0))
    again = subprocess.run(run, env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert again == ("6.0" if guarded else "3.0")
