"""A plain-text summary of a results table (what ``forcedist study`` prints at the end)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

_GROUP = ["method", "friction", "norm", "solver"]
#: The columns the summary reads (``load(out, columns=SUMMARY_COLUMNS)``).
SUMMARY_COLUMNS = [*_GROUP, "status", "verified", "build_time_s", "solve_time_s"]


def read_summary_columns(path: str | Path) -> pd.DataFrame:
    """The columns the summary reads, strings as categories (a million rows in about
    25 MB, not the hundreds of MB of one string per cell), the Arrow buffers given back."""
    import pyarrow as pa
    import pyarrow.compute as pc

    from forcedist.studies import load

    table = load(path, lazy="arrow").to_table(columns=SUMMARY_COLUMNS)
    table = pa.table({name: (pc.dictionary_encode(col) if pa.types.is_string(col.type)
                             else col) for name, col in zip(table.column_names,
                                                            table.columns, strict=True)})
    frame = table.to_pandas()
    del table
    pa.default_memory_pool().release_unused()
    return frame


def summary_frame(table: pd.DataFrame) -> pd.DataFrame:
    """Per (method, friction, norm, solver): rows, optimal, verified, failed, median ms."""
    groups = table.groupby(_GROUP, sort=True, observed=True)
    out = pd.DataFrame({
        "rows": groups.size(),
        "optimal": groups["status"].apply(lambda s: int((s == "optimal").sum())),
        "verified": groups["verified"].sum().astype(int),
        "error": groups["status"].apply(lambda s: int((s == "error").sum())),
        "median_ms": groups.apply(
            lambda g: 1e3 * (g["build_time_s"] + g["solve_time_s"]).median(),
            include_groups=False),
    })
    return out.reset_index()


def summary_table(table: pd.DataFrame) -> str:
    """The summary as aligned text, one line per (method, friction, norm, solver)."""
    if table.empty:
        return "(no rows)"
    frame = summary_frame(table)
    for key in _GROUP:  # categories (read_summary_columns) or strings
        frame[key] = frame[key].astype(str)
    frame = frame.sort_values(_GROUP, kind="stable").reset_index(drop=True)
    frame["norm"] = frame["norm"].replace("", "-")
    frame["solver"] = frame["solver"].replace("", "-")
    return frame.to_string(index=False, float_format=lambda x: f"{x:.3g}")
