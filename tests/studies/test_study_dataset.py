"""The results dataset: parts and manifest, recovery after a kill, rewrites, compaction, lock."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from forcedist.errors import InputError
from forcedist.studies.compact import compact
from forcedist.studies.dataset import (
    MANIFEST,
    DatasetWriter,
    conform,
    locked,
    open_dataset,
    read_manifest,
    rewrite,
)
from forcedist.studies.reader import load, read_csv
from forcedist.studies.results import ROW_KEY, schema

LEGS = ["L1", "R1"]
COLUMNS = schema(LEGS)


def cell(case: str, method: str, repeat: int = 0) -> tuple[object, ...]:
    return (case, method, "pyramid", "", "", "default", repeat)


def rows(key: tuple[object, ...], n: int = 3, columns: dict[str, str] = COLUMNS) -> pa.Table:
    """The n rows of one cell: objective = 10 * stance + repeat, fz.L1 = stance."""
    case, method, friction, norm, solver, settings, repeat = key
    data = {"study": ["s"] * n, "case": [case] * n, "stance_id": list(range(n)),
            "method": [method] * n, "friction": [friction] * n, "norm": [norm] * n,
            "solver": [solver] * n, "settings": [settings] * n, "repeat": [repeat] * n,
            "objective": [10.0 * i + float(repeat) for i in range(n)],
            "fz.L1": [float(i) for i in range(n)], "status": ["optimal"] * n}
    return conform(pa.table(data), columns)


def write(folder: Path, cells: list[tuple[object, ...]], part_rows: int = 3) -> None:
    manifest = open_dataset(folder, COLUMNS)
    writer = DatasetWriter(manifest, COLUMNS, part_rows=part_rows)
    for key in cells:
        writer.add(rows(key), [key])
    writer.flush()


CELLS = [cell(c, m) for c in ("b", "a") for m in ("eq", "pinv")]


def test_parts_hold_whole_cells_and_the_manifest_commits_them(tmp_path: Path) -> None:
    folder = tmp_path / "results"
    write(folder, CELLS, part_rows=5)  # 3 rows a cell: a part every second cell
    manifest = read_manifest(folder)
    assert manifest is not None and manifest.schema == COLUMNS
    assert list(manifest.parts) == ["part-000000.parquet", "part-000001.parquet"]
    assert [c for cells, _ in manifest.parts.values() for c in cells] == CELLS
    assert manifest.rows == 12 and manifest.cells()[cell("a", "eq")] == "part-000001.parquet"
    part = pq.read_table(folder / "part-000000.parquet")
    assert part.schema.names == list(COLUMNS) and part.num_rows == 6
    header = json.loads((folder / MANIFEST).read_text().splitlines()[0])
    assert header == {"format": 1, "schema": COLUMNS}


def test_a_killed_runs_leftovers_are_discarded(tmp_path: Path) -> None:
    folder = tmp_path / "results"
    write(folder, CELLS[:2], part_rows=3)
    # what a SIGKILL leaves: a temporary part, a renamed part without its line, a torn line
    pq.write_table(rows(cell("x", "eq")), folder / ".part-000005.parquet.tmp")
    pq.write_table(rows(cell("y", "eq")), folder / "part-000007.parquet")
    with open(folder / MANIFEST, "a", encoding="utf-8") as f:
        f.write('{"part": "part-000007.parquet", "rows": 3, "cel')
    manifest = open_dataset(folder, COLUMNS)
    assert list(manifest.cells()) == CELLS[:2]
    assert sorted(p.name for p in folder.iterdir() if p.name != ".lock") == [
        MANIFEST, "part-000000.parquet", "part-000001.parquet"]
    assert (folder / MANIFEST).read_text().endswith("\n")
    # the next part is committed on a line of its own, numbered after the committed ones
    writer = DatasetWriter(manifest, COLUMNS, part_rows=1)
    writer.add(rows(CELLS[2]), [CELLS[2]])
    again = read_manifest(folder)
    assert again is not None and list(again.cells()) == CELLS[:3]
    assert list(again.parts)[-1] == "part-000002.parquet"


def test_rewrite_drops_cells_and_a_new_schema_migrates_every_part(tmp_path: Path) -> None:
    folder = tmp_path / "results"
    write(folder, CELLS, part_rows=6)
    manifest = open_dataset(folder, COLUMNS)
    rewrite(manifest, lambda key: key[1] != "pinv", COLUMNS)
    again = read_manifest(folder)
    assert again is not None and sorted(again.cells()) == sorted(c for c in CELLS
                                                                 if c[1] == "eq")
    table = load(folder)
    assert len(table) == 6 and set(table.method) == {"eq"}
    wider = schema([*LEGS, "L2"], {"region": "str"})
    migrated = open_dataset(folder, wider)
    assert migrated.schema == wider
    table = load(folder)
    assert list(table.columns) == list(wider) and len(table) == 6
    assert table["fz.L2"].isna().all() and (table["region"] == "").all()
    assert sorted(p.name for p in folder.glob("part-*")) == sorted(migrated.parts)


def test_compaction_sorts_by_the_key_and_the_csv_reads_back(tmp_path: Path) -> None:
    out = tmp_path
    write(out / "results", CELLS + [cell("a", "eq", 1)], part_rows=4)
    manifest = read_manifest(out / "results")
    assert manifest is not None
    assert compact(manifest, out, COLUMNS, csv=True) == 15
    table = load(out)  # results.parquet now
    parts = pd.concat([pd.read_parquet(out / "results" / n) for n in manifest.parts])
    expected = parts.sort_values(list(ROW_KEY)).reset_index(drop=True)
    pd.testing.assert_frame_equal(table, expected)
    assert list(table["case"][:9]) == ["a"] * 9
    assert list(table["stance_id"][:3]) == [0, 0, 0]
    assert list(table["method"][:3]) == ["eq", "eq", "pinv"]
    assert list(table["repeat"][:3]) == [0, 1, 0]
    pd.testing.assert_frame_equal(read_csv(out / "results.csv", LEGS), table)
    assert math.isnan(table["load"][0]) and (table["message"] == "").all()
    np.testing.assert_array_equal(table["objective"][:3], [0.0, 1.0, 0.0])


def test_one_run_writes_to_a_folder_at_a_time(tmp_path: Path) -> None:
    with locked(tmp_path / "results"):
        with pytest.raises(InputError, match="another forcedist study is writing there"):
            with locked(tmp_path / "results"):
                pass
    with locked(tmp_path / "results"):  # released
        pass


def test_the_compaction_follows_the_committed_cases(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """Batches of 6 rows (two 3-row cases) are written as soon as their cells are in."""
    import forcedist.studies.compact as compaction

    monkeypatch.setattr(compaction, "BATCH_ROWS", 6)
    folder = tmp_path / "results"
    manifest = open_dataset(folder, COLUMNS)
    cases = ["e", "c", "a", "d", "b"]
    compactor = compaction.Compactor(manifest, tmp_path, COLUMNS, False,
                                     dict.fromkeys(cases, 3), dict.fromkeys(cases, 1))
    writer = DatasetWriter(manifest, COLUMNS, part_rows=1, on_commit=compactor.committed)
    written = []
    for case in ("a", "d", "b", "c", "e"):
        writer.add(rows(cell(case, "eq")), [cell(case, "eq")])
        written.append(compactor.written)
    # a: waits for b; d: waits (c missing); b: [a, b] written; c: [c, d]; e, the last
    assert written == [0, 0, 6, 12, 15]
    assert not (tmp_path / "results.parquet").exists()
    assert compactor.finish() == 15
    table = load(tmp_path)
    assert list(table["case"]) == [c for c in "abcde" for _ in range(3)]
    assert list(table["stance_id"]) == [0, 1, 2] * 5
