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


def _module_name(path: Path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")


def _graph() -> dict[str, set[str]]:
    """module -> the project modules it imports (``from pkg import mod`` counts as pkg.mod)."""
    files = [p for folder in ("models", "twin", "estimators", "scenarios") for p in _modules(folder)]
    names = {_module_name(p) for p in files}
    assert "scenarios.cli.registry" in names
    graph = {}
    for path in files:
        package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
        tree = ast.parse(path.read_text(encoding="utf-8"))
        edges = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                edges.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = (package.split(".")[: len(package.split(".")) - node.level + 1] if node.level else [])
                module = ".".join(base + ([node.module] if node.module else []))
                subs = {f"{module}.{a.name}" for a in node.names} & names
                edges.update(subs)
                if len(subs) < len(node.names):  # names that are attributes of ``module`` itself
                    edges.add(module)
        graph[_module_name(path)] = {e for e in edges if e in names} - {_module_name(path)}
    return graph


def test_no_import_cycle_between_project_modules():
    """The module graph is a DAG (e.g. the CLI registry is a leaf, no cli <-> scenario circle)."""
    graph, state, stack = _graph(), {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(nxt):] + [nxt]))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node)
    assert not graph["scenarios.cli.registry"], "the command registry must import nothing"


def test_pyproject_lists_every_package_and_the_entry_point_exists():
    """An installed ``ctwin`` ships every subpackage (setuptools' explicit list) and its entry."""
    import importlib
    import tomllib

    meta = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    listed = set(meta["tool"]["setuptools"]["packages"])
    found = {_module_name(p.parent / "__init__.py") for folder in ("models", "twin", "estimators", "scenarios")
             for p in (ROOT / folder).rglob("__init__.py")}
    data = {name for name in listed - found if name in meta["tool"]["setuptools"]["package-data"]}
    assert all((ROOT / name.replace(".", "/")).is_dir() for name in data)  # data-only folders (no code)
    assert listed - data == found
    module, func = meta["project"]["scripts"]["ctwin"].split(":")
    assert callable(getattr(importlib.import_module(module), func))
