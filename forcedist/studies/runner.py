"""The study runner: plan the cells, skip those done, solve the rest in chunks, commit as they come.

``forcedist study SPEC`` calls :func:`run_study`.  The order of events:

1. the run's options are checked (:func:`check_options`), the spec is
   validated (:mod:`forcedist.studies.spec`) and the filters
   (``only_methods``, ``only_solvers``) are checked against it; a Dask
   scheduler is contacted (with a timeout), all before any work;
2. the cases are planned without building a walk
   (:func:`forcedist.studies.cases.plan_cases`) and every cell (case x
   variant x repeat) is listed;
3. the dataset ``<out>/results/`` is recovered from a killed run (parts no
   manifest line commits are deleted) and the cells it commits are skipped;
4. the other cells, in chunks (:mod:`forcedist.studies.tasks`), run in this
   process (``workers=0``), in ``workers`` killable processes
   (:mod:`forcedist.studies.pool`) or on Dask (:mod:`forcedist.studies.dask_`);
   each chunk's table goes to the dataset writer, which writes parts of
   thousands of rows (:mod:`forcedist.studies.dataset`);
5. as the cases' cells are committed, in case order, the dataset is compacted
   into ``results.parquet`` (and ``results.csv``, :mod:`forcedist.studies.compact`),
   put in place when every chunk is done; ``meta.json`` gets this run's record
   whatever happened.
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from forcedist.errors import InputError, UnknownNameError
from forcedist.studies.cases import CaseSource, plan_cases, study_legs
from forcedist.studies.columns import extra_columns
from forcedist.studies.compact import Compactor
from forcedist.studies.dataset import (
    CELL_COLUMNS,
    MANIFEST,
    PART_ROWS,
    DatasetWriter,
    Manifest,
    cell_mask,
    conform,
    locked,
    open_dataset,
    rewrite,
)
from forcedist.studies.entries import check_name
from forcedist.studies.meta import read_meta, run_meta, write_meta
from forcedist.studies.progress import Progress
from forcedist.studies.results import (
    CSV_AUTO_ROWS,
    DATASET,
    LOCAL,
    META,
    RESULTS_CSV,
    RESULTS_PARQUET,
    schema,
)
from forcedist.studies.spec import StudySpec, load_spec
from forcedist.studies.tasks import CHUNK_ROWS, Cell, Chunk, ChunkStats, make_chunks, run_chunk
from forcedist.studies.variants import Variant, expand

if TYPE_CHECKING:
    import pandas as pd

log = logging.getLogger(__name__)


@dataclass
class StudyRun:
    """What a run did: where the table is, how many rows, skipped and solved, worker times.

    ``table`` reads the table (:func:`forcedist.studies.load`) when first asked.
    """

    out: Path
    rows: int
    total: int
    skipped: int
    solved: int
    wall_time_s: float
    completed: bool
    stats: ChunkStats = field(default_factory=ChunkStats)
    #: Seconds per phase: prepare (spec, scheduler, plan, dataset), run (the chunks),
    #: sink (this process's share of run: parts, progress), compact.
    phases: dict[str, float] = field(default_factory=dict)
    _table: pd.DataFrame | None = field(default=None, repr=False)

    @property
    def table(self) -> pd.DataFrame:
        if self._table is None:
            from forcedist.studies.reader import load

            self._table = load(self.out)
        return self._table


def check_options(*, workers: Any = 1, scheduler: Any = None, time_limit_s: Any = None,
                  out: Any = None) -> None:
    """Refuse bad run options before any work (one message naming the option).

    Raises
    ------
    InputError
        ``workers`` not an integer >= 0, ``time_limit_s`` not a positive finite
        number, ``scheduler`` neither ``local`` nor an address, ``out`` empty
        text (it would be the current folder) or an existing file.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
        raise InputError(f"--workers must be an integer >= 0 (0: in this process), "
                         f"got {workers!r}")
    if time_limit_s is not None and (
            isinstance(time_limit_s, bool) or not isinstance(time_limit_s, int | float)
            or not math.isfinite(time_limit_s) or time_limit_s <= 0):
        raise InputError(f"--time-limit must be a positive number of seconds, "
                         f"got {time_limit_s!r}")
    if scheduler is not None:
        from forcedist.studies.dask_ import check_address

        check_address(str(scheduler))
    if isinstance(out, str) and not out:
        raise InputError("--out is empty; give an output folder (created if missing)")
    if out is not None and Path(out).exists() and not Path(out).is_dir():
        raise InputError(f"--out {str(out)!r} is a file; give a folder (created if missing)")


def check_filters(variants: Sequence[Variant], only_methods: Sequence[str],
                  only_solvers: Sequence[str]) -> None:
    """Refuse a filter that names no method or solver of the spec (listing the valid ones)."""
    methods = {v.method for v in variants}
    solvers = {v.solver for v in variants if v.solver}
    for name in only_methods:
        if name not in methods:
            raise UnknownNameError("study method", name, methods)
    for name in only_solvers:
        if name not in solvers:
            raise UnknownNameError("study solver", name, solvers)


def run_study(
    spec: StudySpec | str | Path,
    out: str | Path | None = None,
    *,
    only_methods: Sequence[str] = (),
    only_solvers: Sequence[str] = (),
    workers: int = 1,
    scheduler: str | None = None,
    time_limit_s: float | None = None,
    progress: bool | None = None,
    csv: bool | None = None,
    dashboard: bool = False,
    chunk_rows: int = CHUNK_ROWS,
    part_rows: int = PART_ROWS,
) -> StudyRun:
    """Run (or resume) a study and write its table under ``out`` (``reports/<name>``).

    Parameters
    ----------
    workers
        Local worker processes (1: serial, still in a killable process; 0:
        in this process, without time limit or crash protection, for debugging);
        with ``scheduler="local"``, the size of the ``LocalCluster``.
    scheduler
        ``None`` for local processes, ``"local"`` for a Dask ``LocalCluster``,
        or a Dask scheduler address ``tcp://HOST:PORT``.
    time_limit_s
        Per-solve limit; the spec's ``time_limit_s`` when ``None``.
    progress
        Show a progress bar; by default only when stderr is a terminal.
    csv
        Write ``results.csv`` too; by default when the table has at most
        :data:`~forcedist.studies.results.CSV_AUTO_ROWS` rows.
    dashboard
        Start the Dask dashboard (``scheduler="local"``) or print its link.
    chunk_rows, part_rows
        Rows per chunk (work unit) and per dataset part (file).
    """
    start = time.perf_counter()
    check_options(workers=workers, scheduler=scheduler, time_limit_s=time_limit_s, out=out)
    pool = client = cluster = None
    if scheduler is None and workers >= 1:
        from forcedist.studies.pool import LocalPool

        pool = LocalPool(workers)  # the workers start up while the spec is checked
    try:
        if not isinstance(spec, StudySpec):
            spec = load_spec(spec)
        variants = expand(spec)
        check_filters(variants, only_methods, only_solvers)
        limit = time_limit_s if time_limit_s is not None else spec.time_limit_s
        outdir = Path(out) if out is not None else Path("reports") / check_name(
            spec.name, f"spec {spec.name!r}")
        check_options(out=outdir)
        if scheduler:
            from forcedist.studies.dask_ import connect

            client, cluster = connect(scheduler, workers, dashboard=dashboard,
                                      quiet=not log.isEnabledFor(logging.INFO))
        cases = plan_cases(spec)

        def release() -> None:  # the workers go before the compaction needs the memory
            for thing in (pool, client, cluster):
                if thing is not None:
                    thing.close()

        with locked(outdir / DATASET):
            return _run(spec, cases, outdir, variants, only_methods, only_solvers,
                        pool or client, release, limit, progress, csv, chunk_rows, part_rows,
                        start, {"workers": workers, "scheduler": scheduler or "",
                                "time_limit_s": limit, "only_methods": list(only_methods),
                                "only_solvers": list(only_solvers)})
    finally:
        for thing in (pool, client, cluster):  # closing twice is harmless
            if thing is not None:
                thing.close()


def _run(spec: StudySpec, cases: list[CaseSource], outdir: Path, variants: list[Variant],
         only_methods: Sequence[str], only_solvers: Sequence[str], engine: Any,
         release: Callable[[], None], limit: float, progress: bool | None,
         csv: bool | None, chunk_rows: int, part_rows: int, start: float,
         mode: dict[str, Any]) -> StudyRun:
    legs = study_legs(cases)
    extra = extra_columns(spec.all_columns, legs)
    columns = schema(legs, extra)
    cells = [Cell(v, r) for v in variants for r in range(spec.repeats)]
    legacy = (outdir / RESULTS_PARQUET).is_file() and not (outdir / DATASET / MANIFEST).is_file()
    manifest = open_dataset(outdir / DATASET, columns)
    if legacy:
        _adopt(outdir / RESULTS_PARQUET, manifest, cases, columns)
    _check_digest(outdir, spec, bool(manifest.parts))
    _drop_stale(manifest, cases, cells, columns)
    done = manifest.cells()
    selected = [c for c in cells if _selected(c.variant, only_methods, only_solvers)]
    # chunks in case-name order, the compaction's: it writes the table as they complete
    chunks = make_chunks(sorted(cases, key=lambda c: c.name), selected, done.__contains__,
                         study=spec.name, legs=legs, column_sets=spec.columns,
                         extra=extra.items(), chunk_rows=chunk_rows)
    total = sum(case.n for case in cases) * len(selected)
    todo = sum(c.rows for c in chunks)
    log.info("%s: %d rows, %d done already, %d to run in %d chunks", spec.name, total,
             total - todo, todo, len(chunks))
    if chunks:  # the compacted table would be stale from the first new part on
        for name in (RESULTS_PARQUET, RESULTS_CSV):
            (outdir / name).unlink(missing_ok=True)
    compactor = None
    if chunks or not (outdir / RESULTS_PARQUET).is_file():
        compactor = _compactor(manifest, outdir, columns, cases, chunks,
                               csv if csv is not None else manifest.rows + todo <= CSV_AUTO_ROWS)
    writer = DatasetWriter(manifest, columns, part_rows,
                           on_commit=compactor.committed if compactor else None)
    stats = ChunkStats()
    bar = Progress(total, spec.name, progress, done=total - todo)
    completed = False

    phases = {"sink": 0.0}

    def sink(chunk: Chunk, table: Any, chunk_stats: ChunkStats) -> None:
        tick = time.perf_counter()
        writer.add(table, chunk.keys())
        stats.add(chunk_stats)
        bar.advance(table.num_rows)
        phases["sink"] += time.perf_counter() - tick

    previous = read_meta(outdir)  # pandas-free: the runner's process stays small

    def record(completed: bool) -> None:
        counts = {"rows": manifest.rows, "skipped": total - todo, "solved": todo,
                  "completed": completed}
        phased = {**mode, "phases_s": {k: round(v, 3) for k, v in phases.items()}}
        write_meta(outdir, run_meta(spec, cases, phased, counts, time.perf_counter() - start,
                                    previous))

    record(False)  # a run killed from now on is still on record, as not completed
    phases["prepare"] = time.perf_counter() - start
    try:
        with bar:
            _execute(chunks, sink, engine, limit, spec.plugins)
            release()
            writer.flush()
            phases["run"] = time.perf_counter() - start - phases["prepare"]
            if compactor is not None:
                bar.phase(f"compacting {manifest.rows:,} rows into {RESULTS_PARQUET}")
                compactor.finish()
            phases["compact"] = time.perf_counter() - start - phases["prepare"] - phases["run"]
            completed = True
    finally:
        writer.on_commit = None
        writer.flush()  # complete cells received before an interruption are kept
        if compactor is not None and not completed:
            compactor.abort()
        record(completed)
    return StudyRun(outdir, manifest.rows, total, total - todo, todo,
                    time.perf_counter() - start, completed, stats, phases=phases)


def _compactor(manifest: Manifest, outdir: Path, columns: dict[str, str],
               cases: Sequence[CaseSource], chunks: Sequence[Chunk], csv: bool) -> Compactor:
    """The compaction of this run's table: every case's rows, and its cells still to come."""
    cells = dict.fromkeys((c.name for c in cases), 0)
    for key in manifest.cells():
        cells[key[0]] = cells.get(key[0], 0) + 1
    pending = dict.fromkeys(cells, 0)
    for chunk in chunks:
        for case, _ in chunk.units:
            pending[case.name] += 1
    sizes = {c.name: c.n for c in cases}
    rows = {name: (cells[name] + pending[name]) * sizes.get(name, 0) for name in cells}
    return Compactor(manifest, outdir, columns, csv, rows, pending)


def _execute(chunks: Sequence[Chunk], sink: Any, engine: Any, limit: float,
             plugins: Sequence[str]) -> None:
    """The chunks on ``engine``: a LocalPool, a Dask client, or ``None`` (this process)."""
    if not chunks:
        return
    if engine is None:
        for chunk in chunks:
            table, stats = run_chunk(chunk)
            sink(chunk, table, stats)
        return
    from forcedist.studies.pool import LocalPool

    if isinstance(engine, LocalPool):
        engine.run(chunks, sink, limit, plugins)
    else:
        from forcedist.studies.dask_ import run_dask

        run_dask(engine, chunks, sink, limit, plugins)


def _adopt(path: Path, manifest: Manifest, cases: Sequence[CaseSource],
           columns: dict[str, str]) -> None:
    """Take the complete cells of a table an earlier forcedist wrote (no dataset) as done."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = conform(pq.read_table(str(path), filesystem=LOCAL), columns)
    except (pa.ArrowInvalid, pa.ArrowTypeError, OSError) as exn:
        log.warning("%s: not read (%s); its rows are solved again", path, exn)
        return
    sizes = {c.name: c.n for c in cases}
    counts = table.group_by(list(CELL_COLUMNS)).aggregate([("stance_id", "count_distinct")])
    keys = zip(*(counts.column(c).to_pylist() for c in CELL_COLUMNS), strict=True)
    complete = [k for k, n in zip(keys, counts.column("stance_id_count_distinct").to_pylist(),
                                  strict=True) if sizes.get(k[0]) == n]
    if complete:
        writer = DatasetWriter(manifest, columns, part_rows=len(table) + 1)
        writer.add(table.filter(cell_mask(table, complete)), complete)
        writer.flush()
    log.warning("%s: written by an earlier forcedist; %d rows of %d complete cells taken as "
                "done", path, manifest.rows, len(complete))


def _drop_stale(manifest: Manifest, cases: Sequence[CaseSource], cells: Sequence[Cell],
                columns: dict[str, str]) -> None:
    """Rewrite the parts holding cells the spec no longer has (so every row is the spec's)."""
    wanted = {c.key(case.name) for case in cases for c in cells}
    stale = [k for k in manifest.cells() if k not in wanted]
    if stale:
        log.warning("%s: %d saved cells (case x variant x repeat) are not in the spec any "
                    "more; dropped", manifest.folder.parent, len(stale))
        rewrite(manifest, wanted.__contains__, columns)


def _selected(v: Variant, only_methods: Sequence[str], only_solvers: Sequence[str]) -> bool:
    return (not only_methods or v.method in only_methods) and (
        not only_solvers or v.solver in only_solvers)


def _check_digest(outdir: Path, spec: StudySpec, resuming: bool) -> None:
    """Warn when resuming rows that an earlier version of the spec produced.

    Rows are matched by their key columns, which do not include a method's
    options: rows saved before an option changed would be kept.
    """
    path = outdir / META
    if not resuming or not path.is_file():
        return
    try:
        saved = json.loads(path.read_text(encoding="utf-8"))["spec"]["sha256"]
    except (ValueError, KeyError, TypeError):
        return
    if saved != spec.digest:
        log.warning("%s: the spec changed since these rows were saved; rows whose key still "
                    "matches are kept (delete %s to start afresh)", spec.name, outdir)
