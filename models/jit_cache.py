"""Stale numba caches across files: clear a package's compiled-kernel cache when any of its sources changed.

numba's on-disk cache (``cache=True``) keys each compiled function on the content of its
own source file only. A kernel that calls a kernel in another file, or bakes in a constant
imported from another module, keeps loading its old machine code after that other file
changed. :func:`clear_stale_cache`, called first thing in a compiled package's
``__init__``, closes the gap:

* the package's *kernel sources* are its modules that import numba plus, transitively,
  every project module they import (``from .kinematics import _S1_COEF`` counts);
* their contents are hashed (SHA-256 over relative path and bytes, in path order) and
  compared with the stamp ``ctwin-kernel-sources.sha256`` kept in each numba cache
  directory of the package (the in-tree ``__pycache__``, ``$NUMBA_CACHE_DIR/<subpath>``
  and numba's user-wide cache, the three places numba writes to);
* on a mismatch (or no stamp yet) the directory's ``*.nbi`` / ``*.nbc`` files are deleted
  and the new stamp written, so numba recompiles on first use and caches afresh.

Infrastructure, not physics: no numba import at module load (the estimators' and the
twin's ``__init__`` call it; importing :mod:`models` stays cheap).
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

__all__ = ["STAMP_NAME", "kernel_sources", "sources_digest", "numba_subpath", "cache_dirs", "clear_stale_cache"]

STAMP_NAME = "ctwin-kernel-sources.sha256"
_NUMBA_IMPORT = re.compile(r"^\s*(?:import\s+numba\b|from\s+numba\b)", re.M)
_IMPORT = re.compile(r"^\s*import\s+([\w.]+(?:\s+as\s+\w+)?(?:\s*,\s*[\w.]+(?:\s+as\s+\w+)?)*)", re.M)
_FROM = re.compile(r"^\s*from\s+(\.*)([\w.]*)\s+import\s+(\([^)]*\)|[^\n#]*)", re.M)


def _project_root(package_dir: Path) -> Path:
    root = package_dir
    while (root.parent / "__init__.py").exists():
        root = root.parent
    return root.parent


def _module_file(root: Path, dotted: str) -> Path | None:
    base = os.path.join(root, *dotted.split("."))
    for path in (base + ".py", os.path.join(base, "__init__.py")):
        if os.path.isfile(path):
            return Path(path)
    return None


def _imported_files(path: Path, root: Path, project: set[str]) -> set[Path]:
    """The project files an ``import`` / ``from … import`` in ``path`` names (relative ones
    resolved; ``from pkg import mod`` names pkg/mod.py, not pkg/__init__.py); project: the
    top-level names under root."""
    text = path.read_text(encoding="utf-8")
    package = list(path.relative_to(root).parent.parts)  # the package a relative import starts from
    found = set()

    def add(dotted: str) -> Path | None:
        file = _module_file(root, dotted) if dotted.split(".")[0] in project else None
        if file is not None:
            found.add(file)
        return file

    for match in _IMPORT.finditer(text):
        for item in match.group(1).split(","):
            add(item.split()[0])
    for dots, module, imported in _FROM.findall(text):
        base = ".".join((package[:len(package) - len(dots) + 1] if dots else []) + ([module] if module else []))
        items = [i.split()[0] for i in imported.strip("()").replace("\n", " ").split(",") if i.strip()]
        submodules = [add(f"{base}.{i}") for i in items]
        if not all(submodules):  # a name defined in base itself
            add(base)
    return found


def kernel_sources(package_dir: str | Path) -> list[Path]:
    """The package's numba modules and every project module they import, transitively; sorted."""
    package_dir = Path(package_dir).resolve()
    root = _project_root(package_dir)
    project = {p.stem for p in root.iterdir() if p.suffix == ".py" or (p / "__init__.py").is_file()}
    todo = []
    for path in sorted(package_dir.glob("*.py")):
        text = path.read_text(encoding="utf-8")
        if "numba" in text and _NUMBA_IMPORT.search(text):
            todo.append(path)
    seen: set[Path] = set()
    while todo:
        path = todo.pop()
        if path not in seen:
            seen.add(path)
            todo.extend(_imported_files(path, root, project) - seen)
    return sorted(seen)


def sources_digest(package_dir: str | Path) -> str:
    """SHA-256 (hex) of the kernel sources' relative paths and contents."""
    package_dir = Path(package_dir).resolve()
    root = _project_root(package_dir)
    digest = hashlib.sha256()
    for path in kernel_sources(package_dir):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


def numba_subpath(package_dir: str | Path) -> str:
    """numba's cache subdirectory for the sources in ``package_dir`` under NUMBA_CACHE_DIR or the
    user-wide cache: ``<dirname>_<sha1 of the absolute directory>`` (numba.core.caching)."""
    directory = os.path.abspath(package_dir)
    return "_".join([os.path.split(directory)[-1], hashlib.sha1(directory.encode()).hexdigest()])


def cache_dirs(package_dir: str | Path, *, create: bool = False) -> list[Path]:
    """The existing directories numba may keep this package's compiled kernels in; ``create``:
    make the one numba writes to first (``$NUMBA_CACHE_DIR/<subpath>`` if set, else the in-tree
    ``__pycache__``), so a cache started after the check carries the current stamp."""
    package_dir = Path(package_dir).resolve()
    from numba.core import config  # the package importing this helper compiles with numba anyway
    from numba.misc.appdirs import AppDirs

    in_tree = package_dir / "__pycache__"
    user_dir = Path(config.CACHE_DIR) / numba_subpath(package_dir) if config.CACHE_DIR else None
    user_wide = Path(AppDirs(appname="numba", appauthor=False).user_cache_dir) / numba_subpath(package_dir)
    if create:
        try:
            (user_dir or in_tree).mkdir(parents=True, exist_ok=True)
        except OSError:
            pass  # not writable: numba falls back to another place, checked below if it exists
    return [d for d in (in_tree, user_dir, user_wide) if d is not None and d.is_dir()]


def clear_stale_cache(package_file: str | Path) -> list[Path]:
    """Delete the numba cache files of the package that ``package_file`` (its ``__init__.py``)
    belongs to wherever the stamp differs from the current kernel sources; → deleted files."""
    package_dir = Path(package_file).resolve().parent
    digest = None
    deleted = []
    for directory in cache_dirs(package_dir, create=True):
        stamp = directory / STAMP_NAME
        digest = digest or sources_digest(package_dir)
        try:
            if stamp.read_text(encoding="ascii").strip() == digest:
                continue
        except OSError:
            pass  # no stamp yet: whatever is cached predates it
        for path in sorted(directory.iterdir()):
            if path.suffix in (".nbi", ".nbc"):
                try:
                    path.unlink()
                    deleted.append(path)
                except FileNotFoundError:
                    pass  # a parallel process cleared it first
        try:
            tmp = directory / f"{STAMP_NAME}.{os.getpid()}"
            tmp.write_text(digest + "\n", encoding="ascii")
            os.replace(tmp, stamp)
        except OSError:
            pass  # read-only cache directory: numba will not write there either
    return deleted
