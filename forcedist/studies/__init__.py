"""Studies: sweep cases x formulations x solvers into one tidy, resumable results table.

>>> from forcedist.studies import load, run_study
>>> run = run_study("kumar-waldron-1990", workers=2)      # doctest: +SKIP
>>> table = load(run.out, columns=["method", "solver", "status"])   # doctest: +SKIP
>>> table.groupby(["method", "solver"]).status.value_counts()   # doctest: +SKIP
"""

from forcedist.studies.columns import ColumnSet, register_columns
from forcedist.studies.reader import load
from forcedist.studies.results import ROW_KEY, schema
from forcedist.studies.runner import StudyRun, run_study
from forcedist.studies.spec import SpecError, StudySpec, find_spec, load_spec, spec_names
from forcedist.studies.summary import SUMMARY_COLUMNS, summary_table

__all__ = [
    "ROW_KEY",
    "SUMMARY_COLUMNS",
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
    "summary_table",
]
