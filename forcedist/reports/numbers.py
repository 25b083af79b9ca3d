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
import re
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from forcedist.reports.data import (
    PAPER_SCHEMES,
    Groups,
    ReportData,
    method_order,
    peak_loads,
    variant_order,
)

#: The agreement the issue asks of the solvers: no two ``optimal`` rows of one variant and
#: stance differ by more than this, relative (:func:`relative_difference`).
AGREEMENT_TOL = 1e-5
#: The floor of an objective's relative difference, in the objective's unit of load
#: (1 % of |f| for newtons, of |f|^2 for N^2, 0.01 for a ratio): the floor forcedist's
#: own cross-certification uses (``formulations.parametrised.CROSS_FLOOR``), so that an
#: objective near zero (a margin, (e)'s zero) is not judged on its round-off.
AGREEMENT_FLOOR = 1e-2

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


def _runs(group: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Starts and ends (inclusive) of the runs of equal values of a sorted array."""
    if not len(group):
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    starts = np.flatnonzero(np.r_[True, group[1:] != group[:-1]])
    return starts, np.r_[starts[1:], len(group)] - 1


def _spread(hi: np.ndarray, lo: np.ndarray, load: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per row of (groups, components) extremes: the largest relative difference, the
    difference (N) and its component (NaN, NaN, -1 where no component has two values)."""
    scale = np.maximum(np.maximum(np.abs(hi), np.abs(lo)), load[:, None])
    with np.errstate(invalid="ignore"):
        spread = (hi - lo) / scale
    spread[~np.isfinite(spread)] = -1.0
    best = spread.argmax(axis=1)
    rows = np.arange(len(best))
    ok = spread[rows, best] >= 0
    return (np.where(ok, spread[rows, best], np.nan),
            np.where(ok, (hi - lo)[rows, best], np.nan), np.where(ok, best, -1))


def _force_spread(data: ReportData, positions: np.ndarray, group: np.ndarray,
                  load: np.ndarray, groups: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per stance group: the largest relative difference of a world force component between
    two optimal answers (rows ``positions`` of the table, in group ``group``).

    Streamed: ``fx``, ``fy``, ``fz`` of these rows only, batch by batch.  A group whose
    rows are all in one batch (every group of a compacted table, whose rows are sorted
    by stance, bar those across a batch's ends) is reduced at once; the others keep
    their components' extremes until their last row.  Returns the relative
    difference, the difference (N) and the component's index per group (NaN, NaN,
    -1 where fewer than two answers).
    """
    comps = data.leg_columns(("fx.", "fy.", "fz."))
    rel = np.full(groups, np.nan)
    diff = np.full(groups, np.nan)
    which = np.full(groups, -1, dtype=np.int64)
    if not comps or not len(positions):
        return rel, diff, which
    order = np.argsort(positions, kind="stable")
    positions, group = positions[order], group[order]
    remaining = np.bincount(group, minlength=groups)
    open_hi: dict[int, np.ndarray] = {}
    open_lo: dict[int, np.ndarray] = {}
    for where, values in data.stream(comps, positions):
        g = group[np.searchsorted(positions, where)]
        block = np.column_stack([np.asarray(values[c], dtype=float) for c in comps])
        frame = pd.DataFrame(block).groupby(g)
        bhi, blo = frame.max().to_numpy().copy(), frame.min().to_numpy().copy()
        at = np.asarray(sorted(set(g.tolist())), dtype=np.int64)
        seen = np.bincount(g, minlength=groups)[at]
        for k, code in enumerate(at.tolist()):  # fold in what earlier batches left open
            if code in open_hi:
                bhi[k] = np.fmax(bhi[k], open_hi.pop(int(code)))
                blo[k] = np.fmin(blo[k], open_lo.pop(int(code)))
        remaining[at] -= seen
        done = remaining[at] == 0
        r, d, w = _spread(bhi[done], blo[done], load[at[done]])
        rel[at[done]], diff[at[done]], which[at[done]] = r, d, w
        for j in np.flatnonzero(~done):
            open_hi[int(at[j])], open_lo[int(at[j])] = bhi[j], blo[j]
    return rel, diff, which


def agreement(data: ReportData) -> Agreement:
    """Per variant: the largest relative difference between two solvers' ``optimal`` rows.

    For each variant and stance (case, stance index) with at least two solvers'
    ``optimal`` answers at the chosen settings and the first repetition: the
    objectives' :func:`relative_difference` between the largest and the smallest
    (scale: :data:`AGREEMENT_FLOOR` of the stance's load in the objective's unit), and the
    same for each world force component of each leg (scale: the load, newtons).
    Computed on arrays (group numbers, sorts), and only on the rows of variants run
    through two solvers or more: a variant of one solver has nothing to compare (its
    row says so, from counts alone), and a study of one route per variant copies nothing.
    """
    rows = data.shown  # every row: closed forms are left out below, by their empty solver
    with_solver = (rows["solver"] != "").to_numpy()
    vcodes = rows["variant"].cat.codes.to_numpy().astype(np.int64)
    nsolvers = len(rows["solver"].cat.categories) + 1
    pairs = np.unique(vcodes[with_solver] * nsolvers
                      + rows["solver"].cat.codes.to_numpy()[with_solver])
    per_variant = np.bincount(pairs // nsolvers, minlength=len(rows["variant"].cat.categories))
    several = per_variant >= 2
    multi = several[vcodes] if len(vcodes) else np.zeros(0, dtype=bool)
    single = [AgreementRow(
        variant=str(v), unit=objective_unit(str(m)), solvers=1, stances=int(count),
        compared=0, objective=math.nan, objective_where="-", objective_abs=math.nan,
        force=math.nan, force_n=math.nan, force_where="-", differing_statuses=0)
        for v, m, count in _single_solver_variants(rows, with_solver, per_variant)]
    if not multi.any():
        single.sort(key=lambda r: variant_order(r.variant))
        return Agreement(single, AGREEMENT_TOL)
    found = _agreement(data, rows if multi.all() else rows[multi])
    out = found.rows + single
    out.sort(key=lambda r: variant_order(r.variant))
    return Agreement(out, AGREEMENT_TOL)


def _single_solver_variants(rows: pd.DataFrame, with_solver: np.ndarray,
                            per_variant: np.ndarray) -> list[tuple[str, str, int]]:
    """(variant, method, stances) of the variants run through exactly one solver: at the
    chosen settings and first repetition, one row per stance."""
    codes = rows["variant"].cat.codes.to_numpy()
    counts = np.bincount(codes[with_solver], minlength=len(per_variant))
    ones = np.flatnonzero(per_variant == 1)
    if not len(ones):
        return []
    method_of = Groups.of(rows, ("variant", "method"))
    methods = {v: m for v, m in (method_of.names(c) for c in method_of.present(with_solver))}
    categories = rows["variant"].cat.categories
    names = [str(v) for v in categories]
    return [(names[c], methods[names[c]], int(counts[c])) for c in ones.tolist()
            if names[c] in methods]


def _agreement(data: ReportData, rows: pd.DataFrame) -> Agreement:
    """:func:`agreement` on ``rows`` (a selection of the shown rows; index: table rows)."""
    with_solver = (rows["solver"] != "").to_numpy()
    stance_max = int(rows["stance_id"].max()) + 1 if len(rows) else 1
    wide = (len(rows["variant"].cat.categories) * len(rows["case"].cat.categories)
            * stance_max) >= 2**31
    vcodes: np.ndarray = rows["variant"].cat.codes.to_numpy().astype(
        np.int64 if wide else np.int32)
    combined = ((vcodes * len(rows["case"].cat.categories)
                 + rows["case"].cat.codes.to_numpy()) * stance_max
                + rows["stance_id"].to_numpy())
    del vcodes
    # the key itself numbers the groups (variants x cases x stances: small), else factorised
    size = (len(rows["variant"].cat.categories) * len(rows["case"].cat.categories)
            * stance_max)
    gid = combined if size <= 4 * len(combined) + 1024 else pd.factorize(combined)[0]
    del combined
    groups = int(gid.max()) + 1 if len(gid) else 0
    variant_code = np.zeros(groups, dtype=np.int64)
    variant_code[gid] = rows["variant"].cat.codes.to_numpy()
    case_code = np.zeros(groups, dtype=np.int64)
    case_code[gid] = rows["case"].cat.codes.to_numpy()
    stance = np.zeros(groups, dtype=np.int64)
    stance[gid] = rows["stance_id"].to_numpy()
    load = np.zeros(groups)
    load[gid] = rows["load"].to_numpy(dtype=float)
    variants = [str(v) for v in rows["variant"].cat.categories]
    cases = [str(c) for c in rows["case"].cat.categories]
    solvers = [str(x) for x in rows["solver"].cat.categories]
    pairs_vm = Groups.of(rows, ("variant", "method"))
    methods = {v: m for v, m in (pairs_vm.names(c) for c in pairs_vm.present(with_solver))}
    units = {v: objective_unit(m) for v, m in methods.items()}
    # the objective: the smallest and largest optimal value of each group
    objective = rows["objective"].to_numpy(dtype=float)
    optimal = (rows["status"] == "optimal").to_numpy() & np.isfinite(objective) & with_solver
    at = np.flatnonzero(optimal)
    order = at[np.lexsort((objective[at], gid[at]))]
    starts, ends = _runs(gid[order])
    first, last = order[starts], order[ends]
    og = gid[first]
    count = np.zeros(groups, dtype=np.int64)
    count[og] = ends - starts + 1
    unit_scale = np.array([1.0 if units.get(variants[c], "") == "1" else 0.0
                           for c in range(len(variants))])
    squared = np.array([units.get(variants[c], "") == "N^2" for c in range(len(variants))])
    vcode = variant_code[og]
    scale = AGREEMENT_FLOOR * np.where(unit_scale[vcode] > 0, 1.0,
                                       np.where(squared[vcode], load[og] ** 2, load[og]))
    obj_rel = np.full(groups, np.nan)
    obj_diff = np.full(groups, np.nan)
    obj_rel[og] = relative_difference(objective[last], objective[first], scale)
    obj_diff[og] = objective[last] - objective[first]
    solver_codes = rows["solver"].cat.codes.to_numpy()
    lo_solver = np.full(groups, -1, dtype=np.int64)
    hi_solver = np.full(groups, -1, dtype=np.int64)
    lo_solver[og], hi_solver[og] = solver_codes[first], solver_codes[last]
    compared = count >= 2
    obj_rel[~compared] = np.nan
    # forces of the same optimal answers
    force_rel, force_diff, force_comp = _force_spread(
        data, rows.index.to_numpy()[at], gid[at], load, groups)
    force_rel[~compared] = np.nan
    comps = data.leg_columns(("fx.", "fy.", "fz."))
    # statuses: groups whose rows do not all have one status
    status_codes = rows["status"].cat.codes.to_numpy().astype(np.int64)
    pairs = np.unique((gid * (len(rows["status"].cat.categories) + 1) + status_codes)
                      [with_solver])
    per_group = np.bincount(pairs // (len(rows["status"].cat.categories) + 1),
                            minlength=groups)
    out = []
    for code, variant in enumerate(variants):
        if variant not in methods:
            continue
        mine = np.flatnonzero(variant_code == code)
        sel_solvers = np.unique(solver_codes[(rows["variant"].cat.codes.to_numpy() == code)
                                             & with_solver])
        objective_v, where, absolute = math.nan, "-", math.nan
        with_obj = mine[np.isfinite(obj_rel[mine])]
        if len(with_obj):
            worst = with_obj[np.argmax(obj_rel[with_obj])]
            objective_v, absolute = float(obj_rel[worst]), float(obj_diff[worst])
            where = (f"{cases[case_code[worst]]} #{stance[worst]}: "
                     f"{solvers[hi_solver[worst]]} vs {solvers[lo_solver[worst]]}"
                     if absolute > 0 else "-")
        force, force_n, force_where = math.nan, math.nan, "-"
        with_force = mine[np.isfinite(force_rel[mine])]
        if len(with_force):
            worst = with_force[np.argmax(force_rel[with_force])]
            force, force_n = float(force_rel[worst]), float(force_diff[worst])
            force_where = (f"{cases[case_code[worst]]} #{stance[worst]}: "
                           f"{comps[force_comp[worst]]}")
        out.append(AgreementRow(
            variant=variant, unit=units.get(variant, ""), solvers=len(sel_solvers),
            stances=len(mine), compared=int(compared[mine].sum()), objective=objective_v,
            objective_where=where, objective_abs=absolute, force=force, force_n=force_n,
            force_where=force_where, differing_statuses=int((per_group[mine] > 1).sum())))
    out.sort(key=lambda r: variant_order(r.variant))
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
            both = lin.merge(cone, how="inner", left_index=True, right_index=True,
                             suffixes=("_lin", "_cone"))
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

    Columns: ``rows``, ``optimal``, ``verified``, ``certified`` (counts of the first
    repetition) and ``median_ms`` (median solve time over every repetition).
    """
    first, timed = data.shown, data.timed
    g = Groups.of(first, ("variant", "solver"))
    gt = Groups.of(timed, ("variant", "solver"))
    median = gt.reduce(timed["solve_time_s"].to_numpy(), "median")
    count = g.count()
    optimal = g.sum((first["status"] == "optimal").to_numpy())
    verified, certified = g.sum(first["verified"].to_numpy()), g.sum(
        first["certified"].to_numpy())
    codes = g.present()
    index = pd.MultiIndex.from_tuples([g.names(c) for c in codes], names=["variant", "solver"])
    at = codes if gt.categories == g.categories else [_recode(g, gt, c) for c in codes]
    return pd.DataFrame({"rows": count[codes], "optimal": optimal[codes].astype(int),
                         "verified": verified[codes].astype(int),
                         "certified": certified[codes].astype(int),
                         "median_ms": 1e3 * median[at]}, index=index)


def _recode(a: Groups, b: Groups, code: int) -> int:
    """The code in ``b`` of ``a``'s combination ``code`` (same columns, other categories)."""
    names = a.names(code)
    out = 0
    for name, cats in zip(names, b.categories, strict=True):
        out = out * max(1, len(cats)) + cats.index(name)
    return out


def status_counts(data: ReportData) -> pd.DataFrame:
    """Per solver at the chosen settings: rows per status, verified and certified shares."""
    rows = data.timed
    g = Groups.of(rows, ("solver", "status"))
    by_solver = Groups.of(rows, ("solver",))
    counts = g.count()
    total = by_solver.count()
    verified = by_solver.sum(rows["verified"].to_numpy())
    certified = by_solver.sum(rows["certified"].to_numpy())
    solvers = by_solver.present()
    statuses = g.categories[1]
    out = pd.DataFrame({"rows": total[solvers]},
                       index=[by_solver.names(c)[0] for c in solvers])
    for k, status in enumerate(statuses):
        out[status] = [int(counts[c * len(statuses) + k]) for c in solvers]
    out["verified"] = verified[solvers] / total[solvers]
    out["certified"] = certified[solvers] / total[solvers]
    return out.sort_index()


_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def failure_groups(data: ReportData) -> pd.DataFrame:
    """The failed rows (error, inaccurate) at the chosen settings, grouped.

    Per (solver, variant, status, reason), the reason being the message with its
    numbers replaced by ``#``: the number of rows and the first message (in sort order).  The
    messages are read for the failed rows only, a batch at a time.
    """
    t = data.timed
    bad = t["status"].isin(["error", "inaccurate"]).to_numpy()
    cols = ["solver", "variant", "status", "message", "rows"]
    if not bad.any():
        return pd.DataFrame(columns=cols)
    rows = t.loc[bad, ["solver", "variant", "status"]]
    positions = rows.index.to_numpy()
    solver = rows["solver"].astype(str).to_numpy()
    variant = rows["variant"].astype(str).to_numpy()
    status = rows["status"].astype(str).to_numpy()
    found: dict[tuple[str, str, str, str], list[Any]] = {}
    for where, values in data.stream(["message"], positions):
        at = np.searchsorted(positions, where)
        for k, message in zip(at, values["message"], strict=True):
            text = "" if message is None else str(message)
            key = (solver[k], variant[k], status[k], _NUMBER.sub("#", text))
            entry = found.setdefault(key, [text, 0])
            entry[0] = min(entry[0], text)  # the first in sort order: any row order, alike
            entry[1] += 1
    return pd.DataFrame([(s, v, st, m, n) for (s, v, st, _r), (m, n) in sorted(found.items())],
                        columns=cols)
