"""The compaction: ``results.parquet`` (and ``results.csv``) from the dataset, sorted.

Written in bounded memory, while the study runs: the cases are taken in key
(name) order, in batches of about :data:`BATCH_ROWS` rows, and a batch is
written as soon as every cell of its cases is committed to the dataset (the
runner sends the chunks in the same order, so the batches follow the workers
closely); each batch reads only the parts that hold its cases (the manifest says
which), sorts its rows by the row key and appends them to the output as a row
group.  Case first in the sort key, so batch after batch is the whole table
sorted.  The files are written under temporary names and renamed when the last
batch is in: a reader never sees half a table, and a killed run leaves none.
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterable, Mapping
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pcsv
import pyarrow.parquet as pq

from forcedist.studies.dataset import CellKey, Manifest, conform
from forcedist.studies.results import (
    LOCAL,
    RESULTS_CSV,
    RESULTS_PARQUET,
    ROW_KEY,
    arrow_schema,
    parquet_options,
)

log = logging.getLogger(__name__)

#: Rows sorted in memory at once: small enough that the memory of one batch is reused
#: by the next (first-touch page faults took 1.1 of the 1.6 s of a 100,000-row
#: compaction done in one batch on the development VM; 0.55 s in batches of 20,000), and
#: small enough to add little to the runner's memory while the workers run (see
#: ``dataset.PART_ROWS``).
BATCH_ROWS = 10_000
#: ``results.csv``: strings quoted where needed, NaN as ``nan``, booleans ``true``/``false``.
CSV = pcsv.WriteOptions(quoting_style="needed")


class Compactor:
    """Writes the sorted table batch by batch as the cases' cells are committed.

    Parameters
    ----------
    rows
        Rows each case will have in the table (committed and still to come).
    pending
        Cells of each case not committed yet; :meth:`committed` counts them down.
    """

    def __init__(self, manifest: Manifest, out: Path, columns: Mapping[str, str], csv: bool,
                 rows: Mapping[str, int], pending: Mapping[str, int]) -> None:
        self.manifest, self.out, self.columns, self.csv = manifest, out, dict(columns), csv
        self.schema = arrow_schema(columns)
        self.rows = dict(rows)
        self.pending = {case: pending.get(case, 0) for case in rows}
        self.order = sorted(c for c in rows if rows[c] > 0)
        self.next = 0  # the first case of self.order not written yet
        self.written = 0
        self._tmp = (out / f".{RESULTS_PARQUET}.tmp", out / f".{RESULTS_CSV}.tmp")
        self._stack = contextlib.ExitStack()
        self._parquet = self._stack.enter_context(pq.ParquetWriter(
            str(self._tmp[0]), self.schema, **parquet_options(self.schema)))
        self._text = (self._stack.enter_context(pcsv.CSVWriter(self._stack.enter_context(
            pa.OSFile(str(self._tmp[1]), "wb")), self.schema, write_options=CSV))
            if csv else None)

    def committed(self, cells: Iterable[CellKey]) -> None:
        """Count down the cells just committed; write every batch that is complete."""
        for cell in cells:
            if cell[0] in self.pending:
                self.pending[cell[0]] -= 1
        self._write(final=False)

    def finish(self) -> int:
        """Write the rest and put the files in place; the rows written."""
        self._write(final=True)
        self._stack.close()
        if self.written != self.manifest.rows:
            self.abort()
            raise RuntimeError(f"compaction of {self.manifest.folder}: {self.written} rows "
                               f"written, the manifest commits {self.manifest.rows}")
        os.replace(self._tmp[0], self.out / RESULTS_PARQUET)
        if self.csv:
            os.replace(self._tmp[1], self.out / RESULTS_CSV)
        else:
            (self.out / RESULTS_CSV).unlink(missing_ok=True)
        log.info("%s: %d rows compacted into %s%s", self.out, self.written, RESULTS_PARQUET,
                 f" and {RESULTS_CSV}" if self.csv else "")
        return self.written

    def abort(self) -> None:
        """Leave no temporary file (an interrupted run)."""
        self._stack.close()
        for tmp in self._tmp:
            tmp.unlink(missing_ok=True)

    def _write(self, final: bool) -> None:
        while self.next < len(self.order):
            batch: list[str] = []
            size = 0
            for case in self.order[self.next:]:
                if self.pending[case] > 0 or (batch and size + self.rows[case] > BATCH_ROWS):
                    break
                batch.append(case)
                size += self.rows[case]
            full = batch and (size >= BATCH_ROWS or self.next + len(batch) == len(self.order)
                              or self.pending[self.order[self.next + len(batch)]] == 0)
            if not batch or not (full or final):
                return
            self._append(batch)
            self.next += len(batch)

    def _append(self, batch: list[str]) -> None:
        wanted = set(batch)
        names = [n for n, (cells, _) in self.manifest.parts.items()
                 if any(c[0] in wanted for c in cells)]
        tables = []
        for name in names:
            part = conform(pq.read_table(self.manifest.folder / name, filesystem=LOCAL),
                           self.columns)
            if not {c[0] for c in self.manifest.parts[name][0]} <= wanted:  # it straddles
                part = part.filter(pc.is_in(part.column("case"),
                                            value_set=pa.array(batch, pa.string())))
            tables.append(part)
        table = pa.concat_tables(tables) if tables else self.schema.empty_table()
        # the row key orders as all key columns do: the others follow from case, stance
        table = table.sort_by([(c, "ascending") for c in ROW_KEY]).cast(self.schema)
        self._parquet.write_table(table, row_group_size=BATCH_ROWS)
        if self._text is not None:
            self._text.write_table(table)
        self.written += table.num_rows
        del table, tables
        pa.default_memory_pool().release_unused()  # the workers are still running


def compact(manifest: Manifest, out: Path, columns: Mapping[str, str], csv: bool) -> int:
    """Compact a dataset whose cells are all committed; returns the rows written."""
    rows: dict[str, int] = {}
    for cells, count in manifest.parts.values():
        for cell in cells:
            rows[cell[0]] = rows.get(cell[0], 0) + count // max(1, len(cells))
    compactor = Compactor(manifest, out, columns, csv, rows, {})
    try:
        return compactor.finish()
    except BaseException:
        compactor.abort()
        raise
