"""The route table that ``forcedist solvers`` prints: classes, installed, version."""

from __future__ import annotations

import importlib.metadata
import math
from typing import Any

from forcedist.solvers.routes import (
    DEFAULTS,
    FALLBACK,
    PROBLEM_CLASSES,
    RELIABLE,
    get_route,
    route_names,
)


def default_for(name: str) -> list[str]:
    """Where route ``name`` is the default: ``"LP (up to 16 contacts)"``, ``"SOCP"``..."""
    out = []
    for cls in PROBLEM_CLASSES:
        lower: float = 0
        for bound, route in DEFAULTS[cls]:
            stand_in, up_to = FALLBACK.get(route, (None, math.inf))
            stands_in = stand_in == name
            if route == name or stands_in:
                shown = min(bound, up_to) if stands_in else bound
                if math.isinf(shown):
                    where = f"beyond {lower:g} contacts" if lower else ""
                else:
                    where = (f"{lower + 1:g}-{shown:g} contacts" if lower else
                             f"up to {shown:g} contacts")
                if stands_in:
                    where = (f"{where}, " if where else "") + f"where {route} is not installed"
                out.append(f"{cls} ({where})" if where else cls)
            lower = bound
        if RELIABLE[cls] == name and not math.isinf(lower):
            out.append(f"{cls} (beyond {lower:g} contacts)" if lower else cls)
    return out


def _via(name: str) -> str:
    """The interface a route goes through, with its version (``cvxpy 1.9.3``)."""
    if name.startswith("native:"):
        return "native"
    package = name.split(":")[0] if ":" in name else "cvxpy"
    try:
        return f"{package} {importlib.metadata.version(package)}"
    except importlib.metadata.PackageNotFoundError:
        return package


def route_rows() -> list[dict[str, Any]]:
    """One row per route, sorted by name: its classes, reliability, installation and version."""
    rows = []
    for name in route_names():
        route = get_route(name)
        installed = route.installed
        rows.append({
            "route": name,
            "classes": [c for c in PROBLEM_CLASSES if c in route.classes],
            "reliable": [c for c in PROBLEM_CLASSES if c in route.reliable],
            "default_for": default_for(name),
            "installed": installed,
            "package": route.package,
            "version": route.version if installed else None,
            "via": _via(name),
            "install": None if installed else route.install,
        })
    return rows


def format_routes(rows: list[dict[str, Any]] | None = None) -> str:
    """The rows of :func:`route_rows` as an aligned text table."""
    rows = route_rows() if rows is None else rows
    width = max(len("route"), *(len(r["route"]) for r in rows))
    lines = [f"{'route':<{width}}  {'classes':<12}  {'installed':<9}  {'version':<10}  "
             f"{'via':<16}  notes"]
    for r in rows:
        notes = []
        if r["default_for"]:
            notes.append("default for " + ", ".join(r["default_for"]))
        if r["reliable"]:
            notes.append("infeasible trusted for " + ", ".join(r["reliable"]))
        if r["install"]:
            notes.append(r["install"])
        lines.append(
            f"{r['route']:<{width}}  {' '.join(r['classes']):<12}  "
            f"{'yes' if r['installed'] else 'no':<9}  {r['version'] or '-':<10}  "
            f"{r['via']:<16}  "
            f"{'; '.join(notes)}".rstrip()
        )
    return "\n".join(lines)
