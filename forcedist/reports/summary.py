"""A plain-text summary of a results table (what ``forcedist study`` prints at the end)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

_GROUP = ["method", "friction", "norm", "solver"]
#: The columns the summary reads (``load(out, columns=SUMMARY_COLUMNS)``).
SUMMARY_COLUMNS = [*_GROUP, "status", "verified", "build_time_s", "solve_time_s"]


def read_summary_columns(path: str | Path) -> pd.DataFrame:
    """The columns the summary reads, strings as categories (a million rows in about
    25 MB, not the hundreds of MB of one string per cell): the report's own reader."""
    from forcedist.reports.data import read_columns

    return read_columns(path, SUMMARY_COLUMNS)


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
    for key in _GROUP:  # categories (read_summary_columns, sorted) or strings
        frame[key] = frame[key].astype(str)
    frame["norm"] = frame["norm"].replace("", "-")
    frame["solver"] = frame["solver"].replace("", "-")
    return frame.to_string(index=False, float_format=lambda x: f"{x:.3g}")
