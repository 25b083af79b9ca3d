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

import logging
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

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
#: Rows read per batch when streaming a column (extras, forces).
BATCH_ROWS = 131_072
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


def _quiet(_: str) -> None:
    """A progress callback that says nothing."""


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

    @property
    def settings(self) -> str:
        """The settings profile the report shows: ``default`` if run, else the first name."""
        if self._settings is None:
            names = sorted(str(s) for s in self.table["settings"].unique())
            self._settings = "default" if "default" in names else (names[0] if names else "")
        return self._settings

    @property
    def shown(self) -> pd.DataFrame:
        """The rows at the chosen settings and the first repetition."""
        t = self.table
        rows = t[t["settings"] == self.settings]
        return rows[rows["repeat"] == rows["repeat"].min()] if len(rows) else rows

    @property
    def reference(self) -> dict[str, str]:
        """The reference solver of each variant (most verified answers, then preference)."""
        if self._reference is None:
            self._reference = reference_solvers(self.shown)
        return self._reference

    def reference_rows(self, *, all_repeats: bool = False) -> pd.DataFrame:
        """The core rows of every variant's reference solver at the chosen settings.

        Sorted by case, variant, time and stance index.
        """
        t = self.table
        rows = t[t["settings"] == self.settings] if all_repeats else self.shown
        ref = rows["variant"].map(self.reference).astype(str).to_numpy()
        keep = rows["solver"].astype(str).to_numpy() == ref
        return rows[keep].sort_values(["case", "variant", "t", "stance_id"], kind="stable")

    def has(self, column: str) -> bool:
        """True when the dataset has ``column``."""
        return column in self.columns

    def rows(self, columns: Sequence[str], filters: Any) -> pd.DataFrame:
        """Some columns of the rows that match ``filters`` (a pyarrow expression).

        Read from the dataset with the filter pushed down (only the matching
        row groups and these columns), categories for the core strings.
        """
        wanted = list(dict.fromkeys(columns))
        if self.frame is not None:
            return _filter_frame(self.frame, wanted, filters)
        from forcedist.studies.reader import load

        assert self.folder is not None
        # the filter may name any key column; the scanner reads only the columns that the
        # projection and the filter use
        usable = [c for c in (*KEY_COLUMNS, "status", "region_status") if c in self.columns]
        dataset = load(self.folder, columns=list(dict.fromkeys([*wanted, *usable])),
                       lazy="arrow")
        table = dataset.to_table(columns=wanted, filter=filters)
        return _to_pandas(table)

    def leg_columns(self, prefixes: Iterable[str] = LEG_PREFIXES) -> list[str]:
        """The per-leg columns with these prefixes, in table order."""
        return [f"{p}{leg}" for leg in self.legs for p in prefixes]


def _filter_frame(frame: pd.DataFrame, columns: list[str], filters: Any) -> pd.DataFrame:
    """``frame``'s rows that match a pyarrow expression, some columns."""
    table = pa.Table.from_pandas(frame, preserve_index=False)
    return _to_pandas(ds.dataset(table).to_table(columns=columns, filter=filters))


def _encode(batch: pa.RecordBatch | pa.Table) -> pa.Table:
    """The batch with the core string columns dictionary-encoded (pandas categories)."""
    table = pa.Table.from_batches([batch]) if isinstance(batch, pa.RecordBatch) else batch
    for name in CATEGORIES:
        i = table.schema.get_field_index(name)
        if i >= 0 and (pa.types.is_string(table.schema.field(i).type)
                       or pa.types.is_large_string(table.schema.field(i).type)):
            table = table.set_column(i, name, pc.dictionary_encode(table.column(i)))
    return table


def _to_pandas(table: pa.Table) -> pd.DataFrame:
    """A pandas frame of an Arrow table: core strings as categories, the rest as declared."""
    table = _encode(table).unify_dictionaries()
    frame = table.to_pandas(self_destruct=True)
    for name in CATEGORIES:
        if name in frame and not isinstance(frame[name].dtype, pd.CategoricalDtype):
            frame[name] = frame[name].astype("category")
    return frame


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
    core = [*KEY_COLUMNS, *VALUE_COLUMNS]
    extras = ["extras"] if "extras" in names else []
    rows = dataset.count_rows()
    progress(f"loading {rows:,} rows ({len(core)} columns, extras streamed for "
             "certificates)...")
    pieces, certified, tie_break = [], [], []
    lazy = load(folder, columns=[*core, *extras], lazy="arrow")
    for batch in lazy.to_batches(columns=[*core, *extras], batch_size=BATCH_ROWS):
        if extras:
            text = batch.column(batch.schema.get_field_index("extras"))
            certified.append(_marks(text, CERTIFICATE_MARKS))
            tie_break.append(_marks(text, (TIE_BREAK_MARK,)))
            batch = batch.select(core)
        pieces.append(_encode(batch))
    if pieces:
        table = _to_pandas(pa.concat_tables(pieces))
    else:
        table = pd.DataFrame({c: pd.Series(dtype="float64") for c in core})
    del pieces
    empty = np.zeros(len(table), dtype=bool)
    table["certified"] = np.concatenate(certified) if certified else empty
    table["tie_break"] = np.concatenate(tie_break) if tie_break else empty
    return _finish(ReportData(folder, table, read_meta(folder), _legs(names), names))


def from_frame(frame: pd.DataFrame, meta: dict[str, Any] | None = None) -> ReportData:
    """A :class:`ReportData` of a whole table held in memory (a CSV, a test's frame)."""
    _check_columns(Path("<table>"), list(frame.columns))
    core = frame[[*KEY_COLUMNS, *VALUE_COLUMNS]].copy()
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
    codes = t.groupby(["method", "friction", "norm"], observed=True, sort=False).ngroup()
    groups = t[["method", "friction", "norm"]].assign(code=codes.to_numpy()).drop_duplicates(
        "code")
    names = {int(c): variant_label(str(m), str(f), str(n))
             for m, f, n, c in groups.itertuples(index=False)}
    ordered = sorted(set(names.values()))
    position = {name: i for i, name in enumerate(ordered)}
    lookup = np.array([position[names[c]] for c in range(len(names))], dtype=np.int32)
    dtype = pd.CategoricalDtype(ordered)
    return pd.Categorical.from_codes(lookup[codes.to_numpy()], dtype=dtype)


def reference_solvers(rows: pd.DataFrame) -> dict[str, str]:
    """The reference solver of each variant (most verified answers, then preference)."""
    counts = rows.groupby(["variant", "solver"], observed=True)["verified"].sum()
    choice: dict[str, str] = {}
    for key, verified in counts.items():
        variant, solver = cast(tuple[Any, Any], key)
        s = str(solver)
        pref = REFERENCE_SOLVERS.index(s) if s in REFERENCE_SOLVERS else len(REFERENCE_SOLVERS)
        rank = (-float(verified), pref, s)
        best = choice.get(str(variant))
        if best is None or rank < _rank(best, counts.loc[(variant, best)]):
            choice[str(variant)] = s
    return choice


def _rank(solver: str, verified: Any) -> tuple[float, int, str]:
    pref = (REFERENCE_SOLVERS.index(solver) if solver in REFERENCE_SOLVERS
            else len(REFERENCE_SOLVERS))
    return (-float(verified), pref, solver)


def peak_loads(table: pd.DataFrame) -> dict[str, float]:
    """Peak load of each case: max(load) over its stances (the Fig. 4 normalisation)."""
    return {str(k): float(v)
            for k, v in table.groupby("case", observed=True)["load"].max().items()}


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
    return fmt(x, digits)
