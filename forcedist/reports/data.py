"""The study report's view of the results table: which rows each section shows.

The report renders from the results table alone (read through
:func:`forcedist.studies.load`, only the columns it shows: no ``extras``) and
its ``meta.json`` sidecar.  This module reads them and picks, for each
*variant* (method, friction model, norm), the rows the figures and the
per-method tables show:

- one settings profile: ``default`` when the study has it, else the first name;
- the first repetition (timing tables use every repetition);
- one *reference solver* per variant: the solver with the most verified
  answers, ties broken by :data:`REFERENCE_SOLVERS` and then by name.  LP
  studies use the tie-break option, so per-leg forces do not depend on it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from forcedist.errors import InputError

#: Columns that identify a row, in the results table's order.
KEY_COLUMNS = (
    "study", "case", "robot", "terrain", "seed", "gait", "stance_id", "t", "event",
    "event_leg", "n_support", "method", "friction", "norm", "solver", "settings", "repeat",
)
#: The value columns the report reads (per-leg columns come on top).
VALUE_COLUMNS = (
    "load", "status", "verified", "objective", "message", "max_force", "sum_force",
    "max_friction_ratio", "min_normal_force", "force_residual", "moment_residual",
    "build_time_s", "solve_time_s",
)
#: The per-leg quantities the report reads (``fx.L`` ...).
LEG_PREFIXES = ("fx.", "fy.", "fz.", "fn.", "eps.")
#: Preferred reference solvers, closed forms ("") first.
REFERENCE_SOLVERS = ("", "clarabel", "highs", "scipy:highs")
STATUS_ORDER = ("optimal", "infeasible", "unbounded", "inaccurate", "error")
#: The paper's methods (a)-(f) by formulation name (Kumar & Waldron 1990, section 6).
PAPER_SCHEMES = {"equilibrating": "a", "interaction-lp": "b", "min-max-force": "c",
                 "max-margin": "d", "feasibility": "e", "variable-compliance": "f"}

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


def variant_order(variant: str) -> tuple[str, str]:
    """Sort key of variants: the paper's methods (a)-(f) first, then by name."""
    method = variant.split(" / ")[0]
    return (PAPER_SCHEMES.get(method, "z"), variant)


def scheme_label(variant: str) -> str:
    """``(c) min-max-force / pyramid / inf-norm`` for a paper method, else the variant."""
    letter = PAPER_SCHEMES.get(variant.split(" / ")[0])
    return f"({letter}) {variant}" if letter else variant


def load_results(results_dir: str | Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a study's results table (the report's columns only) and its ``meta.json``.

    Raises
    ------
    InputError
        When the folder holds no results table or the table lacks a column.
    """
    from forcedist.studies.reader import load, read_meta

    folder = Path(results_dir)
    try:
        names = list(load(folder, lazy="arrow").schema.names)
    except InputError:
        if not (folder / "results.csv").is_file():
            raise InputError(f"{folder}: no results.parquet, results dataset or results.csv "
                             "(run forcedist study)") from None
        names = list(pd.read_csv(folder / "results.csv", nrows=0).columns)
    missing = [c for c in (*KEY_COLUMNS, *VALUE_COLUMNS) if c not in names]
    if missing:
        raise InputError(f"{folder}: results table lacks columns {', '.join(missing)}")
    table = load(folder, columns=[*KEY_COLUMNS, *VALUE_COLUMNS,
                                  *(c for c in names if c.startswith(LEG_PREFIXES))])
    for col in ("friction", "norm", "solver", "event", "event_leg", "message", "settings"):
        table[col] = table[col].fillna("").astype(str)
    table["verified"] = table["verified"].fillna(False).astype(bool)
    return table, read_meta(folder)


def legs(table: pd.DataFrame) -> list[str]:
    """Leg names in the table's column order (from the ``fn.LEG`` columns)."""
    return [c[3:] for c in table.columns if c.startswith("fn.")]


def case_legs(rows: pd.DataFrame) -> list[str]:
    """Legs of one case: those with a normal force in at least one of its rows."""
    return [leg for leg in legs(rows) if rows[f"fn.{leg}"].notna().any()]


def variant_label(method: str, friction: str, norm: str) -> str:
    """A variant's name in the report, e.g. ``min-max-force / pyramid / inf-norm``."""
    parts = [method] + ([friction] if friction else []) + ([f"{norm}-norm"] if norm else [])
    return " / ".join(parts)


def add_variant(table: pd.DataFrame) -> pd.DataFrame:
    """The table with a ``variant`` column (see :func:`variant_label`)."""
    out = table.copy()
    out["variant"] = [
        variant_label(m, f, n)
        for m, f, n in zip(out["method"], out["friction"], out["norm"], strict=True)
    ]
    return out


def chosen_settings(table: pd.DataFrame) -> str:
    """The settings profile the report shows: ``default`` if run, else the first name."""
    names = sorted(set(table["settings"]))
    return "default" if "default" in names else (names[0] if names else "")


def reference_solvers(table: pd.DataFrame) -> dict[str, str]:
    """The reference solver of each variant (most verified answers, then preference)."""
    counts = table.groupby(["variant", "solver"])["verified"].sum()
    choice: dict[str, str] = {}
    for variant in sorted(set(table["variant"])):
        per_solver = counts.loc[variant]

        def rank(solver: str, per_solver: pd.Series = per_solver) -> tuple[float, int, str]:
            pref = REFERENCE_SOLVERS.index(solver) if solver in REFERENCE_SOLVERS else 99
            return (-float(per_solver[solver]), pref, solver)

        choice[variant] = min(per_solver.index, key=rank)
    return choice


def reference_rows(table: pd.DataFrame, *, all_repeats: bool = False) -> pd.DataFrame:
    """The rows of every variant's reference solver at the chosen settings.

    ``table`` must have the ``variant`` column (:func:`add_variant`).  Rows are
    sorted by case, variant, time and stance index.
    """
    rows = table[table["settings"] == chosen_settings(table)]
    if not all_repeats:
        rows = rows[rows["repeat"] == rows["repeat"].min()]
    ref = reference_solvers(rows)
    keep = rows["solver"].to_numpy() == rows["variant"].map(ref).to_numpy()
    return rows[keep].sort_values(["case", "variant", "t", "stance_id"], kind="stable")


def peak_loads(table: pd.DataFrame) -> dict[str, float]:
    """Peak load of each case: max(load) over its stances (the Fig. 4 normalisation)."""
    return {str(k): float(v) for k, v in table.groupby("case")["load"].max().items()}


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
