"""The results table: its columns and dtypes.

One tidy row per solve: the key columns, the value columns, five columns per
leg (``fx.L``, ``fy.L``, ``fz.L``, ``fn.L``, ``eps.L``), then the columns of
the spec's extra column sets (:mod:`forcedist.studies.columns`).  A study
folder holds the table twice:

- ``results/``: the append-only Parquet dataset the runner writes as chunks
  complete (``part-NNNNNN.parquet`` files listed in ``manifest.jsonl``, see
  :mod:`forcedist.studies.dataset`); rows in completion order;
- ``results.parquet`` (and ``results.csv`` for tables up to
  :data:`CSV_AUTO_ROWS` rows, or when asked): the compaction written when a
  run completes, rows sorted by the key columns.  Absent while a run is
  going on or after it was killed.

:func:`forcedist.studies.load` (:mod:`forcedist.studies.reader`) reads
whichever is current.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import pyarrow as pa
from pyarrow.fs import LocalFileSystem

if TYPE_CHECKING:
    import pandas as pd

KEY_COLUMNS: dict[str, str] = {
    "study": "str", "case": "str", "robot": "str", "terrain": "str", "seed": "int64",
    "gait": "str", "stance_id": "int64", "t": "float64", "event": "str", "event_leg": "str",
    "n_support": "int64", "method": "str", "friction": "str", "norm": "str", "solver": "str",
    "settings": "str", "repeat": "int64",
}
METRIC_COLUMNS = ("max_force", "sum_force", "max_friction_ratio", "min_normal_force",
                  "force_residual", "moment_residual")
VALUE_COLUMNS: dict[str, str] = {
    "load": "float64", "status": "str", "verified": "bool", "objective": "float64",
    "message": "str",
    # The route that answered: the variant's solver, or the one forcedist chose (solver
    # "default") or fell back to (its reliable route, extras["asked"]); "" for closed forms.
    "route": "str",
    **dict.fromkeys(METRIC_COLUMNS, "float64"),
    "build_time_s": "float64", "solve_time_s": "float64", "solver_version": "str",
    "extras": "str",
    # The timings found inside extras (e.g. the tie-break's solve time), JSON by dotted
    # path, kept out of extras so that extras is the same from run to run.
    "extras_times": "str",
}
LEG_QUANTITIES = ("fx", "fy", "fz", "fn", "eps")
#: Columns that differ between two runs of one spec (timing and versions).
VOLATILE_COLUMNS = ("build_time_s", "solve_time_s", "solver_version", "extras_times")
#: The key columns that identify a solve (``t``, ``event``... follow from ``stance_id``).
ROW_KEY = ("study", "case", "stance_id", "method", "friction", "norm", "solver", "settings",
           "repeat")
#: The order of the compacted table: by case, then stance, then variant.
SORT_KEY = tuple(KEY_COLUMNS)

RESULTS_PARQUET = "results.parquet"
RESULTS_CSV = "results.csv"
DATASET = "results"
META = "meta.json"
#: ``results.csv`` is written by default up to this many rows (``--csv`` / ``--no-csv``;
#: the paper's study, 53,700 rows, has one).
CSV_AUTO_ROWS = 60_000

_ARROW = {"str": pa.string(), "int64": pa.int64(), "float64": pa.float64(), "bool": pa.bool_()}
#: The value a column of each dtype takes in a row without it (a failed solve).
EMPTY: dict[str, Any] = {"str": "", "int64": -1, "float64": float("nan"), "bool": False}

#: Paths are file paths, never URIs (a folder may be called ``a{b}``).
LOCAL = LocalFileSystem()


def leg_columns(legs: Sequence[str]) -> dict[str, str]:
    """``fx.L``, ``fy.L``, ``fz.L``, ``fn.L``, ``eps.L`` for each leg, all float64."""
    return {f"{q}.{leg}": "float64" for leg in legs for q in LEG_QUANTITIES}


def schema(legs: Sequence[str], extra: Mapping[str, str] | None = None) -> dict[str, str]:
    """Every column and its dtype (``str``, ``int64``, ``float64``, ``bool``), in table order."""
    return {**KEY_COLUMNS, **VALUE_COLUMNS, **leg_columns(legs), **(extra or {})}


def arrow_schema(columns: Mapping[str, str]) -> pa.Schema:
    """The Parquet (Arrow) schema of a table of these columns."""
    return pa.schema([pa.field(name, _ARROW[dtype], nullable=False)
                      for name, dtype in columns.items()])


def parquet_options(schema: pa.Schema) -> dict[str, Any]:
    """How the parts and ``results.parquet`` are written: dictionary-encoded strings only.

    Floats rarely repeat, and trying a dictionary for every float column took
    half the writing time (2.0 against 0.9 us a row for the scale spec's rows).
    """
    return {"use_dictionary": [f.name for f in schema if pa.types.is_string(f.type)],
            "filesystem": LOCAL}


def comparable(frame: pd.DataFrame) -> pd.DataFrame:
    """The table without its volatile (timing and version) columns."""
    return frame.drop(columns=[c for c in VOLATILE_COLUMNS if c in frame.columns])
