"""The final compaction: ``results.parquet`` (and ``results.csv``) from the dataset, sorted.

Written when a run completes, in bounded memory: the cases are taken in key
order in batches of about :data:`BATCH_ROWS` rows; each batch reads only the
parts that hold its cases (the manifest says which), sorts its rows by the
key columns and appends them to the output as row groups.  Case first in the
sort key, so batch after batch is the whole table sorted.
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Mapping
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pcsv
import pyarrow.parquet as pq

from forcedist.studies.dataset import Manifest, conform
from forcedist.studies.results import (
    LOCAL,
    RESULTS_CSV,
    RESULTS_PARQUET,
    ROW_KEY,
    arrow_schema,
    parquet_options,
)

log = logging.getLogger(__name__)

#: Rows sorted in memory at once during the compaction: small enough that the memory of
#: one batch is reused by the next (first-touch page faults took 1.1 of the 1.6 s of a
#: 100,000-row compaction done in one batch on the development VM; 0.55 s in batches of
#: 20,000).
BATCH_ROWS = 20_000
#: ``results.csv``: strings quoted where needed, NaN as ``nan``, booleans ``true``/``false``.
CSV = pcsv.WriteOptions(quoting_style="needed")


def compact(manifest: Manifest, out: Path, columns: Mapping[str, str], csv: bool) -> int:
    """Write ``out/results.parquet`` (and ``results.csv`` if ``csv``); returns the rows written.

    Both files are written under temporary names and renamed at the end, so a
    reader never sees half a table.
    """
    schema = arrow_schema(columns)
    per_case: dict[str, float] = {}
    parts_of: dict[str, set[str]] = {}
    for name, (cells, rows) in manifest.parts.items():
        for cell in cells:
            per_case[cell[0]] = per_case.get(cell[0], 0.0) + rows / len(cells)
            parts_of.setdefault(cell[0], set()).add(name)
    tmp_parquet, tmp_csv = out / f".{RESULTS_PARQUET}.tmp", out / f".{RESULTS_CSV}.tmp"
    written = 0
    with contextlib.ExitStack() as stack:
        writer = stack.enter_context(pq.ParquetWriter(str(tmp_parquet), schema,
                                                      **parquet_options(schema)))
        text = (stack.enter_context(pcsv.CSVWriter(
            stack.enter_context(pa.OSFile(str(tmp_csv), "wb")), schema, write_options=CSV))
            if csv else None)
        for batch in _batches(sorted(per_case), per_case):
            names = sorted({p for case in batch for p in parts_of[case]})
            wanted = set(batch)
            tables = []
            for name in names:
                part = conform(pq.read_table(manifest.folder / name, filesystem=LOCAL), columns)
                if not {c[0] for c in manifest.parts[name][0]} <= wanted:  # it straddles
                    part = part.filter(pc.is_in(part.column("case"),
                                                value_set=pa.array(batch, pa.string())))
                tables.append(part)
            table = pa.concat_tables(tables) if tables else schema.empty_table()
            # the row key orders as all key columns do: the others follow from case, stance
            table = table.sort_by([(c, "ascending") for c in ROW_KEY]).cast(schema)
            writer.write_table(table, row_group_size=BATCH_ROWS)
            if text is not None:
                text.write_table(table)
            written += table.num_rows
    if written != manifest.rows:
        raise RuntimeError(f"compaction of {manifest.folder}: {written} rows written, the "
                           f"manifest commits {manifest.rows}")
    os.replace(tmp_parquet, out / RESULTS_PARQUET)
    if csv:
        os.replace(tmp_csv, out / RESULTS_CSV)
    else:
        (out / RESULTS_CSV).unlink(missing_ok=True)
    log.info("%s: %d rows compacted into %s%s", out, written, RESULTS_PARQUET,
             f" and {RESULTS_CSV}" if csv else "")
    return written


def _batches(cases: list[str], rows: Mapping[str, float]) -> list[list[str]]:
    out: list[list[str]] = [[]]
    size = 0.0
    for case in cases:
        if out[-1] and size + rows[case] > BATCH_ROWS:
            out.append([])
            size = 0.0
        out[-1].append(case)
        size += rows[case]
    return [b for b in out if b]
