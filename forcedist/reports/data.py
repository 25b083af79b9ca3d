"""The study report's view of the results table: the columns it reads and the rows it shows.

The report renders from the results dataset alone (read through
:func:`forcedist.studies.load`, column-pruned) and its ``meta.json`` sidecar.
:func:`load_report_data` reads the *core* columns of every row (keys, status,
metrics, times: strings as categories, so that a table of 10^6 rows stays
small), and derives two flags per row from the ``extras`` JSON, read in
batches and never held: ``certified`` (the answer carries forcedist's own
certificate) and ``tie_break`` (a tie-break solve ran).  The per-leg columns
(``fx.L`` ... ``eps.L``) are read only for the rows a section draws or compares
(:meth:`ReportData.rows`), with the filter pushed down to the Parquet reader.

Which rows each section shows, for each *variant* (method, friction model, norm):

- one settings profile: ``default`` when the study has it, else the first name;
- the first repetition (timing tables use every repetition);
- one *reference solver* per variant: the solver with the most verified
  answers, ties broken by :data:`REFERENCE_SOLVERS` and then by name.  LP
  studies use the tie-break, so per-leg forces do not depend on it.
"""

from __future__ import annotations

import gc
import logging
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.dataset as ds

from forcedist.errors import InputError

log = logging.getLogger(__name__)

#: Key columns the report reads (``study`` and ``gait`` are in the case's name).
KEY_COLUMNS = (
    "case", "robot", "terrain", "seed", "stance_id", "t", "event", "event_leg", "n_support",
    "method", "friction", "norm", "solver", "settings", "repeat",
)
#: Value columns the report reads for every row.
VALUE_COLUMNS = ("load", "status", "verified", "objective", "max_force",
                 "max_friction_ratio", "build_time_s", "solve_time_s")
#: Columns read for the reference rows only (the rows drawn and compared), not held for
#: every row: a time, a seed, two metrics (32 MB of a 10^6-row table).
LATE_COLUMNS = ("t", "seed", "max_force", "max_friction_ratio")
#: The columns held for every row.
CORE_COLUMNS = tuple(c for c in (*KEY_COLUMNS, *VALUE_COLUMNS) if c not in LATE_COLUMNS)
#: Core columns read as categories.
CATEGORIES = ("case", "robot", "terrain", "event", "event_leg", "method", "friction", "norm",
              "solver", "settings", "status")
#: The per-leg quantities (``fx.L`` ...), read only for the rows drawn or compared.
LEG_PREFIXES = ("fx.", "fy.", "fz.", "fn.", "eps.")
#: The ``region`` column set (the study's first case only; other rows NaN, "", -1, False).
REGION_COLUMNS = ("region_status", "region_area_m2", "region_outer_area_m2", "com_margin_m",
                  "region_solves", "region_converged")
#: Substrings of ``extras`` that mark an answer certified by forcedist (docs/solvers.md):
#: a native certificate or the reliable route's dual bound (``certified_by``), the
#: bisection bracket of min-friction-angle, the stability verdict's proof of (e).
CERTIFICATE_MARKS = ('"certified_by": ', '"bracket_certified": true', '"verdict_proof": ')
#: The substring of ``extras`` that says a tie-break solve ran.
TIE_BREAK_MARK = '"tie_break": {'
#: Integer columns held as int32 (a seed, a stance index, a count, a repetition).
SMALL_INTS = ("seed", "stance_id", "n_support", "repeat")
#: Rows read per batch when streaming a column (extras, forces).
BATCH_ROWS = 16384
#: Preferred reference solvers among those with the most verified answers.
REFERENCE_SOLVERS = ("highs", "clarabel", "scipy:highs")
STATUS_ORDER = ("optimal", "infeasible", "unbounded", "inaccurate", "error")
#: The paper's methods (a)-(f) by formulation name (Kumar & Waldron 1990, section 6).
PAPER_SCHEMES = {"equilibrating": "a", "interaction-lp": "b", "min-max-force": "c",
                 "max-margin": "d", "feasibility": "e", "variable-compliance": "f"}
#: The robot the paper's numbers are about: its claims and captions quote them only for it.
PAPER_ROBOT = "asv"

#: What the paper's text reports of its Fig. 4, per method (see docs/paper-reading.md).
PAPER_FIG4 = {
    "a": "peak leg load 40 % of the peak load (leg 2); epsilon up to almost 0.6 "
         "(legs 2, 4, 5)",
    "b": "interaction forces under 20 % of the largest equilibrating force; friction "
         "constraints easily met",
    "c": "peak force under 35 % of the weight; solutions on the side constraints "
         "(epsilon 0.48)",
    "d": "epsilon at most about 0.36; peak force about 50 % of the weight",
    "e": "any feasible solution; about half the time of the other LPs",
    "f": "identical to (a) on even terrain; on uneven terrain legs 2 and 5 unload, "
         "legs 1 and 6 take more",
}

Progress = Callable[[str], None]


def _memory_pool() -> pa.MemoryPool:
    """The Arrow memory pool of the report's reads: jemalloc returning freed pages at once.

    The default pool (mimalloc) and the C library's allocator kept 80-140 MB of a
    10^6-row scan resident after its batches were freed; jemalloc with no decay
    kept none.  The C library's allocator where this pyarrow has no jemalloc.
    """
    try:
        pool = pa.jemalloc_memory_pool()
        pa.jemalloc_set_decay_ms(0)
    except (NotImplementedError, pa.ArrowNotImplementedError):
        return pa.system_memory_pool()
    return pool


_POOL = _memory_pool()


def _quiet(_: str) -> None:
    """A progress callback that says nothing."""


def release_memory() -> None:
    """Give freed memory back to the system between the report's steps.

    The report's steps free what they allocate, but the allocators keep the pages
    (glibc's heap, Arrow's pool): between steps, their peaks added up.  Arrow's
    pool is asked to release its unused memory and, on glibc, ``malloc_trim``.
    """
    gc.collect()  # pandas objects hold cycles: what they keep is freed now
    _POOL.release_unused()
    pa.default_memory_pool().release_unused()
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass  # not glibc: nothing to trim


def variant_label(method: str, friction: str, norm: str) -> str:
    """A variant's name in the report, e.g. ``min-max-force / pyramid / inf-norm``."""
    parts = [method] + ([friction] if friction else []) + ([f"{norm}-norm"] if norm else [])
    return " / ".join(parts)


def variant_order(variant: str) -> tuple[str, str]:
    """Sort key of variants: the paper's methods (a)-(f) first, then by name."""
    method = variant.split(" / ")[0]
    return (PAPER_SCHEMES.get(method, "z"), variant)


def method_order(method: str) -> tuple[str, str]:
    """Sort key of methods: (a)-(f) first, then by name."""
    return (PAPER_SCHEMES.get(method, "z"), method)


def scheme_label(variant: str) -> str:
    """``(c) min-max-force / pyramid / inf-norm`` for a paper method, else the variant."""
    letter = PAPER_SCHEMES.get(variant.split(" / ")[0])
    return f"({letter}) {variant}" if letter else variant


def norm_label(norm: str) -> str:
    """A norm for a table cell: ``inf``, ``1``, ``2``, or ``-`` (the method has no norm)."""
    return norm or "-"


@dataclass
class ReportData:
    """What the report reads of a study: the core table, the folder for the rest, the metadata.

    Attributes
    ----------
    folder
        The study folder (its dataset is read again, filtered, for per-leg columns).
    table
        One row per solve: :data:`KEY_COLUMNS`, :data:`VALUE_COLUMNS` (strings
        as categories), ``variant``, ``certified`` and ``tie_break`` (bool).
    meta
        ``meta.json`` (``{}`` when missing).
    legs
        Leg names in the table's column order (from the ``fn.L`` columns).
    columns
        Every column the dataset has.
    frame
        A table held in memory instead of a folder (tests, :func:`from_frame`).
    """

    folder: Path | None
    table: pd.DataFrame
    meta: dict[str, Any]
    legs: list[str]
    columns: list[str]
    frame: pd.DataFrame | None = None
    _settings: str | None = field(default=None, repr=False)
    _reference: dict[str, str] | None = field(default=None, repr=False)
    _shown: pd.DataFrame | None = field(default=None, repr=False)
    _ref: pd.DataFrame | None = field(default=None, repr=False)
    _timed: pd.DataFrame | None = field(default=None, repr=False)

    @property
    def settings(self) -> str:
        """The settings profile the report shows: ``default`` if run, else the first name."""
        if self._settings is None:
            names = sorted(str(s) for s in self.table["settings"].unique())
            self._settings = "default" if "default" in names else (names[0] if names else "")
        return self._settings

    @property
    def shown(self) -> pd.DataFrame:
        """The rows at the chosen settings and the first repetition (no copy if that is all)."""
        if self._shown is None:
            self._shown = self._select(first_repeat=True)
        return self._shown

    @property
    def timed(self) -> pd.DataFrame:
        """The rows at the chosen settings, every repetition (no copy if that is all)."""
        if self._timed is None:
            self._timed = self._select(first_repeat=False)
        return self._timed

    def _select(self, *, first_repeat: bool) -> pd.DataFrame:
        t = self.table
        mask = (t["settings"] == self.settings).to_numpy().copy()
        if first_repeat and len(t):
            repeat = t["repeat"].to_numpy()
            mask &= repeat == repeat[mask].min() if mask.any() else mask
        return t if mask.all() else t[mask]

    @property
    def reference(self) -> dict[str, str]:
        """The reference solver of each variant (most verified answers, then preference)."""
        if self._reference is None:
            self._reference = reference_solvers(self.shown)
        return self._reference

    def reference_rows(self, *, all_repeats: bool = False) -> pd.DataFrame:
        """The rows of every variant's reference solver at the chosen settings.

        The first repetition (cached), with :data:`LATE_COLUMNS` read for them,
        sorted by case, variant, time and stance index; or, ``all_repeats``, every
        repetition's core rows (for times: medians, maxima, means), in the table's order
        and not copied when every row is a reference solver's (a study of one route per
        variant: a copy of a million rows is about 100 MB).
        """
        if all_repeats:
            return _masked(self.timed, solver_mask(self.timed, self.reference))
        if self._ref is None:
            rows = self.shown
            rows = _masked(rows, solver_mask(rows, self.reference))
            rows = rows.join(self.take(LATE_COLUMNS, rows))
            self._ref = rows.sort_values(["case", "variant", "t", "stance_id"], kind="stable")
        return self._ref

    def release(self) -> None:
        """Let the table go (the report keeps what it computed): its memory is freed."""
        self.table = self.table.iloc[:0].copy()  # a copy: a slice would keep the arrays
        self.frame = None if self.frame is None else self.frame.iloc[:0].copy()
        self._shown = self._timed = self._ref = None

    def has(self, column: str) -> bool:
        """True when the dataset has ``column``."""
        return column in self.columns

    def stream(self, columns: Sequence[str], positions: np.ndarray
               ) -> Iterator[tuple[np.ndarray, dict[str, np.ndarray]]]:
        """Some columns of the rows at ``positions`` (row numbers of :attr:`table`), in batches.

        Yields ``(positions in this batch, {column: values})``.  The dataset is read
        in its own order, a batch at a time, only these columns (through
        :func:`forcedist.studies.load`): the rows of one section, never the table.
        """
        positions = np.asarray(positions, dtype=np.int64)
        wanted = list(dict.fromkeys(columns))
        if self.frame is not None:
            sub = self.frame.iloc[positions]
            yield positions, {c: sub[c].to_numpy() for c in wanted}
            return
        if not len(positions) or not wanted:
            return
        offset = 0
        for batch in _scan(self.folder, wanted):
            n = batch.num_rows
            lo, hi = np.searchsorted(positions, [offset, offset + n])
            if hi > lo:
                local = pa.array(positions[lo:hi] - offset)
                taken = batch.take(local)
                yield positions[lo:hi], {c: taken.column(c).to_numpy(zero_copy_only=False)
                                         for c in wanted}
            offset += n
            if offset > positions[-1]:
                break

    def take(self, columns: Sequence[str], rows: pd.DataFrame | np.ndarray) -> pd.DataFrame:
        """Some columns of some rows (a part of :attr:`table`, or row numbers), read now.

        The frame's index is the row numbers; pass a part of :attr:`table` to get its
        columns beside these (``rows.join(data.take(columns, rows))``).
        """
        positions = (rows.index.to_numpy() if isinstance(rows, pd.DataFrame)
                     else np.asarray(rows)).astype(np.int64)
        order = np.argsort(positions, kind="stable")
        positions = positions[order]
        wanted = list(dict.fromkeys(columns))
        # filled batch by batch into arrays of the final size: no list of batches and
        # concatenation (twice the columns' memory, 10^6 rows)
        data: dict[str, np.ndarray] = {}
        at = 0
        for where, values in self.stream(wanted, positions):
            for c in wanted:
                if c not in data:
                    data[c] = np.empty(len(positions), dtype=values[c].dtype)
                elif values[c].dtype != data[c].dtype:  # a later batch with nulls (float)
                    data[c] = data[c].astype(np.result_type(data[c].dtype, values[c].dtype))
                data[c][at: at + len(where)] = values[c]
            at += len(where)
        if not data:  # no rows asked for
            data = {c: np.zeros(0) for c in wanted}
        release_memory()  # the batches read: their buffers back before the next step
        return pd.DataFrame(data, index=pd.Index(positions))

    def leg_columns(self, prefixes: Iterable[str] = LEG_PREFIXES) -> list[str]:
        """The per-leg columns with these prefixes, in table order."""
        return [f"{p}{leg}" for leg in self.legs for p in prefixes]


def _marks(extras: pa.ChunkedArray | pa.Array, marks: Sequence[str]) -> np.ndarray:
    """True where an ``extras`` JSON text holds one of ``marks``."""
    found = np.zeros(len(extras), dtype=bool)
    for mark in marks:
        found |= pc.match_substring(extras, mark).to_numpy(zero_copy_only=False)
    return found


def load_report_data(results_dir: str | Path, progress: Progress = _quiet) -> ReportData:
    """Read a study's core table (column-pruned) and its ``meta.json``.

    Raises
    ------
    InputError
        When the folder holds no results table or the table lacks a column.
    """
    from forcedist.studies.reader import load, read_meta

    folder = Path(results_dir)
    try:
        dataset = load(folder, lazy="arrow")
    except InputError:
        if not (folder / "results.csv").is_file():
            raise InputError(f"{folder}: no results.parquet, results dataset or results.csv "
                             "(run forcedist study)") from None
        return from_frame(load(folder), read_meta(folder))
    names = list(dataset.schema.names)
    _check_columns(folder, names)
    core = list(CORE_COLUMNS)
    extras = ["extras"] if "extras" in names else []
    rows = dataset.count_rows()
    progress(f"loading {rows:,} rows ({len(core)} columns, extras streamed for "
             "certificates)...")
    # extras first, on its own (the largest column: its buffers are freed before the
    # core columns take their room), then the core columns, a batch at a time
    certified = np.zeros(rows, dtype=bool)
    tie_break = np.zeros(rows, dtype=bool)
    offset = 0
    for batch in _scan(folder, extras):
        n = batch.num_rows
        text = batch.column(0)
        certified[offset:offset + n] = _marks(text, CERTIFICATE_MARKS)
        tie_break[offset:offset + n] = _marks(text, (TIE_BREAK_MARK,))
        offset += n
    _POOL.release_unused()
    table = _read_columns(folder, dataset.schema, core, rows)
    table["certified"] = certified[:len(table)]
    table["tie_break"] = tie_break[:len(table)]
    return _finish(ReportData(folder, table, read_meta(folder), _legs(names), names))


def read_columns(results_dir: str | Path, columns: Sequence[str]) -> pd.DataFrame:
    """Some columns of a study's dataset as the report holds them: read a batch at a
    time, numbers in place, strings as (sorted) categories; Arrow's buffers given back."""
    from forcedist.studies.reader import load

    dataset = load(results_dir, lazy="arrow")
    return _read_columns(Path(results_dir), dataset.schema, columns, dataset.count_rows())


def _read_columns(folder: Path, schema: pa.Schema, columns: Sequence[str],
                  rows: int) -> pd.DataFrame:
    builder = _Builder(rows, schema, columns)
    offset = 0
    for batch in _scan(folder, columns):
        builder.add(batch, offset)
        offset += batch.num_rows
    table = builder.frame(offset)
    _POOL.release_unused()
    return table


def _scan(folder: Path | None, columns: Sequence[str]) -> Iterator[pa.RecordBatch]:
    """The dataset's batches, these columns only, in the dataset's order, one at a time."""
    from forcedist.studies.reader import load

    assert folder is not None
    if not columns:
        return
    dataset = load(folder, columns=list(columns), lazy="arrow")
    options = ds.ParquetFragmentScanOptions(pre_buffer=False)
    yield from dataset.to_batches(columns=list(columns), batch_size=BATCH_ROWS,
                                  batch_readahead=0, fragment_readahead=0, use_threads=False,
                                  fragment_scan_options=options, memory_pool=_POOL)


class _Builder:
    """Columns filled batch by batch: numbers in place, strings as category codes."""

    def __init__(self, rows: int, schema: pa.Schema, columns: Sequence[str]) -> None:
        self.columns = list(columns)
        self.strings = {c for c in columns
                        if pa.types.is_string(schema.field(c).type)
                        or pa.types.is_large_string(schema.field(c).type)}
        self.values: dict[str, np.ndarray] = {}
        self.lookup: dict[str, dict[str, int]] = {c: {} for c in self.strings}
        for c in columns:
            if c in self.strings:
                self.values[c] = np.zeros(rows, dtype=np.int16)
            elif c in SMALL_INTS:
                self.values[c] = np.zeros(rows, dtype=np.int32)
            else:
                self.values[c] = np.zeros(rows, dtype=schema.field(c).type.to_pandas_dtype())

    def add(self, batch: pa.RecordBatch, offset: int) -> None:
        n = batch.num_rows
        for c in self.columns:
            column = batch.column(batch.schema.get_field_index(c))
            if c in self.strings:
                encoded = pc.dictionary_encode(column, memory_pool=_POOL)
                lookup = self.lookup[c]
                codes = np.array([lookup.setdefault(v, len(lookup)) for v in
                                  encoded.dictionary.to_pylist()], dtype=np.int64)
                if len(lookup) > np.iinfo(self.values[c].dtype).max:
                    self.values[c] = self.values[c].astype(np.int64)
                self.values[c][offset:offset + n] = codes[
                    encoded.indices.to_numpy(zero_copy_only=False)]
            else:
                self.values[c][offset:offset + n] = column.to_numpy(zero_copy_only=False)

    def frame(self, rows: int) -> pd.DataFrame:
        out: dict[str, Any] = {}
        for c in self.columns:
            if c in self.strings:  # categories sorted: the same table in any order, alike
                names = sorted(self.lookup[c])
                rank = np.empty(len(names), dtype=np.int64)
                rank[[self.lookup[c][n] for n in names]] = np.arange(len(names))
                out[c] = pd.Categorical.from_codes(rank[self.values[c][:rows]],
                                                   dtype=pd.CategoricalDtype(names))
            else:
                out[c] = self.values[c][:rows]
            del self.values[c]
        return pd.DataFrame(out, copy=False)


def from_frame(frame: pd.DataFrame, meta: dict[str, Any] | None = None) -> ReportData:
    """A :class:`ReportData` of a whole table held in memory (a CSV, a test's frame)."""
    _check_columns(Path("<table>"), list(frame.columns))
    frame = frame.reset_index(drop=True)
    core = frame[list(CORE_COLUMNS)].copy()
    for col in CATEGORIES:
        core[col] = core[col].fillna("").astype(str).astype("category")
    extras = (frame["extras"].fillna("").astype(str) if "extras" in frame
              else pd.Series("", index=frame.index))
    core["certified"] = np.zeros(len(core), dtype=bool)
    for mark in CERTIFICATE_MARKS:
        core["certified"] |= extras.str.contains(mark, regex=False).to_numpy()
    core["tie_break"] = extras.str.contains(TIE_BREAK_MARK, regex=False).to_numpy()
    full = frame.copy()
    for col in CATEGORIES:
        full[col] = full[col].fillna("").astype(str)
    return _finish(ReportData(None, core, meta or {}, _legs(list(frame.columns)),
                              list(frame.columns), frame=full))


def _check_columns(folder: Path, names: list[str]) -> None:
    missing = [c for c in (*KEY_COLUMNS, *VALUE_COLUMNS) if c not in names]
    if missing:
        raise InputError(f"{folder}: results table lacks columns {', '.join(missing)}")


def _legs(names: Sequence[str]) -> list[str]:
    return [c[3:] for c in names if c.startswith("fn.")]


def _finish(data: ReportData) -> ReportData:
    """Types and the ``variant`` column of a freshly read table."""
    t = data.table
    t["verified"] = t["verified"].fillna(False).astype(bool)
    t["certified"] &= (t["status"] == "optimal").to_numpy()
    t["variant"] = _variant_labels(t)
    return data


def _variant_labels(t: pd.DataFrame) -> pd.Categorical:
    """The variant label of every row, by the codes of the (method, friction, norm) groups."""
    if t.empty:
        return pd.Categorical([], categories=[])
    parts = [t[c].cat for c in ("method", "friction", "norm")]
    combined = ((parts[0].codes.to_numpy().astype(np.int64) * len(parts[1].categories)
                 + parts[1].codes.to_numpy()) * len(parts[2].categories)
                + parts[2].codes.to_numpy())
    codes, uniques = pd.factorize(combined)
    del combined
    names = []
    for key in uniques:
        rest, n = divmod(int(key), len(parts[2].categories))
        m, f = divmod(rest, len(parts[1].categories))
        names.append(variant_label(str(parts[0].categories[m]), str(parts[1].categories[f]),
                                   str(parts[2].categories[n])))
    ordered = sorted(set(names))
    position = {name: i for i, name in enumerate(ordered)}
    lookup = np.array([position[name] for name in names], dtype=np.int32)
    return pd.Categorical.from_codes(  # type: ignore[return-value]
        lookup[codes], dtype=pd.CategoricalDtype(ordered))


@dataclass(frozen=True)
class Groups:
    """Rows grouped by categorical columns through their codes (no pandas groupby).

    A pandas groupby of 10^6 rows on two categories allocated 60 MB of keys; this
    holds one int64 key per row (``key``: the mixed-radix number of the codes) and
    aggregates with :func:`numpy.bincount` over every combination of categories.
    """

    columns: tuple[str, ...]
    categories: tuple[tuple[str, ...], ...]
    key: np.ndarray

    @classmethod
    def of(cls, rows: pd.DataFrame, columns: Sequence[str]) -> Groups:
        """The groups of ``rows`` by these categorical columns."""
        cats = tuple(tuple(str(c) for c in rows[col].cat.categories) for col in columns)
        size = int(np.prod([max(1, len(c)) for c in cats]))
        key: np.ndarray = np.zeros(len(rows), dtype=np.int32 if size < 2**31 else np.int64)
        for col, names in zip(columns, cats, strict=True):
            key = key * max(1, len(names)) + rows[col].cat.codes.to_numpy()
        return cls(tuple(columns), cats, key)

    @property
    def size(self) -> int:
        """The number of combinations of categories."""
        return int(np.prod([max(1, len(c)) for c in self.categories]))

    def names(self, code: int) -> tuple[str, ...]:
        """The category names of a combination."""
        out = []
        for names in reversed(self.categories):
            code, at = divmod(code, max(1, len(names)))
            out.append(names[at] if names else "")
        return tuple(reversed(out))

    def count(self, mask: np.ndarray | None = None) -> np.ndarray:
        """Rows per combination (those where ``mask``)."""
        key = self.key if mask is None else self.key[mask]
        return np.bincount(key, minlength=self.size)

    def sum(self, values: np.ndarray) -> np.ndarray:
        """The sum of ``values`` per combination."""
        return np.bincount(self.key, weights=np.asarray(values, dtype=float),
                           minlength=self.size)

    def reduce(self, values: np.ndarray, how: str) -> np.ndarray:
        """``max`` or ``median`` of ``values`` per combination (NaN where none or all NaN)."""
        values = np.asarray(values, dtype=float)
        ok = np.flatnonzero(~np.isnan(values))
        order = ok[np.lexsort((values[ok], self.key[ok]))]
        keys = self.key[order]
        out = np.full(self.size, np.nan)
        if not len(order):
            return out
        starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
        ends = np.r_[starts[1:], len(order)]
        ordered = values[order]
        if how == "max":
            out[keys[starts]] = ordered[ends - 1]
        else:  # the median: the middle value, or the mean of the two middle ones
            lo, hi = starts + (ends - starts - 1) // 2, starts + (ends - starts) // 2
            out[keys[starts]] = 0.5 * (ordered[lo] + ordered[hi])
        return out

    def present(self, mask: np.ndarray | None = None) -> list[int]:
        """The combinations that have rows, in code order."""
        return [int(k) for k in np.flatnonzero(self.count(mask))]


def solver_mask(rows: pd.DataFrame, solvers: dict[str, str]) -> np.ndarray:
    """True where a row's solver is ``solvers[its variant]`` (by category codes: no strings)."""
    variants = rows["variant"].cat
    names = {str(s): i for i, s in enumerate(rows["solver"].cat.categories)}
    wanted = np.array([names.get(solvers.get(str(v), "\0"), -2)
                       for v in variants.categories], dtype=np.int64)
    codes = variants.codes.to_numpy()
    return (codes >= 0) & (rows["solver"].cat.codes.to_numpy()
                           == np.where(codes >= 0, wanted[codes], -3))


def reference_solvers(rows: pd.DataFrame) -> dict[str, str]:
    """The reference solver of each variant (most verified answers, then preference)."""
    groups = Groups.of(rows, ("variant", "solver"))
    verified = groups.sum(rows["verified"].to_numpy())
    best: dict[str, tuple[float, int, str]] = {}
    for code in groups.present():
        variant, solver = groups.names(code)
        pref = (REFERENCE_SOLVERS.index(solver) if solver in REFERENCE_SOLVERS
                else len(REFERENCE_SOLVERS))
        rank = (-float(verified[code]), pref, solver)
        if variant not in best or rank < best[variant]:
            best[variant] = rank
    return {variant: rank[2] for variant, rank in best.items()}


def peak_loads(table: pd.DataFrame) -> dict[str, float]:
    """Peak load of each case: max(load) over its stances (the Fig. 4 normalisation)."""
    groups = Groups.of(table, ("case",))
    peak = np.full(groups.size, -np.inf)
    np.maximum.at(peak, groups.key, table["load"].to_numpy(dtype=float))
    return {groups.names(c)[0]: float(peak[c]) for c in groups.present()}


def case_order(table: pd.DataFrame) -> list[str]:
    """The cases, uneven terrain first (the paper's Fig. 4 is its rough walk), then by name."""
    first = table.drop_duplicates("case")[["case", "terrain"]]
    return [str(c) for c, _ in sorted(((str(c), str(t)) for c, t in
                                       first.itertuples(index=False)),
                                      key=lambda ct: (ct[1] == "flat", ct[0]))]


def has_forces(rows: pd.DataFrame) -> np.ndarray:
    """True where a row carries forces (its metrics are not NaN)."""
    return rows["max_force"].notna().to_numpy()


def fmt(value: Any, digits: int = 3) -> str:
    """A number for a table cell: ``digits`` significant digits, ``-`` when missing."""
    if value is None or isinstance(value, str):
        return value or "-"
    x = float(value)
    if not math.isfinite(x):
        return "-"
    if x == 0.0:
        return "0"
    if 1e-3 <= abs(x) < 1e6:
        decimals = max(0, digits - 1 - math.floor(math.log10(abs(x))))
        return f"{x:.{decimals}f}"
    return f"{x:.{digits - 1}e}"


def pct(value: Any, digits: int = 3) -> str:
    """A fraction as a percentage for a table cell (``-`` when missing)."""
    if value is None or not math.isfinite(float(value)):
        return "-"
    x = 100.0 * float(value)
    if x == 100.0:
        return "100"
    text = fmt(x, digits)
    return ">99.9" if float(text) >= 100.0 else text  # never 100 unless every row


def _masked(rows: pd.DataFrame, mask: np.ndarray | pd.Series) -> pd.DataFrame:
    """``rows[mask]``, or ``rows`` itself (no copy) when the mask keeps every row."""
    keep = np.asarray(mask, dtype=bool)
    return rows if keep.all() else rows[keep]
