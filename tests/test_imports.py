"""The import graph of graspflow/ and stages/, read from the code (every import, at the top or inside a function):
no module imports another that imports it back, directly or in a loop."""

from __future__ import annotations

import ast
import graphlib
from pathlib import Path

from tests.conftest import REPO

PACKAGES = ("graspflow", "stages")


def _module_name(path: Path) -> str:
    parts = path.relative_to(REPO).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, module: str, known: set[str]) -> set[str]:
    """The project modules ``path`` imports (``from a.b import c`` is a.b.c when that is a module, else a.b)."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            names = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names]
        else:
            continue
        for name in names:
            while name and name not in known:
                name = name.rpartition(".")[0]
            if name and name != module:
                found.add(name)
    return found


def import_graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for package in PACKAGES for p in (REPO / package).rglob("*.py")}
    known = set(files)
    # a package's __init__ is imported with each of its modules; it does not make its modules import each other
    return {
        module: {m for m in _imports(path, module, known) if not module.startswith(m + ".")}
        for module, path in files.items()
    }


def test_no_module_of_graspflow_or_stages_imports_itself_back():
    graph = import_graph()
    assert len(graph) > 100
    try:
        graphlib.TopologicalSorter(graph).prepare()
    except graphlib.CycleError as error:
        raise AssertionError(f"import circle: {' -> '.join(error.args[1])}") from None


def test_the_library_does_not_import_the_stages_and_only_the_lab_stage_imports_the_lab():
    graph = import_graph()
    assert not [
        m for m, deps in graph.items() if m.startswith("graspflow") and any(d.startswith("stages") for d in deps)
    ]
    importers = {m for m, deps in graph.items() if any(d.startswith("graspflow.lab") for d in deps)}
    assert {m for m in importers if not m.startswith(("graspflow.lab", "stages.lab", "stages.registry"))} == set()
