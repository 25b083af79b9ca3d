"""Chunks: the unit of work of a study, solved by :func:`forcedist.solve_many`, one cell at a time.

A *cell* is one variant x repeat of one case: every stance of the case, in
stance order, solved by one :func:`forcedist.solve_many` call from empty
problem caches.  Some back-ends warm-start from the previous solve of a cached
problem (OSQP, SCS through cvxpy), so starting every cell afresh makes each
row the same however cells are spread over processes, machines, resumed runs
and ``--only-*`` filters.  A *chunk* is a few cells of one case (about
:data:`CHUNK_ROWS` rows): what a worker is sent, solves and answers as one
Arrow table.  The dataset commits whole cells, so a chunk is done or not.

A solve that fails still gives its row, status ``error``, the reason in
``message``:

- an exception: the cell's batch is solved again one stance at a time (each
  its own ``solve_many`` call), so only the stances that raise fail;
- a crash of the process or the time limit: the worker is replaced, the chunk
  is sent again with that cell marked ``isolate`` (one stance at a time), and
  when the stance at fault is known, with that stance marked failed
  (:mod:`forcedist.studies.pool`; Dask: :mod:`forcedist.studies.dask_`).  A
  cell's batch gets the per-solve time limit as a whole; past it the cell is
  solved one stance at a time, each stance with the limit.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from functools import cache, partial
from importlib import metadata
from typing import Any, TypeVar

import numpy as np
import pyarrow as pa

from forcedist.formulations.base import get_formulation, method_names
from forcedist.model.batch import Solutions
from forcedist.model.stance import Stance
from forcedist.solve import solve_many
from forcedist.studies.cases import CaseSource
from forcedist.studies.columns import compute_columns
from forcedist.studies.dataset import CellKey
from forcedist.studies.results import schema
from forcedist.studies.rows import CaseArrays, CellRows, case_block, to_table
from forcedist.studies.variants import DEFAULT_SOLVER, Variant

log = logging.getLogger(__name__)
T = TypeVar("T")

#: Rows a chunk aims at (whole cells of one case; at least one cell).
CHUNK_ROWS = 2_000

#: Python distribution of each solver back-end, for ``solver_version``.
_PACKAGES = {"clarabel": "clarabel", "ecos": "ecos", "scs": "scs", "highs": "highspy",
             "osqp": "osqp", "piqp": "piqp", "daqp": "daqp", "quadprog": "quadprog",
             "proxqp": "proxsuite", "cvxopt": "cvxopt", "glpk": "cvxopt"}

Heartbeat = Callable[[int, int], None]


@dataclass(frozen=True)
class Cell:
    """One variant x repeat (of the chunk's case)."""

    variant: Variant
    repeat: int

    def key(self, case: str) -> CellKey:
        """The cell's key in the dataset's manifest: case and the variant's key columns."""
        v = self.variant
        return (case, v.method, v.friction, v.norm, v.solver, v.settings, self.repeat)


@dataclass(frozen=True, eq=False)
class Chunk:
    """The same cells of one or more cases, solved in order by one worker.

    Its *units* are (case, cell) pairs, cases outer, numbered from 0: the
    unit of a cell's batch (see the module docstring).

    Attributes
    ----------
    isolate
        Units to solve one stance at a time (a crash or the time limit hit their batch).
    failed
        ``(unit, stance, reason)``: stances not to solve again (they crashed the
        process or ran past the time limit); their rows are failed rows.
    only
        ``(unit, stance)``: solve only this stance of this unit (Dask retries).
    """

    index: int
    study: str
    cases: tuple[CaseSource, ...]
    cells: tuple[Cell, ...]
    legs: tuple[str, ...]
    column_sets: tuple[str, ...] = ()
    extra: tuple[tuple[str, str], ...] = ()
    isolate: frozenset[int] = frozenset()
    failed: tuple[tuple[int, int, str], ...] = ()
    only: tuple[int, int] | None = None
    attempts: int = 0

    @property
    def units(self) -> list[tuple[CaseSource, Cell]]:
        return [(case, cell) for case in self.cases for cell in self.cells]

    @property
    def rows(self) -> int:
        return 1 if self.only else sum(c.n for c in self.cases) * len(self.cells)

    def keys(self) -> list[CellKey]:
        """The dataset keys of the chunk's cells (case x cell)."""
        return [cell.key(case.name) for case, cell in self.units]

    @property
    def columns(self) -> dict[str, str]:
        return schema(self.legs, dict(self.extra))

    @property
    def name(self) -> str:
        """For messages: the first case's name, and how many more."""
        more = f" (+{len(self.cases) - 1} cases)" if len(self.cases) > 1 else ""
        return f"{self.cases[0].name}{more}"

    def retry(self, **changes: Any) -> Chunk:
        """The same chunk, to send again with ``changes`` (one more attempt)."""
        return dataclasses.replace(self, attempts=self.attempts + 1, **changes)


@dataclass
class ChunkStats:
    """Where a worker's time went on a chunk (s): building the case, solving, making rows.

    ``*_cpu_s``: the same in CPU time of the worker process (``time.process_time``),
    which other work on the machine does not inflate.
    """

    rows: int = 0
    case_s: float = 0.0
    solve_s: float = 0.0
    rows_s: float = 0.0
    case_cpu_s: float = 0.0
    solve_cpu_s: float = 0.0

    def add(self, other: ChunkStats) -> None:
        for f in dataclasses.fields(self):
            setattr(self, f.name, getattr(self, f.name) + getattr(other, f.name))


class TimeLimitExceeded(Exception):
    """A solve ran past the time limit (its thread is abandoned)."""


def make_chunks(cases: Sequence[CaseSource], cells: Sequence[Cell],
                done: Callable[[CellKey], bool], *, study: str, legs: Sequence[str],
                column_sets: Sequence[str] = (), extra: Iterable[tuple[str, str]] = (),
                chunk_rows: int = CHUNK_ROWS) -> list[Chunk]:
    """The chunks of the cells not done, about ``chunk_rows`` rows each.

    Consecutive cases with the same pending cells share a chunk; a case with
    more rows than ``chunk_rows`` has chunks of its own, each of every k-th cell
    (a study's variants differ a hundredfold in cost, and spec order groups the
    costly ones: striding evens the chunks out for the workers).
    """
    groups: list[tuple[list[CaseSource], tuple[Cell, ...]]] = []
    for case in cases:
        pending = tuple(c for c in cells if not done(c.key(case.name)))
        if not pending:
            continue
        rows = case.n * len(pending)
        last = groups[-1] if groups else None
        if (last is not None and last[1] == pending and rows <= chunk_rows
                and sum(c.n for c in last[0]) * len(pending) + rows <= chunk_rows):
            last[0].append(case)
            continue
        if rows <= chunk_rows:
            groups.append(([case], pending))
            continue
        count = -(-len(pending) // max(1, chunk_rows // max(1, case.n)))
        # every count-th cell: each chunk gets a mix of cheap and costly variants
        groups.extend(([case], pending[g::count]) for g in range(count))
        groups.append(([], ()))  # the next case starts a chunk of its own
    extra = tuple(extra)
    return [Chunk(i, study, tuple(group), pending, tuple(legs), tuple(column_sets), extra)
            for i, (group, pending) in enumerate(g for g in groups if g[0])]


def log_warnings() -> None:
    """In a worker process: Python warnings go to this module's log at DEBUG, never to
    the terminal (the parent shows its own with ``-v``)."""
    def show(message: Warning | str, category: type[Warning], filename: str, lineno: int,
             file: Any = None, line: str | None = None) -> None:
        log.debug("python warning %s: %s (%s:%s)", category.__name__, message, filename,
                  lineno)

    warnings.showwarning = show


def reset_caches() -> None:
    """The start of a cell: every formulation forgets its warm starts (its problems and
    their compiled forms are kept where it can), so that a cell's rows do not depend on
    the cells solved before it in the process."""
    for name in method_names():
        formulation = get_formulation(name)
        reset = getattr(formulation, "cold_start", None) or getattr(formulation,
                                                                     "clear_cache", None)
        if callable(reset):
            reset()


def run_chunk(chunk: Chunk, *, heartbeat: Heartbeat | None = None,
              time_limit_s: float | None = None) -> tuple[pa.Table, ChunkStats]:
    """Solve a chunk; its rows as an Arrow table (cells in order, stances in order).

    Parameters
    ----------
    heartbeat
        Called with ``(cell, stance)`` before each solve call (``stance`` -1:
        the cell's batch), so that a supervising process knows which solve a
        crash or a hang belongs to.
    time_limit_s
        Run each solve call in a thread joined with this limit (Dask workers,
        whose process cannot be killed); ``None``: the caller enforces it.
    """
    stats = ChunkStats(rows=chunk.rows)
    start = time.perf_counter()
    blocks = []
    extra = dict(chunk.extra)
    unit = 0
    for case in chunk.cases:
        if chunk.only is not None and not unit <= chunk.only[0] < unit + len(chunk.cells):
            unit += len(chunk.cells)
            continue
        tick, cpu = time.perf_counter(), time.process_time()
        error, stances = "", None
        try:
            stances = case.stances()
        except Exception as exn:  # becomes failed rows, as a failed solve does
            error = f"the case could not be built: {type(exn).__name__}: {exn}"
            log.info("%s: %s", case.name, error)  # its rows say it
        stats.case_s += time.perf_counter() - tick
        stats.case_cpu_s += time.process_time() - cpu
        arrays = CaseArrays(case, chunk.legs, stances)
        rows = np.arange(case.n)
        cells = []
        for cell in chunk.cells:
            u, unit = unit, unit + 1
            if chunk.only is not None:
                if chunk.only[0] != u:
                    continue
                rows = np.array([chunk.only[1]], dtype=np.int64)
            keys = cell_keys(chunk.study, case, cell)
            if stances is None:
                cells.append(CellRows(keys, failed=dict.fromkeys(rows.tolist(), error)))
                continue
            failed = {s: reason for c, s, reason in chunk.failed if c == u}
            batch = u not in chunk.isolate and not failed and len(rows) > 1
            tick, cpu = time.perf_counter(), time.process_time()
            solved, sols = _solve_cell(u, cell, stances, rows, batch, failed, heartbeat,
                                       time_limit_s)
            stats.solve_s += time.perf_counter() - tick
            stats.solve_cpu_s += time.process_time() - cpu
            sets = (*chunk.column_sets, *(c for c in case.columns
                                          if c not in chunk.column_sets))
            values = (compute_columns(sets, [stances[i] for i in solved], sols,
                                      cell.variant, chunk.legs)
                      if sets and sols is not None else None)
            cells.append(CellRows(keys, sols, solved, failed, values))
        if cells:
            blocks.append(case_block(arrays, rows, cells, extra))
    table = to_table(blocks, chunk.columns)
    stats.rows_s = time.perf_counter() - start - stats.case_s - stats.solve_s
    return table, stats


def cell_keys(study: str, case: CaseSource, cell: Cell) -> dict[str, Any]:
    """The constant columns of a cell's rows (keys and ``solver_version``)."""
    v = cell.variant
    return {"study": study, "case": case.name, "robot": case.robot,
            "terrain": case.terrain, "seed": case.seed, "gait": case.gait,
            "method": v.method, "friction": v.friction, "norm": v.norm, "solver": v.solver,
            "settings": v.settings, "repeat": cell.repeat,
            "solver_version": solver_version(v.solver)}


def _solve_cell(unit: int, cell: Cell, stances: Sequence[Stance], rows: np.ndarray,
                batch: bool, failed: dict[int, str], heartbeat: Heartbeat | None,
                limit: float | None) -> tuple[np.ndarray, Solutions | None]:
    """Solve a cell's stances ``rows``: one batch, or one stance at a time on failure.

    Adds to ``failed`` the stances that raised or ran past the limit; returns the
    solved stances and their answers.
    """
    v = cell.variant

    def solve(indices: Sequence[int]) -> Solutions:
        return solve_many([stances[i] for i in indices], v.method, friction=v.friction,
                          solver=v.route, **v.solve_options())

    reset_caches()
    if batch:
        if heartbeat:
            heartbeat(unit, -1)
        try:
            return rows, _call(lambda: solve(rows.tolist()), limit)
        except TimeLimitExceeded:
            log.info("%s: the batch ran past %g s; solving one stance at a time", v, limit)
        except Exception as exn:
            log.info("%s: the batch raised %s; solving one stance at a time", v,
                     type(exn).__name__)
        reset_caches()
    answers = []
    for i in rows.tolist():
        if i in failed:
            continue
        if heartbeat:
            heartbeat(unit, i)
        try:
            answers.append((i, _call(partial(solve, [i]), limit)[0]))
        except TimeLimitExceeded:
            failed[i] = (f"time limit of {limit:g} s exceeded; the solve thread was "
                         "abandoned on its Dask worker")
            reset_caches()
        except Exception as exn:
            failed[i] = f"{type(exn).__name__}: {exn}"
        if i in failed:
            log.info("%s stance %d: %s", v, i, failed[i])  # the row says it
    if not answers:
        return np.zeros(0, dtype=np.int64), None
    solved = np.array([i for i, _ in answers], dtype=np.int64)
    sols = Solutions.from_solutions(v.method, v.friction, [s for _, s in answers],
                                    [stances[i].n for i in solved])
    return solved, sols


def _call(fn: Callable[[], T], limit: float | None) -> T:
    """``fn()``, in a thread joined with ``limit`` seconds when there is a limit."""
    if limit is None:
        return fn()
    box: dict[str, Any] = {}

    def target() -> None:
        try:
            box["value"] = fn()
        except BaseException as exn:
            box["error"] = exn

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(limit)
    if thread.is_alive():
        raise TimeLimitExceeded
    if "error" in box:
        raise box["error"]
    return box["value"]  # type: ignore[no-any-return]


@cache
def solver_version(route: str) -> str:
    """Version of the back-end behind a solver route (``""`` for closed forms).

    Solver ``"default"`` (the routes forcedist chooses by problem size) gives
    forcedist's own version: the ``route`` column names the back-end of each row.
    """
    if not route:
        return ""
    if route == DEFAULT_SOLVER:
        from forcedist import __version__

        return f"forcedist {__version__}"
    try:
        from forcedist.solvers import get_route

        version = getattr(get_route(route), "version", None)
        if isinstance(version, str) and version:
            return version
    except Exception:  # a route the registry does not know: fall back to the package
        pass
    backend = route.split(":")[-1]
    package = "scipy" if route.startswith("scipy:") else _PACKAGES.get(backend, backend)
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return ""
