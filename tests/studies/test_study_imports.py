"""The modules of forcedist.studies import each other without a cycle (spec and variants did)."""

from __future__ import annotations

import ast
from pathlib import Path

STUDIES = Path(__file__).parents[2] / "forcedist" / "studies"


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for path in STUDIES.glob("*.py"):
        edges = graph.setdefault(path.stem, set())
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([node.module] if isinstance(node, ast.ImportFrom) and node.module
                     else [a.name for a in node.names] if isinstance(node, ast.Import) else [])
            for name in names:
                if name.startswith("forcedist.studies."):
                    edges.add(name.split(".")[2])
    return graph


def test_no_import_cycle_in_studies() -> None:
    graph = _graph()
    assert "spec" not in graph["variants"] and "variants" in graph["spec"]
    state: dict[str, int] = {}

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for other in sorted(graph.get(node, ())):
            assert state.get(other) != 1, f"import cycle: {' -> '.join([*path, other])}"
            if other not in state:
                visit(other, [*path, other])
        state[node] = 2

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])
