"""Reports: what draws a study's results table (``index.html``, ``summary.md``).

>>> from forcedist.reports import render
>>> render("reports/kumar-waldron-1990")          # doctest: +SKIP

:mod:`forcedist.studies` runs studies and writes their tables; this package reads
them (through :func:`forcedist.studies.load`, column-pruned) and draws them: the
overview, the paper's Fig. 4, every variant, Table 2, the paper's claims, solver
agreement and support regions (``docs/report.md``).  The names below are
imported when first used (matplotlib is not imported until a figure is drawn).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from forcedist.reports.report import build, render
    from forcedist.reports.summary import SUMMARY_COLUMNS, summary_table

_WHERE = {"build": "report", "render": "report", "SUMMARY_COLUMNS": "summary",
          "summary_table": "summary"}

__all__ = ["SUMMARY_COLUMNS", "build", "render", "summary_table"]


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(f"forcedist.reports.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'forcedist.reports' has no attribute {name!r}")
