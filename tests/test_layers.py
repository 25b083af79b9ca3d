"""Imports go down the layers (DEVELOPERS.md): never back up.

errors, records and the compiled kernel (forcedist._kernel, under its shim
forcedist.kernel), then model and solvers, then formulations, then robots, regions and solve, then
studies, then reports (which draw a study), then bench and cli.  Checked on every
module's import statements, including those inside functions.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).parents[1] / "forcedist"
#: The package root re-exports layers 0-3 (forcedist.solve, Stance...): the layers above
#: may import it, those it re-exports may not.
LAYER = {"_kernel": -1, "errors": 0, "kernel": 0, "records": 0,
         "data": 0.5, "model": 1, "solvers": 1,
         "formulations": 2, "robots": 3,
         "solve": 3, "regions": 3, "__init__": 3.5, "arguments": 3.75, "studies": 4,
         "reports": 4.5, "bench": 5, "cli": 5,
         "__main__": 6}


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _imports(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return {m for m in found if m == "forcedist" or m.startswith("forcedist.")}


#: Within the top layer the command sees the benchmark.
SIDEWAYS = {("cli", "bench")}

MODULES = sorted(p for p in PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_go_down_the_layers(path: Path) -> None:
    rel = path.relative_to(PACKAGE)
    own = "__init__" if rel == Path("__init__.py") else rel.parts[0].removesuffix(".py")
    for module in _imports(path):
        other = _part(module)
        if other == own or (own, other) in SIDEWAYS:
            continue
        assert LAYER[other] < LAYER[own], (
            f"{rel} ({own}, layer {LAYER[own]}) imports {module} ({other}, layer {LAYER[other]})"
        )
