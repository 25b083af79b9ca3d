"""Reading a study's results table: :func:`load`, the one way in (the report uses it too).

::

    from forcedist.studies import load
    table = load("reports/scale", columns=["method", "status", "solve_time_s"])
    lazy = load("reports/scale", lazy="arrow")    # a pyarrow.dataset.Dataset
    frame = load("reports/scale", lazy="dask")    # a dask DataFrame
    rows = load("reports/scale", filters=[("method", "==", "equilibrating")])

A study folder's current table is ``results.parquet`` when the last run
completed (rows sorted by the key columns), else the committed parts of its
``results/`` dataset (rows in completion order: a running or killed study
can be read too).  Column pruning and filters are pushed down to the Parquet
reader.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from forcedist.errors import InputError
from forcedist.studies.dataset import committed_parts
from forcedist.studies.meta import read_meta
from forcedist.studies.results import DATASET, LOCAL, RESULTS_CSV, RESULTS_PARQUET, schema

__all__ = ["load", "read_csv", "read_meta", "sources"]

Lazy = Literal["arrow", "dask"]


def sources(path: str | Path) -> list[Path]:
    """The Parquet files that hold a study's current table (what :func:`load` reads).

    ``path`` is a study folder, its ``results/`` dataset folder or one Parquet
    file.  A folder's ``results.parquet`` when there is one (the run completed),
    else the committed parts of its dataset, in the order they were written.

    Raises
    ------
    InputError
        When there is no table there.
    """
    path = Path(path)
    if path.is_file():
        return [path]
    if (path / RESULTS_PARQUET).is_file():
        return [path / RESULTS_PARQUET]
    for folder in (path / DATASET, path):
        parts = committed_parts(folder)
        if parts is not None:
            return parts
    raise InputError(f"{path}: no results.parquet and no results dataset (run forcedist study)")


def load(path: str | Path, columns: Sequence[str] | None = None, *,
         filters: Any = None, lazy: Lazy | None = None) -> Any:
    """Read a study's results table.

    Parameters
    ----------
    path
        A study folder (``reports/NAME``), its ``results/`` folder, or a Parquet file.
        A folder without Parquet but with ``results.csv`` is read from the CSV.
    columns
        Only these columns (in this order); all when ``None``.  Reading fewer
        columns reads less of the files: the report reads no ``extras``.
    filters
        Rows to keep: a pyarrow expression (``pyarrow.dataset.field("case") ==
        "asv/rough-0/wave"``) or a list of ``(column, op, value)`` tuples as in
        :func:`pyarrow.parquet.read_table` (``lazy="dask"``: the list form only;
        ``lazy="arrow"``: on the selected columns only).
    lazy
        ``None``: a pandas DataFrame with the declared dtypes (``str``, ``int64``,
        ``float64``, ``bool``); ``"arrow"``: a lazy :class:`pyarrow.dataset.Dataset`
        (read with ``.to_table()``, ``.to_batches()``); ``"dask"``: a lazy
        ``dask.dataframe.DataFrame``.

    Raises
    ------
    InputError
        No table at ``path``, an unknown column, or an unknown ``lazy``.
    """
    if lazy not in (None, "arrow", "dask"):
        raise InputError(f"lazy must be None, 'arrow' or 'dask', got {lazy!r}")
    try:
        files = sources(path)
    except InputError:
        csv = Path(path) / RESULTS_CSV
        if lazy is None and csv.is_file():
            return _read_csv(csv, columns)
        raise
    try:
        dataset = ds.dataset([str(f) for f in files], format="parquet", filesystem=LOCAL)
    except (pa.ArrowInvalid, OSError) as exn:
        raise InputError(f"{path}: not a readable Parquet table ({exn})") from None
    names = list(dataset.schema.names) if columns is None else list(columns)
    unknown = [c for c in names if c not in dataset.schema.names]
    if unknown:
        raise InputError(f"{path}: the results table has no column(s) {', '.join(unknown)}; "
                         f"columns: {', '.join(dataset.schema.names)}")
    expression = _expression(filters)
    if lazy == "dask":
        import dask.dataframe as dd

        return dd.read_parquet([str(f) for f in files], columns=names,
                               filters=filters if isinstance(filters, list) else None)
    if lazy == "arrow":
        if expression is not None:
            dataset = dataset.filter(expression)
        return dataset.replace_schema(pa.schema([dataset.schema.field(c) for c in names]))
    return dataset.to_table(columns=names, filter=expression).to_pandas()


def _expression(filters: Any) -> Any:
    if filters is None or isinstance(filters, ds.Expression):
        return filters
    return pq.filters_to_expression(filters)


def read_csv(path: str | Path, legs: Sequence[str]) -> pd.DataFrame:
    """Read ``results.csv`` back with the declared dtypes (empty strings stay empty)."""
    return _read_csv(Path(path), None, schema(legs))


def _read_csv(path: Path, columns: Sequence[str] | None,
              declared: Mapping[str, str] | None = None) -> pd.DataFrame:
    header = pd.read_csv(path, nrows=0).columns
    types = dict(declared) if declared is not None else {
        c: t for c, t in schema([c[3:] for c in header if c.startswith("fn.")]).items()
        if c in header}
    strings = [c for c, t in types.items() if t == "str"]
    frame = pd.read_csv(path, dtype=dict.fromkeys(strings, str), keep_default_na=False,
                        usecols=list(columns) if columns is not None else None,
                        na_values={c: ["", "NaN", "nan"] for c in header if c not in strings})
    return frame.astype({c: t for c, t in types.items() if c in frame.columns})
