"""The report's numbers, each computed once: every page and ``summary.md`` show these.

Tables (:mod:`forcedist.reports.tables`) and claims (:mod:`forcedist.reports.paper`)
format what these functions return; none recomputes a number another page shows.
Table 2's ratios in particular come from :func:`table2` alone, for the Table 2
section and for the claims page.

Relative differences use one definition, :func:`relative_difference`:
|a - b| / max(|a|, |b|, scale), with the scale the stance's load |f| (its weight
plus the inertial force) in the objective's unit (|f| for newtons, |f|^2 for a
sum of squared forces, 1 for a dimensionless objective), so that an objective
near zero does not turn a round-off into a huge ratio.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pyarrow.dataset as ds

from forcedist.reports.data import (
    PAPER_SCHEMES,
    ReportData,
    method_order,
    peak_loads,
    variant_order,
)

#: The agreement the issue asks of the solvers: no two ``optimal`` rows of one variant and
#: stance differ by more than this, relative (:func:`relative_difference`).
AGREEMENT_TOL = 1e-5

#: The paper's Table 2 (VAX 8500, seconds): scheme -> (method, description, t4, t5, average).
PAPER_TABLE2 = {
    "a": ("equilibrating", "decomposition, no interaction forces", 0.016, 0.020, 0.018),
    "b": ("interaction-lp", "decomposition, interaction forces by LP", 3.021, 5.332, 3.704),
    "c": ("min-max-force", "LP, minimise largest force component", 0.647, 1.130, 0.794),
    "d": ("max-margin", "LP, maximise distance from side constraints", 1.773, 3.455, 2.227),
    "e": ("feasibility", "LP, Phase I simplex", 0.390, 0.657, 0.462),
    "f": ("variable-compliance", "variable compliance", 0.028, 0.037, 0.029),
}
#: The ratios of Table 2's average times that the paper's text discusses: (numerator,
#: denominator) scheme letters.
TIME_RATIOS = (("b", "c"), ("d", "c"), ("e", "c"), ("c", "a"), ("f", "a"))


def objective_unit(method: str) -> str:
    """The unit of a method's objective: ``N``, ``N^2``, ``1``, or ``""`` (no objective)."""
    from forcedist.errors import UnknownNameError
    from forcedist.formulations.base import get_formulation

    try:
        formulation = get_formulation(method)
    except UnknownNameError:
        return ""
    return str(getattr(formulation, "objective_unit", ""))


def objective_scale(unit: str, load: np.ndarray) -> np.ndarray:
    """The scale of :func:`relative_difference` for objectives in ``unit`` (the load |f|)."""
    load = np.asarray(load, dtype=float)
    if unit == "N^2":
        return load * load
    if unit == "1":
        return np.ones_like(load)
    return load


def relative_difference(a: np.ndarray, b: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """|a - b| / max(|a|, |b|, scale), elementwise (the report's one definition)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.abs(a - b) / np.maximum(np.maximum(np.abs(a), np.abs(b)), scale)


def default_norm(method: str) -> str:
    """A method's own norm (``inf`` for (c), ``1`` for min-sum-force), ``""`` if it has none."""
    from forcedist.errors import UnknownNameError
    from forcedist.formulations.base import get_formulation

    try:
        formulation = get_formulation(method)
    except UnknownNameError:
        return ""
    return str(getattr(formulation, "linear_norm", "")) if "norm" in formulation.options else ""


def method_paper(method: str) -> str:
    """Where a method comes from (the formulation's ``paper`` attribute), ``""`` if unknown."""
    from forcedist.errors import UnknownNameError
    from forcedist.formulations.base import get_formulation

    try:
        return str(get_formulation(method).paper)
    except UnknownNameError:
        return ""


def canonical_variant(table: pd.DataFrame, method: str) -> tuple[str, str, str] | None:
    """The variant that stands for a method: the pyramid (the paper's), its own norm.

    Falls back on the first friction model and norm run.  ``None`` when the
    method was not run.
    """
    rows = table.loc[table["method"] == method, ["friction", "norm", "variant"]]
    found = rows.drop_duplicates().astype(str)
    if found.empty:
        return None
    frictions = sorted(set(found["friction"]), key=lambda f: (f != "pyramid", f))
    sel = found[found["friction"] == frictions[0]]
    norms = sorted(set(sel["norm"]), key=lambda n: (n != default_norm(method), n))
    chosen = sel[sel["norm"] == norms[0]].iloc[0]
    return str(chosen["friction"]), str(chosen["norm"]), str(chosen["variant"])


# ----- overview --------------------------------------------------------------------
@dataclass(frozen=True)
class OverviewRow:
    """One method in the overview: its canonical variant through its reference solver."""

    method: str
    letter: str
    paper: str
    friction: str
    norm: str
    variant: str
    solver: str
    cases: int
    stances: int
    peak_force: float
    peak_epsilon: float
    median_solve_ms: float
    verified: float
    certified: float | None
    solvers: int
    verified_all: float
    certified_all: float | None
    tie_break: float | None


def _rate(rows: pd.DataFrame, column: str) -> float:
    return float(rows[column].mean()) if len(rows) else math.nan


def overview(data: ReportData) -> list[OverviewRow]:
    """Per method (the paper's (a)-(f), then the others): the overview's numbers.

    Peak force: the largest ``max_force`` over the rows, each divided by its
    case's peak load.  Peak epsilon: the largest ``max_friction_ratio``.  Median
    solve time: over the reference solver's rows at the chosen settings, every
    repetition.  Verified and certified: shares of the reference solver's rows
    (``certified`` is ``None`` for a closed form, which has no certificate);
    ``_all``: of every solver's rows of the variant.
    """
    shown = data.shown
    ref = data.reference_rows()
    every = data.reference_rows(all_repeats=True)
    peaks = peak_loads(data.table)
    out = []
    for method in sorted({str(m) for m in shown["method"].unique()}, key=method_order):
        chosen = canonical_variant(shown, method)
        if chosen is None:
            continue
        friction, norm, variant = chosen
        rows = ref[ref["variant"] == variant]
        timed = every[every["variant"] == variant]
        variant_rows = shown[shown["variant"] == variant]
        closed = bool((variant_rows["solver"] == "").all())
        peak_load = rows["case"].astype(str).map(peaks).to_numpy(dtype=float)
        force = rows["max_force"].to_numpy(dtype=float) / peak_load
        optimal = variant_rows[variant_rows["status"] == "optimal"]
        out.append(OverviewRow(
            method=method, letter=PAPER_SCHEMES.get(method, ""), paper=method_paper(method),
            friction=friction, norm=norm, variant=variant,
            solver=data.reference.get(variant, ""), cases=int(rows["case"].nunique()),
            stances=len(rows),
            peak_force=float(np.nanmax(force)) if np.isfinite(force).any() else math.nan,
            peak_epsilon=float(rows["max_friction_ratio"].max()),
            median_solve_ms=1e3 * float(timed["solve_time_s"].median()),
            verified=_rate(rows, "verified"),
            certified=None if closed else _rate(rows, "certified"),
            solvers=int(variant_rows["solver"].nunique()),
            verified_all=_rate(variant_rows, "verified"),
            certified_all=None if closed else _rate(variant_rows, "certified"),
            tie_break=None if closed or optimal.empty else _rate(optimal, "tie_break"),
        ))
    return out


# ----- Table 2 ---------------------------------------------------------------------
@dataclass(frozen=True)
class Table2Row:
    """One scheme of Table 2 as measured: times in ms (NaN where not run)."""

    scheme: str
    method: str
    description: str
    variant: str
    solver: str
    build4: float
    solve4: float
    build5: float
    solve5: float
    average: float
    rows: int
    paper_t4: float
    paper_t5: float
    paper_average: float

    @property
    def run(self) -> bool:
        """True when the study ran this scheme."""
        return self.rows > 0


@dataclass(frozen=True)
class Table2:
    """Table 2 as measured beside the paper's, and the ratios of average times."""

    rows: dict[str, Table2Row]
    settings: str

    def ours(self, num: str, den: str) -> float:
        """Our average time of scheme ``num`` over that of ``den`` (NaN if either is missing)."""
        a, b = self.rows[num], self.rows[den]
        if not (a.run and b.run) or b.average <= 0:
            return math.nan
        return a.average / b.average

    def paper(self, num: str, den: str) -> float:
        """The paper's Table 2 average of ``num`` over that of ``den``."""
        return self.rows[num].paper_average / self.rows[den].paper_average


def paper_variant(table: pd.DataFrame, method: str) -> str | None:
    """The variant measuring a paper scheme: pyramid friction, the method's own norm."""
    chosen = canonical_variant(table, method)
    return None if chosen is None else chosen[2]


def table2(data: ReportData) -> Table2:
    """Table 2 as measured: build and median solve time with 4 and 5 legs, average total.

    Rows: the scheme's variant (:func:`paper_variant`) through its reference
    solver, at the chosen settings, every repetition, every case.  Solve: the
    median over the stances with that many legs in support.  Build: the largest
    build time (a problem is built once per contact count and cached).  Average:
    the mean of build + solve over every stance, as the paper's average column.
    """
    every = data.reference_rows(all_repeats=True)
    out = {}
    for scheme, (method, desc, t4, t5, avg) in PAPER_TABLE2.items():
        variant = paper_variant(data.shown, method)
        sel = every[every["variant"] == variant] if variant else every.iloc[:0]
        cells: dict[str, float] = {}
        for n in (4, 5):
            part = sel[sel["n_support"] == n]
            cells[f"build{n}"] = (1e3 * float(part["build_time_s"].max()) if len(part)
                                  else math.nan)
            cells[f"solve{n}"] = (1e3 * float(part["solve_time_s"].median()) if len(part)
                                  else math.nan)
        total = sel["build_time_s"] + sel["solve_time_s"]
        out[scheme] = Table2Row(
            scheme=scheme, method=method, description=desc, variant=variant or method,
            solver=data.reference.get(variant, "") if variant else "", **cells,
            average=1e3 * float(total.mean()) if len(sel) else math.nan, rows=len(sel),
            paper_t4=t4, paper_t5=t5, paper_average=avg)
    return Table2(out, data.settings)


# ----- solver agreement --------------------------------------------------------------
@dataclass(frozen=True)
class AgreementRow:
    """Per variant: how far apart the solvers' ``optimal`` answers are, stance by stance."""

    variant: str
    unit: str
    solvers: int
    stances: int
    compared: int
    objective: float
    objective_where: str
    objective_abs: float
    force: float
    force_n: float
    force_where: str
    differing_statuses: int

    @property
    def objective_holds(self) -> bool:
        """True when no two optimal objectives of a stance differ by more than the tolerance."""
        return not (math.isfinite(self.objective) and self.objective > AGREEMENT_TOL)

    @property
    def force_holds(self) -> bool:
        """True when no two optimal force sets of a stance differ by more than the tolerance."""
        return not (math.isfinite(self.force) and self.force > AGREEMENT_TOL)


@dataclass(frozen=True)
class Agreement:
    """The agreement table and its verdicts (on the objectives, and on the forces)."""

    rows: list[AgreementRow]
    tol: float = AGREEMENT_TOL

    @property
    def breaking(self) -> list[AgreementRow]:
        """The variants with two optimal objectives of one stance apart by more than ``tol``."""
        return [r for r in self.rows if not r.objective_holds]

    @property
    def breaking_forces(self) -> list[AgreementRow]:
        """The variants with two optimal force sets of one stance apart by more than ``tol``."""
        return [r for r in self.rows if not r.force_holds]

    @property
    def holds(self) -> bool:
        """The issue's requirement on the objectives: no variant breaks it."""
        return not self.breaking


def _extremes(frame: pd.DataFrame, keys: list[str], value: str) -> pd.DataFrame:
    """Per group of ``keys``: the rows of the largest and smallest ``value``, and the count."""
    ordered = frame.sort_values([*keys, value, "solver"], kind="stable")
    g = ordered.groupby(keys, observed=True, sort=False)
    lo, hi = g.head(1).set_index(keys), g.tail(1).set_index(keys)
    out = pd.DataFrame({"lo": lo[value], "lo_solver": lo["solver"].astype(str),
                        "hi": hi[value], "hi_solver": hi["solver"].astype(str),
                        "load": hi["load"], "n": g.size()})
    return out


def _force_spread(data: ReportData, rows: pd.DataFrame) -> pd.DataFrame:
    """Per (variant, case, stance): the largest relative difference of a force component.

    Read in batches (``fx``, ``fy``, ``fz`` of the compared rows only): per batch
    the largest and smallest value of each component per stance, combined.
    """
    comps = data.leg_columns(("fx.", "fy.", "fz."))
    keys = ["method", "friction", "norm", "case", "stance_id"]
    if not comps or rows.empty:
        return pd.DataFrame(columns=["force", "force_n", "where"])
    expr = ((ds.field("settings") == data.settings) & (ds.field("status") == "optimal")
            & (ds.field("repeat") == int(rows["repeat"].min())) & (ds.field("solver") != ""))
    frame = data.rows([*keys, "solver", "load", *comps], expr)
    if frame.empty:
        return pd.DataFrame(columns=["force", "force_n", "where"])
    g = frame.groupby(keys, observed=True, sort=False)
    hi, lo = g[comps].max(), g[comps].min()
    count = g.size()
    load = g["load"].first()
    hi_v, lo_v = hi.to_numpy(), lo.to_numpy()
    scale = np.maximum(np.maximum(np.abs(hi_v), np.abs(lo_v)), load.to_numpy()[:, None])
    with np.errstate(invalid="ignore"):
        rel = (hi_v - lo_v) / scale
    rel = np.where(np.isnan(rel), -1.0, rel)
    worst = rel.argmax(axis=1)
    out = pd.DataFrame({"force": rel[np.arange(len(rel)), worst],
                        "force_n": (hi_v - lo_v)[np.arange(len(rel)), worst],
                        "component": [comps[i] for i in worst], "n": count.to_numpy()},
                       index=hi.index)
    return out[out["n"] >= 2]


def agreement(data: ReportData) -> Agreement:
    """Per variant: the largest relative difference between two solvers' ``optimal`` rows.

    For each variant and stance (case, stance index) with at least two solvers'
    ``optimal`` answers at the chosen settings and the first repetition: the
    objectives' :func:`relative_difference` between the largest and the smallest
    (scale: the stance's load in the objective's unit), and the same for each
    world force component of each leg (scale: the load, newtons).  A variant
    holds when neither exceeds :data:`AGREEMENT_TOL` on any stance.
    """
    shown = data.shown
    rows = shown[shown["solver"] != ""]
    ok = rows[(rows["status"] == "optimal") & rows["objective"].notna()]
    keys = ["variant", "case", "stance_id"]
    ext = _extremes(ok, keys, "objective")
    ext = ext[ext["n"] >= 2]
    methods = {str(v): str(m) for v, m in
               rows[["variant", "method"]].drop_duplicates().itertuples(index=False)}
    units = {v: objective_unit(m) for v, m in methods.items()}
    if len(ext):
        variants = ext.index.get_level_values("variant").astype(str)
        scale = np.array([objective_scale(units[v], np.array([x]))[0]
                          for v, x in zip(variants, ext["load"], strict=True)])
        ext = ext.assign(rel=relative_difference(ext["hi"].to_numpy(), ext["lo"].to_numpy(),
                                                 scale),
                         diff=(ext["hi"] - ext["lo"]).to_numpy())
    forces = _force_spread(data, rows)
    labels = {(str(m), str(f), str(n)): str(v) for v, m, f, n in
              rows[["variant", "method", "friction", "norm"]].drop_duplicates().itertuples(
                  index=False)}
    statuses = rows.groupby(keys, observed=True)["status"].nunique()
    out = []
    for variant in sorted(methods, key=variant_order):
        sel = rows[rows["variant"] == variant]
        mine = ext.xs(variant, level="variant") if len(ext) and variant in set(
            ext.index.get_level_values("variant").astype(str)) else None
        objective, where, absolute = math.nan, "-", math.nan
        if mine is not None and len(mine):
            at = int(mine["rel"].to_numpy().argmax())
            worst = mine.iloc[at]
            case, stance = mine.index.to_list()[at]
            objective, absolute = float(worst["rel"]), float(worst["diff"])
            where = (f"{case} #{stance}: {worst['hi_solver']} vs {worst['lo_solver']}"
                     if worst["diff"] > 0 else "-")
        force, force_n, force_where = math.nan, math.nan, "-"
        if len(forces):
            idx = forces.index
            mask = [labels.get((str(m), str(f), str(n))) == variant
                    for m, f, n in zip(idx.get_level_values(0), idx.get_level_values(1),
                                       idx.get_level_values(2), strict=True)]
            mine_f = forces[np.asarray(mask, dtype=bool)]
            if len(mine_f):
                at = int(mine_f["force"].to_numpy().argmax())
                force = float(mine_f["force"].iloc[at])
                force_n = float(mine_f["force_n"].iloc[at])
                _m, _f, _n, case, stance = mine_f.index.to_list()[at]
                force_where = f"{case} #{stance}: {mine_f['component'].iloc[at]}"
        st = statuses.xs(variant, level="variant") if variant in set(
            statuses.index.get_level_values("variant").astype(str)) else pd.Series(dtype=int)
        out.append(AgreementRow(
            variant=variant, unit=units.get(variant, ""), solvers=int(sel["solver"].nunique()),
            stances=int(sel.groupby(["case", "stance_id"], observed=True).ngroups),
            compared=0 if mine is None else len(mine), objective=objective,
            objective_where=where, objective_abs=absolute, force=force, force_n=force_n,
            force_where=force_where, differing_statuses=int((st > 1).sum())))
    return Agreement(out, AGREEMENT_TOL)


# ----- pyramid vs cone ---------------------------------------------------------------
@dataclass(frozen=True)
class FrictionRow:
    """A linearised friction model against the cone, one method at one norm."""

    method: str
    norm: str
    linearised: str
    unit: str
    stances: int
    both: int
    median: float
    largest: float
    median_rel: float
    largest_rel: float
    rejects: int
    reverse: int
    tie_break: str
    peak_force_lin: float
    peak_force_cone: float
    peak_eps_lin: float
    peak_eps_cone: float


def pyramid_vs_cone(data: ReportData) -> list[FrictionRow]:
    """What each linearised friction model loses against the cone, same method and norm.

    For every (method, norm) run with the exact ``cone`` and a linearised model
    (the paper's ``pyramid``, ``polyhedral-K``): each variant's reference rows,
    joined by (case, stance).  The optimum's difference (linearised minus cone,
    in the objective's unit; relative to the cone's optimum where that is not
    near zero: |cone| > 1e-6 of the load), the stances one model rejects
    (infeasible) and the other accepts, and the peaks of force and epsilon.
    """
    ref = data.reference_rows()
    ref = ref[ref["solver"] != ""]
    peaks = peak_loads(data.table)
    key = ["case", "stance_id"]
    out = []
    for (method, norm), sel in ref.groupby(["method", "norm"], observed=True, sort=True):
        frictions = {str(f) for f in sel["friction"].unique()}
        if "cone" not in frictions:
            continue
        unit = objective_unit(str(method))
        cone = sel[sel["friction"] == "cone"].set_index(key)
        for friction in sorted(frictions - {"cone", ""}):
            lin = sel[sel["friction"] == friction].set_index(key)
            both = lin.join(cone, how="inner", lsuffix="_lin", rsuffix="_cone")
            ok = both[(both["status_lin"] == "optimal") & (both["status_cone"] == "optimal")]
            ok = ok[ok["objective_lin"].notna() & ok["objective_cone"].notna()]
            diff = ok["objective_lin"] - ok["objective_cone"]
            floor = 1e-6 * objective_scale(unit, ok["load_cone"].to_numpy())
            cone_abs = ok["objective_cone"].abs().to_numpy()
            with np.errstate(invalid="ignore", divide="ignore"):
                rel = np.where(cone_abs > floor, diff.to_numpy() / cone_abs, np.nan)
            rel = rel[np.isfinite(rel)]
            rejects = int(((both["status_lin"] == "infeasible")
                           & (both["status_cone"] == "optimal")).sum())
            reverse = int(((both["status_lin"] == "optimal")
                           & (both["status_cone"] == "infeasible")).sum())
            peak = both.index.get_level_values("case").astype(str).map(peaks).to_numpy(float)
            tb = []
            for suffix in ("_lin", "_cone"):
                opt = both[both[f"status{suffix}"] == "optimal"]
                tb.append(f"{100 * opt[f'tie_break{suffix}'].mean():.0f} %" if len(opt)
                          else "-")
            out.append(FrictionRow(
                method=str(method), norm=str(norm), linearised=friction, unit=unit,
                stances=len(both), both=len(ok),
                median=float(diff.median()) if len(ok) else math.nan,
                largest=float(diff.abs().max()) if len(ok) else math.nan,
                median_rel=float(np.median(rel)) if rel.size else math.nan,
                largest_rel=float(np.abs(rel).max()) if rel.size else math.nan,
                rejects=rejects, reverse=reverse, tie_break=" / ".join(tb),
                peak_force_lin=_peak(both["max_force_lin"].to_numpy(float) / peak),
                peak_force_cone=_peak(both["max_force_cone"].to_numpy(float) / peak),
                peak_eps_lin=_peak(both["max_friction_ratio_lin"].to_numpy(float)),
                peak_eps_cone=_peak(both["max_friction_ratio_cone"].to_numpy(float)),
            ))
    out.sort(key=lambda r: (method_order(r.method), r.norm, r.linearised))
    return out


def _peak(values: np.ndarray) -> float:
    return float(np.nanmax(values)) if np.isfinite(values).any() else math.nan


# ----- per-solver statistics of a variant ----------------------------------------------
def solver_stats(data: ReportData) -> pd.DataFrame:
    """Per (variant, solver) at the chosen settings: rows, statuses, verified, certified, time.

    Columns: ``rows``, ``optimal``, ``verified``, ``certified`` (counts) and
    ``median_ms`` (median solve time over every repetition).
    """
    t = data.table
    rows = t[t["settings"] == data.settings]
    first = rows[rows["repeat"] == rows["repeat"].min()]
    g = first.groupby(["variant", "solver"], observed=True)
    out = pd.DataFrame({
        "rows": g.size(),
        "optimal": g["status"].apply(lambda s: int((s == "optimal").sum())),
        "verified": g["verified"].sum().astype(int),
        "certified": g["certified"].sum().astype(int),
    })
    out["median_ms"] = 1e3 * rows.groupby(["variant", "solver"], observed=True)[
        "solve_time_s"].median()
    return out


def status_counts(data: ReportData) -> pd.DataFrame:
    """Per solver at the chosen settings: rows per status, verified and certified shares."""
    t = data.table
    rows = t[t["settings"] == data.settings]
    counts = pd.crosstab(rows["solver"].astype(str), rows["status"].astype(str))
    out = pd.DataFrame({"rows": rows.groupby(rows["solver"].astype(str)).size()})
    for status in counts.columns:
        out[status] = counts[status]
    out["verified"] = rows.groupby(rows["solver"].astype(str))["verified"].mean()
    out["certified"] = rows.groupby(rows["solver"].astype(str))["certified"].mean()
    return out.fillna(0)
