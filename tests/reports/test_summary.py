"""The study's closing summary: read lean (categories) it prints what the full table gives."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from reports.report_helpers import synthetic_table, write_study

from forcedist.reports.summary import (
    SUMMARY_COLUMNS,
    read_summary_columns,
    summary_frame,
    summary_table,
)


def test_lean_summary_equals_the_full_tables(tmp_path: Path) -> None:
    table = synthetic_table()
    folder = write_study(tmp_path / "study", table, parts=3)
    lean = read_summary_columns(folder)
    assert all(str(lean[c].dtype) == "category" for c in ("method", "friction", "solver"))
    assert summary_table(lean) == summary_table(table[SUMMARY_COLUMNS])
    # and the numbers against a groupby of the strings, by hand
    frame = summary_frame(table[SUMMARY_COLUMNS])
    for row in frame.itertuples():
        rows = table[(table["method"] == row.method) & (table["friction"] == row.friction)
                     & (table["norm"] == row.norm) & (table["solver"] == row.solver)]
        assert row.rows == len(rows)
        assert row.optimal == int((rows["status"] == "optimal").sum())
        assert row.error == int((rows["status"] == "error").sum())
        np.testing.assert_allclose(
            row.median_ms, 1e3 * float((rows["build_time_s"] + rows["solve_time_s"]).median()),
            rtol=1e-12)
