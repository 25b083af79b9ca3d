"""The append-only results dataset: Parquet parts, a manifest of the cells they hold.

``<out>/results/`` holds

- ``part-NNNNNN.parquet``: rows of one or more complete *cells* (every row of
  one case x variant x repeat), one schema, written once and never rewritten
  (a part is written as ``.part-NNNNNN.parquet.tmp``, then renamed);
- ``manifest.jsonl``: a header line (the format and the schema), then one line
  per committed part: ``{"part": name, "rows": n, "cells": [[case, method,
  friction, norm, solver, settings, repeat], ...]}``, flushed and fsynced.  The
  line is the commit: a part without its line was written by a run killed in
  between, and is deleted (its cells are run again).  A line may also say
  ``"replaces": [older parts]`` (a part rewritten without the cells a changed
  spec no longer has).

A cell is in exactly one committed part, so reading the committed parts gives
every row once.  :class:`DatasetWriter` buffers completed cells and writes a
part when it holds :data:`PART_ROWS` rows or :data:`FLUSH_S` seconds passed;
rows in the buffer when a run is killed are lost with it and solved again.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from forcedist.errors import InputError
from forcedist.studies.results import EMPTY, LOCAL, arrow_schema, parquet_options

log = logging.getLogger(__name__)

MANIFEST = "manifest.jsonl"
LOCK = ".lock"
FORMAT = 1
#: A part is written once the buffer holds this many rows (about 5 MB of Arrow buffers
#: in the runner's process, beside the workers).  Against 10,000 (and compaction batches
#: of 20,000), A/B on the scale spec with two workers: 548-550 against 533-576 MB PSS for
#: the process tree, 28.5-29.5 against 30.1-30.2 s: within the noise of a shared machine ...
PART_ROWS = 5_000
#: ... or this many seconds after the buffer's first row, whichever comes first.
FLUSH_S = 20.0
#: The columns that name a cell (with ``case``; ``stance_id`` ranges over the cell).
CELL_COLUMNS = ("case", "method", "friction", "norm", "solver", "settings", "repeat")

CellKey = tuple[Any, ...]


@dataclass
class Manifest:
    """The committed state of a dataset: its schema and, per part, the cells and rows."""

    folder: Path
    schema: dict[str, str] = field(default_factory=dict)
    parts: dict[str, tuple[list[CellKey], int]] = field(default_factory=dict)

    def cells(self) -> dict[CellKey, str]:
        """Every committed cell and the part that holds it."""
        return {cell: name for name, (cells, _) in self.parts.items() for cell in cells}

    @property
    def rows(self) -> int:
        return sum(rows for _, rows in self.parts.values())

    def next_index(self) -> int:
        taken = [int(p[5:11]) for p in self.parts] + [
            int(p.name[5:11]) for p in self.folder.glob("part-*.parquet")
            if p.name[5:11].isdigit()]
        return max(taken, default=-1) + 1


def read_manifest(folder: Path) -> Manifest | None:
    """The manifest of ``folder`` (``None`` when there is none); a torn last line is ignored."""
    path = Path(folder) / MANIFEST
    if not path.is_file():
        return None
    manifest = Manifest(Path(folder))
    lines = path.read_text(encoding="utf-8").splitlines()
    for n, line in enumerate(lines):
        try:
            entry = json.loads(line)
        except json.JSONDecodeError:
            if n == len(lines) - 1:  # the run was killed while writing it
                break
            raise InputError(f"{path}: line {n + 1} is not JSON") from None
        if "schema" in entry:
            manifest.schema = dict(entry["schema"])
            continue
        for old in entry.get("replaces", ()):
            manifest.parts.pop(old, None)
        if entry.get("part"):  # empty: old parts replaced by nothing
            manifest.parts[entry["part"]] = ([tuple(c) for c in entry["cells"]],
                                             int(entry["rows"]))
    return manifest


def committed_parts(folder: Path) -> list[Path] | None:
    """The committed part files of a dataset folder, in order (``None``: not a dataset)."""
    manifest = read_manifest(folder)
    if manifest is None:
        return None
    return [Path(folder) / name for name in manifest.parts]


@contextlib.contextmanager
def locked(folder: Path) -> Iterator[None]:
    """Hold the dataset's lock file: one run writes to a study folder at a time."""
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / LOCK, "a+", encoding="utf-8") as handle:
        try:
            import fcntl
        except ImportError:  # not POSIX: no lock
            yield
            return
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise InputError(f"{folder.parent}: another forcedist study is writing there "
                             "(wait for it, or give another --out)") from None
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def open_dataset(folder: Path, columns: Mapping[str, str]) -> Manifest:
    """Recover a dataset after a killed run and return its manifest (a new one if none).

    Temporary files and parts that no manifest line commits are deleted (their
    cells are not done).  When the saved schema differs from ``columns`` (the
    spec's cases or column sets changed), every part is rewritten to it.
    """
    folder.mkdir(parents=True, exist_ok=True)
    manifest = read_manifest(folder)
    if manifest is None:
        manifest = Manifest(folder, dict(columns))
        _append(folder, {"format": FORMAT, "schema": dict(columns)})
    for tmp in folder.glob(".part-*.tmp"):
        tmp.unlink()
    for part in folder.glob("part-*.parquet"):
        if part.name not in manifest.parts:
            log.warning("%s: not committed (the run was killed while writing it); deleted, "
                        "its cells run again", part)
            part.unlink()
    _truncate_torn_line(folder / MANIFEST)
    if manifest.schema != dict(columns):
        log.warning("%s: the table's columns changed; rewriting %d part(s)", folder,
                    len(manifest.parts))
        _append(folder, {"format": FORMAT, "schema": dict(columns)})
        rewrite(manifest, lambda cell: True, columns)
        manifest.schema = dict(columns)
    return manifest


def rewrite(manifest: Manifest, keep: Callable[[CellKey], bool],
            columns: Mapping[str, str]) -> None:
    """Rewrite the parts holding cells ``keep`` refuses (or all, to a new schema).

    Each part is replaced by one without those cells, committed by a manifest
    line that replaces it; the old file is deleted after the commit.
    """
    target = arrow_schema(columns)
    for name, (cells, _) in list(manifest.parts.items()):
        kept = [c for c in cells if keep(c)]
        if len(kept) == len(cells) and manifest.schema == dict(columns):
            continue
        table = conform(pq.read_table(manifest.folder / name, filesystem=LOCAL), columns)
        if len(kept) < len(cells):
            table = table.filter(cell_mask(table, kept))
        new = f"part-{manifest.next_index():06d}.parquet" if kept else ""
        if kept:
            _write_part(manifest.folder, new, table.cast(target))
        _append(manifest.folder, {"part": new, "rows": table.num_rows,
                                  "cells": [list(c) for c in kept], "replaces": [name]})
        del manifest.parts[name]
        if kept:
            manifest.parts[new] = (kept, table.num_rows)
        (manifest.folder / name).unlink(missing_ok=True)


def conform(table: pa.Table, columns: Mapping[str, str]) -> pa.Table:
    """``table`` with exactly ``columns``: missing ones (and nulls) filled with the empty value."""
    target = arrow_schema(columns)
    arrays = []
    for f in target:
        if f.name in table.column_names:
            column = table.column(f.name).cast(f.type)
            if column.null_count:  # pandas writes NaN as null: the empty value instead
                column = pc.fill_null(column, pa.scalar(EMPTY[columns[f.name]], f.type))
            arrays.append(column)
        else:
            arrays.append(pa.array([EMPTY[columns[f.name]]] * table.num_rows, f.type))
    return pa.Table.from_arrays(arrays, schema=target)


def cell_mask(table: pa.Table, cells: Iterable[CellKey]) -> pa.ChunkedArray:
    """True for the rows of ``table`` that belong to one of ``cells``."""
    joined = pc.binary_join_element_wise(
        *[pc.cast(table.column(c), pa.string()) for c in CELL_COLUMNS], "\x1f")
    wanted = pa.array(["\x1f".join(str(v) for v in c) for c in cells], pa.string())
    return pc.is_in(joined, value_set=wanted)


class DatasetWriter:
    """Buffers completed cells and writes them as parts (see the module docstring)."""

    def __init__(self, manifest: Manifest, columns: Mapping[str, str],
                 part_rows: int = PART_ROWS, flush_s: float = FLUSH_S,
                 on_commit: Callable[[list[CellKey]], None] | None = None) -> None:
        self.manifest = manifest
        #: Called with the cells of each part just committed (the compaction follows).
        self.on_commit = on_commit
        self.schema = arrow_schema(columns)
        self.part_rows, self.flush_s = part_rows, flush_s
        self._tables: list[pa.Table] = []
        self._cells: list[CellKey] = []
        self._rows = 0
        self._since = 0.0
        self.written = 0

    def add(self, table: pa.Table, cells: Iterable[CellKey]) -> None:
        """Add the rows of complete cells; write a part when the buffer is full or old."""
        if not self._tables:
            self._since = time.monotonic()
        self._tables.append(table)
        self._cells.extend(cells)
        self._rows += table.num_rows
        if self._rows >= self.part_rows or time.monotonic() - self._since >= self.flush_s:
            self.flush()

    def flush(self) -> None:
        """Write the buffer as one part and commit it in the manifest."""
        if not self._tables:
            return
        table = pa.concat_tables(self._tables).cast(self.schema)
        name = f"part-{self.manifest.next_index():06d}.parquet"
        _write_part(self.manifest.folder, name, table)
        _append(self.manifest.folder, {"part": name, "rows": table.num_rows,
                                       "cells": [list(c) for c in self._cells]})
        self.manifest.parts[name] = (list(self._cells), table.num_rows)
        self.written += table.num_rows
        cells, self._tables, self._cells, self._rows = self._cells, [], [], 0
        del table
        pa.default_memory_pool().release_unused()  # give the buffer back while workers run
        if self.on_commit is not None:
            self.on_commit(cells)


def _write_part(folder: Path, name: str, table: pa.Table) -> None:
    tmp = folder / f".{name}.tmp"
    pq.write_table(table, str(tmp), row_group_size=max(1, table.num_rows),
                   **parquet_options(table.schema))
    with open(tmp, "rb") as handle:
        os.fsync(handle.fileno())
    os.replace(tmp, folder / name)


def _append(folder: Path, entry: dict[str, Any]) -> None:
    with open(folder / MANIFEST, "a", encoding="utf-8") as handle:
        handle.write(json.dumps(entry, separators=(",", ":")) + "\n")
        handle.flush()
        os.fsync(handle.fileno())


def _truncate_torn_line(path: Path) -> None:
    """Cut a manifest line torn by a kill, so that the next line starts on its own."""
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        path.write_bytes(data[: data.rfind(b"\n") + 1])
