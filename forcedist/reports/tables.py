"""The study report's tables, computed from the results table alone.

Each function returns a :class:`Table` of display strings, which
:mod:`forcedist.reports.report` renders both as HTML and as Markdown, so
``index.html`` and ``summary.md`` hold the same numbers.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
import pandas as pd

from forcedist.reports.data import (
    STATUS_ORDER,
    chosen_settings,
    fmt,
    peak_loads,
    reference_rows,
    variant_order,
)


@dataclass(frozen=True)
class Table:
    """A titled table of display strings, with an optional note under it."""

    key: str
    title: str
    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    note: str = ""


#: The paper's Table 2 (VAX 8500, seconds): scheme -> (method, description, t4, t5, average).
PAPER_TABLE2 = {
    "a": ("equilibrating", "decomposition, no interaction forces", 0.016, 0.020, 0.018),
    "b": ("interaction-lp", "decomposition, interaction forces by LP", 3.021, 5.332, 3.704),
    "c": ("min-max-force", "LP, minimise largest force component", 0.647, 1.130, 0.794),
    "d": ("max-margin", "LP, maximise distance from side constraints", 1.773, 3.455, 2.227),
    "e": ("feasibility", "LP, Phase I simplex", 0.390, 0.657, 0.462),
    "f": ("variable-compliance", "variable compliance", 0.028, 0.037, 0.029),
}


def paper_variant(rows: pd.DataFrame, method: str) -> str | None:
    """The variant measuring a paper scheme: pyramid friction, the inf-norm for (c)."""
    names = sorted(set(rows.loc[rows["method"] == method, "variant"]))
    for wanted in (f"{method} / pyramid / inf-norm", f"{method} / pyramid", method):
        if wanted in names:
            return wanted
    pyramid = [n for n in names if "/ pyramid" in n]
    return (pyramid or names or [None])[0]


def _median_ms(rows: pd.DataFrame, column: str) -> float:
    return 1e3 * float(rows[column].median()) if len(rows) else float("nan")


def measure_table2(table: pd.DataFrame) -> dict[str, tuple[str, str, float, list[float]]]:
    """Per paper scheme run: (variant, solver, average total ms, [build 4, solve 4,
    build 5, solve 5] ms) of the variant's reference solver at the chosen settings."""
    rows = reference_rows(table, all_repeats=True)
    measured: dict[str, tuple[str, str, float, list[float]]] = {}
    for scheme, (method, *_rest) in PAPER_TABLE2.items():
        variant = paper_variant(rows, method)
        if variant is None:
            continue
        sel = rows[rows["variant"] == variant]
        cells = []
        for n in (4, 5):
            part = sel[sel["n_support"] == n]
            build = 1e3 * float(part["build_time_s"].max()) if len(part) else float("nan")
            cells += [build, _median_ms(part, "solve_time_s")]
        average = 1e3 * float((sel["build_time_s"] + sel["solve_time_s"]).mean())
        measured[scheme] = (variant, sel["solver"].iloc[0] or "-", average, cells)
    return measured


def fastest_solver(table: pd.DataFrame, variant: str) -> str:
    """The fastest solver (average build + solve ms) among a variant's most verified ones."""
    rows = table[(table["variant"] == variant) & (table["settings"] == chosen_settings(table))
                 & (table["solver"] != "")]
    if rows.empty:
        return "-"
    total = rows["build_time_s"] + rows["solve_time_s"]
    per = pd.DataFrame({"verified": rows.groupby("solver")["verified"].sum(),
                        "ms": 1e3 * total.groupby(rows["solver"]).mean()})
    best = per[per["verified"] == per["verified"].max()].sort_values(["ms"], kind="stable")
    return f"{best.index[0]}: {fmt(best['ms'].iloc[0])}"


def table2(table: pd.DataFrame) -> Table:
    """Table 2 as measured: median build and solve time per solve for 4 and 5 legs.

    Times are medians over the stances (and repetitions) with that many legs in
    support, for the variant's reference solver.  The ratios compare average
    total times (build plus solve, over all stances as the paper averages them)
    with method (a) and method (c), beside the paper's own ratios.
    """
    measured = measure_table2(table)

    def ratio(ours: dict[str, float], scheme: str, base: str) -> str:
        return fmt(ours[scheme] / ours[base]) if base in ours and scheme in ours else "-"

    ours_avg = {k: v[2] for k, v in measured.items()}
    paper_avg = {k: v[4] for k, v in PAPER_TABLE2.items()}
    out = []
    for scheme, (method, desc, t4, t5, avg) in PAPER_TABLE2.items():
        variant, solver, average, cells = measured.get(
            scheme, (method, "not run", float("nan"), [float("nan")] * 4))
        out.append((f"({scheme}) {desc}", variant, solver, *map(fmt, cells), fmt(average),
                    fmt(t4), fmt(t5), fmt(avg),
                    ratio(ours_avg, scheme, "a"), ratio(paper_avg, scheme, "a"),
                    ratio(ours_avg, scheme, "c"), ratio(paper_avg, scheme, "c"),
                    fastest_solver(table, variant) if scheme in measured else "-"))
    return Table(
        "table2", "Table 2: time per solve, measured here beside the paper's VAX 8500",
        ("scheme", "variant", "solver", "build 4 legs (ms)", "solve 4 legs (ms)",
         "build 5 legs (ms)", "solve 5 legs (ms)", "average total (ms)",
         "paper t4 (s)", "paper t5 (s)", "paper average (s)",
         "ours / (a)", "paper / (a)", "ours / (c)", "paper / (c)",
         "fastest solver: average (ms)"),
        tuple(out),
        "Solve: median over the stances with 4 and 5 legs in support. Build: the largest "
        "build time (a problem is built once per contact count and cached, later solves "
        "only set parameters). Average: mean build + solve time over every stance, as the "
        f"paper's average column. Settings profile {chosen_settings(table)!r}. The last "
        "column: the fastest of the solvers with the most verified answers. "
        + ordering_note(ours_avg, paper_avg),
    )


def ordering_note(ours: dict[str, float], paper: dict[str, float]) -> str:
    """Say whether the methods rank by average time here as in the paper's Table 2."""
    run = [k for k in ours if ours[k] == ours[k]]
    mine = sorted(run, key=lambda k: ours[k])
    theirs = sorted(run, key=lambda k: paper[k])
    line = " < ".join(f"({k})" for k in mine)
    if mine == theirs:
        return f"Fastest to slowest here: {line}, the paper's order."
    return (f"Fastest to slowest here: {line}; the paper's order of the same methods: "
            + " < ".join(f"({k})" for k in theirs) + ".")


def timing_all(table: pd.DataFrame) -> Table:
    """Median build and solve time of every variant with every solver."""
    rows = table[table["settings"] == chosen_settings(table)]
    counts = sorted(int(n) for n in set(rows["n_support"]))
    out = []
    for (variant, solver), sel in rows.groupby(["variant", "solver"], sort=True):
        cells = [fmt(1e3 * float(sel["build_time_s"].max()))]
        for n in counts:
            cells.append(fmt(_median_ms(sel[sel["n_support"] == n], "solve_time_s")))
        out.append((str(variant), str(solver) or "-", str(len(sel)), *cells))
    out.sort(key=lambda r: (variant_order(r[0]), r[1]))
    return Table(
        "timing", "Time per solve of every variant and solver",
        ("variant", "solver", "rows", "build (ms)",
         *(f"solve {n} legs (ms)" for n in counts)),
        tuple(out), "Build: the largest build time (once per contact count, then cached); "
        "solve: medians over stances and repetitions.",
    )


def summary(table: pd.DataFrame) -> Table:
    """Peak force (fraction of the case's peak load) and peak epsilon per variant."""
    rows = reference_rows(table)
    peaks = peak_loads(table)
    out = []
    for (case, variant), sel in rows.groupby(["case", "variant"], sort=True):
        out.append((
            str(case), str(variant), str(sel["solver"].iloc[0]) or "-", str(len(sel)),
            str(int((sel["status"] == "optimal").sum())), str(int(sel["verified"].sum())),
            fmt(sel["max_force"].max() / peaks[str(case)]),
            fmt(sel["max_friction_ratio"].max()),
            fmt(sel["sum_force"].max() / peaks[str(case)]),
        ))
    out.sort(key=lambda r: (r[0], variant_order(r[1])))
    return Table(
        "summary", "Summary: peak force and peak friction ratio per method",
        ("case", "variant", "solver", "stances", "optimal", "verified",
         "peak force / peak load", "peak epsilon", "peak sum of forces / peak load"),
        tuple(out),
        "Over the stances with forces; the peak load is the case's largest |f| "
        "(weight plus inertial force), as the paper's Fig. 4 normalises.",
    )


def _objective_spread(sel: pd.DataFrame) -> tuple[float, float, str]:
    """Largest objective difference across solvers over the stances of one variant."""
    ok = sel[(sel["status"] == "optimal") & sel["objective"].notna()]
    best = (0.0, float("nan"), "-")
    for (case, stance), grp in ok.groupby(["case", "stance_id"], sort=True):
        if grp["solver"].nunique() < 2:
            continue
        hi = grp.loc[grp["objective"].idxmax()]  # type: ignore[call-overload]
        lo = grp.loc[grp["objective"].idxmin()]  # type: ignore[call-overload]
        diff = float(hi["objective"] - lo["objective"])
        scale = float(np.abs(grp["objective"]).max())
        if diff > best[0] or np.isnan(best[1]):
            where = f"{case} #{stance}: {hi['solver']} vs {lo['solver']}" if diff > 0 else "-"
            best = (diff, diff / scale if scale > 0 else 0.0, where)
    return best


def _force_spread(sel: pd.DataFrame) -> float:
    """Largest difference of one world force component (N) across solvers, over stances."""
    ok = sel[sel["status"] == "optimal"]
    cols = [c for c in ok.columns if c[:3] in ("fx.", "fy.", "fz.")]
    if ok.empty or not cols:
        return float("nan")
    grouped = ok.groupby(["case", "stance_id"])[cols]
    return float((grouped.max() - grouped.min()).max().max())


def agreement(table: pd.DataFrame) -> Table:
    """Per variant: the largest optimal-objective difference across solvers.

    Also the largest difference of a per-leg force component across solvers:
    LP optima are often not unique, and studies use the tie-break so that
    per-leg forces do not depend on the solver; this column checks it.
    """
    rows = table[(table["settings"] == chosen_settings(table)) & (table["solver"] != "")]
    rows = rows[rows["repeat"] == rows["repeat"].min()]
    out = []
    for variant, sel in rows.groupby("variant", sort=True):
        diff, rel, where = _objective_spread(sel)
        statuses = sel.groupby(["case", "stance_id"])["status"].nunique()
        out.append((str(variant), str(sel["solver"].nunique()),
                    str(int(statuses.size)), fmt(diff), fmt(rel), where,
                    str(int((statuses > 1).sum())), fmt(_force_spread(sel))))
    out.sort(key=lambda r: variant_order(r[0]))
    return Table(
        "agreement", "Solver agreement: largest optimal-objective difference per variant",
        ("variant", "solvers", "stances", "largest difference", "relative", "where",
         "stances with differing statuses", "largest per-leg force difference (N)"),
        tuple(out),
        "Over the answers with status optimal (which forcedist has verified); objective in "
        "the formulation's own units, relative to the largest |objective| among the solvers "
        "on that stance. The force column: the largest difference of one world force "
        "component of one leg between two solvers' optimal answers on one stance. "
        "Closed-form methods have no solver and are left out.",
    )


def solver_statuses(table: pd.DataFrame) -> Table:
    """Status counts and the rate of verified answers of each solver."""
    rows = table[table["settings"] == chosen_settings(table)]
    out = []
    for solver, sel in rows.groupby("solver", sort=True):
        counts = [str(int((sel["status"] == s).sum())) for s in STATUS_ORDER]
        out.append((str(solver) or "- (closed form)", str(len(sel)), *counts,
                    fmt(100.0 * sel["verified"].mean())))
    return Table("statuses", "Statuses and verified answers per solver",
                 ("solver", "rows", *STATUS_ORDER, "verified (%)"), tuple(out))


_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def failures(table: pd.DataFrame, limit: int = 40) -> Table:
    """Failed rows (error, inaccurate) grouped by solver, variant, status and reason.

    Reasons that differ only in their numbers form one group, shown by its first
    message.
    """
    bad = table[table["status"].isin(["error", "inaccurate"])].copy()
    bad["reason"] = [_NUMBER.sub("#", str(m)) for m in bad["message"]]
    groups = bad.groupby(["solver", "variant", "status", "reason"], sort=True)
    out = [(str(s) or "-", str(v), str(st), str(g["message"].iloc[0])[:200] or "-",
            str(len(g))) for (s, v, st, _r), g in groups]
    out.sort(key=lambda r: (-int(r[4]), r))
    note = f"{len(out) - limit} more groups not shown." if len(out) > limit else ""
    return Table("failures", "Failures and their reasons",
                 ("solver", "variant", "status", "reason (first of the group)", "rows"),
                 tuple(out[:limit]), note)


def pyramid_vs_cone(table: pd.DataFrame) -> Table:
    """What each linearised friction model loses against the cone, same objective and norm.

    For every method run with the exact ``cone`` and a linearised model (the
    paper's ``pyramid``, ``polyhedral-K``) at the same norm: the difference of the
    optimum (linearised minus cone, relative to the cone's), and the stances the
    linearisation rejects (infeasible) that the cone accepts, and the reverse.
    """
    rows = reference_rows(table)
    rows = rows[rows["solver"] != ""]
    key = ["case", "stance_id"]
    out = []
    for (method, norm), sel in rows.groupby(["method", "norm"], sort=True):
        cone = sel[sel["friction"] == "cone"].set_index(key)
        for friction in sorted(set(sel["friction"]) - {"cone", ""}):
            if cone.empty:
                continue
            lin = sel[sel["friction"] == friction].set_index(key)
            both = lin.join(cone, how="inner", suffixes=("_lin", "_cone"))
            ok = both[(both["status_lin"] == "optimal") & (both["status_cone"] == "optimal")]
            ok = ok[ok["objective_lin"].notna() & ok["objective_cone"].notna()]
            diff = ok["objective_lin"] - ok["objective_cone"]
            scale = np.abs(ok["objective_cone"]).replace(0.0, np.nan)
            rel = (diff / scale).dropna()
            rejects = int(((both["status_lin"] == "infeasible")
                           & (both["status_cone"] == "optimal")).sum())
            reverse = int(((both["status_lin"] == "optimal")
                           & (both["status_cone"] == "infeasible")).sum())
            out.append((str(method), str(norm) or "-", friction, str(len(both)), str(len(ok)),
                        fmt(diff.median()), fmt(diff.abs().max()),
                        fmt(rel.median()), fmt(rel.abs().max()), str(rejects), str(reverse)))
    return Table(
        "pyramid-cone", "Pyramid vs cone: what linearising friction costs",
        ("method", "norm", "linearisation", "stances", "both optimal",
         "median difference", "largest |difference|", "median relative",
         "largest |relative|", "rejected, cone accepts", "accepted, cone rejects"),
        tuple(out),
        "Difference = linearised optimum minus cone optimum, in the objective's units; "
        "relative to the cone's optimum. Reference solver of each variant.",
    )
