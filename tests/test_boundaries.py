"""The architecture's boundary rule, read from the source: the twin (twin/, models/) never
imports the estimators, and the estimators never import the twin or MuJoCo."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _imports(path: Path) -> set[str]:
    """Every module an ``import`` / ``from … import`` in ``path`` names (relative ones resolved)."""
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    return _imports_in(path.read_text(encoding="utf-8"), package)


def _imports_in(source: str, package: str) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            out.add(module)
    return out


def _top(modules) -> set[str]:
    return {m.split(".")[0] for m in modules}


def _modules(folder: str) -> list[Path]:
    files = sorted((ROOT / folder).rglob("*.py"))
    assert files, folder
    return files


@pytest.mark.parametrize("path", _modules("twin") + _modules("models"), ids=lambda p: str(p.relative_to(ROOT)))
def test_twin_and_models_never_import_the_estimators(path):
    assert "estimators" not in _top(_imports(path)), path


@pytest.mark.parametrize("path", _modules("estimators"), ids=lambda p: str(p.relative_to(ROOT)))
def test_estimators_import_neither_the_twin_nor_mujoco(path):
    found = _top(_imports(path)) & {"twin", "mujoco", "scenarios"}
    assert not found, (path, found)


def test_the_walker_sees_every_kind_of_import():
    """The check can fail: absolute, relative and function-local imports are all found."""
    source = ("import estimators.kinematics\nfrom ..models import params\n"
              "def f():\n    from mujoco import MjData\n")
    assert _imports_in(source, "twin.sub") == {"estimators.kinematics", "twin.models", "mujoco"}
