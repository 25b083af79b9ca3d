"""Run metadata (versions, CPU, date, spec hash, legs): the ``meta.json`` sidecar.

Kept out of the results table so that two runs of one spec diff cleanly.  A
resumed or extended study keeps the record of every run: ``runs`` lists them
(date, machine, versions, mode and counts), oldest first; the top-level
``date``, ``machine``, ``versions`` and ``run`` are the latest run's.
"""

from __future__ import annotations

import datetime as dt
import os
import platform
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

from forcedist.studies.cases import CaseSource
from forcedist.studies.spec import StudySpec

_PACKAGES = ("forcedist", "numpy", "scipy", "cvxpy", "clarabel", "highspy", "qpsolvers", "piqp",
             "proxsuite", "daqp", "quadprog", "osqp", "ecos", "scs", "pandas", "pyarrow", "pin",
             "dask", "distributed")


def cpu_model() -> str:
    """The CPU's model name (from ``/proc/cpuinfo`` where there is one)."""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        for line in cpuinfo.read_text(encoding="utf-8", errors="replace").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def versions() -> dict[str, str]:
    """Python and the installed versions of forcedist's dependencies."""
    out = {"python": sys.version.split()[0]}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = ""
    return out


def run_meta(spec: StudySpec, cases: list[CaseSource], mode: dict[str, Any],
             counts: dict[str, int], wall_time_s: float,
             previous: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``meta.json`` content after a run (``previous``: the file's content before it)."""
    legs: dict[str, list[str]] = {}
    for case in cases:
        legs.setdefault(case.robot or case.name, list(case.legs))
    record = {
        "date": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        "machine": {"cpu": cpu_model(), "cpu_count": os.cpu_count(),
                    "platform": platform.platform()},
        "versions": versions(),
        "run": {**mode, **counts, "wall_time_s": round(wall_time_s, 3)},
    }
    return {
        "spec": {"name": spec.name, "description": spec.description,
                 "source": str(spec.source) if spec.source else None, "sha256": spec.digest},
        **record,
        "legs": legs,
        "cases": {c.name: c.n for c in cases},
        "runs": [*earlier_runs(previous or {}), record],
    }


def earlier_runs(previous: dict[str, Any]) -> list[dict[str, Any]]:
    """The runs a ``meta.json`` records (one, for a file written before ``runs`` existed)."""
    runs = previous.get("runs")
    if isinstance(runs, list):
        return [r for r in runs if isinstance(r, dict)]
    if "run" in previous:
        return [{k: previous[k] for k in ("date", "machine", "versions", "run")
                 if k in previous}]
    return []


def read_meta(out: str | Path) -> dict[str, Any]:
    """A study folder's ``meta.json`` (``{}`` when there is none or it is unreadable)."""
    import json

    try:
        meta = json.loads((Path(out) / "meta.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return meta if isinstance(meta, dict) else {}


def write_meta(out: Path, meta: dict[str, Any]) -> None:
    """Write ``meta.json`` atomically (temporary file, then rename)."""
    import json

    tmp = Path(out) / ".meta.json.tmp"
    tmp.write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    os.replace(tmp, Path(out) / "meta.json")
