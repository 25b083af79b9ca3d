"""Studies: sweep cases x formulations x solvers into one tidy, resumable results table.

>>> from forcedist.studies import load, run_study
>>> run = run_study("kumar-waldron-1990", workers=2)      # doctest: +SKIP
>>> table = load(run.out, columns=["method", "solver", "status"])   # doctest: +SKIP
>>> table.groupby(["method", "solver"]).status.value_counts()   # doctest: +SKIP

The names below are imported when first used: a worker process imports
``forcedist.studies.tasks`` without pandas or the runner.  The report that draws a
study is :mod:`forcedist.reports`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from forcedist.studies.columns import ColumnSet, register_columns
    from forcedist.studies.reader import load
    from forcedist.studies.results import ROW_KEY, schema
    from forcedist.studies.runner import StudyRun, run_study
    from forcedist.studies.spec import SpecError, StudySpec, find_spec, load_spec, spec_names

_WHERE = {
    "ColumnSet": "columns", "register_columns": "columns", "load": "reader",
    "ROW_KEY": "results", "schema": "results", "StudyRun": "runner", "run_study": "runner",
    "SpecError": "spec", "StudySpec": "spec", "find_spec": "spec", "load_spec": "spec",
    "spec_names": "spec",
}

__all__ = [
    "ROW_KEY",
    "ColumnSet",
    "SpecError",
    "StudyRun",
    "StudySpec",
    "find_spec",
    "load",
    "load_spec",
    "register_columns",
    "run_study",
    "schema",
    "spec_names",
]


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(f"forcedist.studies.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'forcedist.studies' has no attribute {name!r}")
