"""No file of the project carries a leftover merge-conflict marker (docs included: no other
test reads them)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MARKER = re.compile(r"^(<{7}|>{7}) |^={7}$", re.M)
SUFFIXES = {".py", ".md", ".toml", ".txt", ".cfg", ".yml", ".yaml"}
PACKAGES = ("models", "twin", "estimators", "scenarios", "tests", "docs", "examples", ".ci")


def _project_files():
    """The top-level files and the project's own folders (never an environment's site-packages)."""
    yield from (p for p in ROOT.iterdir() if p.is_file())
    for folder in PACKAGES:
        yield from (p for p in (ROOT / folder).rglob("*") if "__pycache__" not in p.parts)


def test_no_conflict_markers():
    hits = []
    for path in _project_files():
        if path.suffix in SUFFIXES and path.is_file():
            text = path.read_text(encoding="utf-8", errors="replace")
            hits += [f"{path.relative_to(ROOT)}:{text.count(chr(10), 0, m.start()) + 1}" for m in MARKER.finditer(text)]
    assert not hits, hits
