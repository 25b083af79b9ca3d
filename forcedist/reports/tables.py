"""The study report's tables: the numbers of :mod:`forcedist.reports.numbers`, as text.

Each function returns a :class:`Table` of display strings, which
:mod:`forcedist.reports.report` renders both as HTML and as Markdown, so
``index.html`` and ``summary.md`` hold the same numbers.  Every table that
compares methods or friction models names the norm of each row (``-``: the
method has no norm option).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from forcedist.reports.data import (
    STATUS_ORDER,
    Groups,
    ReportData,
    fmt,
    norm_label,
    pct,
    variant_order,
)
from forcedist.reports.numbers import (
    AGREEMENT_TOL,
    Agreement,
    FrictionRow,
    OverviewRow,
    Table2,
)


@dataclass(frozen=True)
class Table:
    """A titled table of display strings, with an optional note under it."""

    key: str
    title: str
    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    note: str = ""


NORMS_NOTE = ("Norms: inf = the largest foot-frame force component (the paper's LP (c)), "
              "1 = the foot-frame 1-norm, 2 = Euclidean; - = the method has no norm option.")


def _rate(value: float | None) -> str:
    return "-" if value is None else pct(value)


def overview(rows: Sequence[OverviewRow], settings: str) -> Table:
    """The overview: per method, peaks, median solve time, verified and certified rates."""
    out = []
    for r in rows:
        name = f"({r.letter}) {r.method}" if r.letter else r.method
        out.append((name, r.paper or "-", r.friction or "-", norm_label(r.norm),
                    r.solver or "closed form", str(r.cases), str(r.stances),
                    fmt(r.peak_force), fmt(r.peak_epsilon), fmt(r.median_solve_ms),
                    _rate(r.verified), _rate(r.certified), _rate(r.tie_break),
                    str(r.solvers), _rate(r.verified_all), _rate(r.certified_all)))
    return Table(
        "overview", "Overview: every method at its own norm, under the pyramid",
        ("method", "from", "friction", "norm", "reference solver", "cases", "stances",
         "peak force / peak load", "peak epsilon", "median solve (ms)", "verified (%)",
         "certified (%)", "tie-break (%)", "solvers", "verified, all solvers (%)",
         "certified, all solvers (%)"),
        tuple(out),
        "One row per method: its variant under the paper's pyramid (the first friction model "
        "run if not) at the method's own norm, through its reference solver (most verified "
        f"answers; ties: highs, clarabel, scipy:highs), settings {settings!r}, every case. "
        "Peak force: the largest contact force |F_i| of any stance over its case's peak load "
        "(weight plus inertial force, the paper's normalisation). Peak epsilon: the largest "
        "friction ratio |tangential| / normal. Median solve: over every stance and "
        "repetition. Verified: forcedist's physical check of the answer (equilibrium, "
        "friction, limits, in newtons). Certified: status optimal with forcedist's own "
        "certificate (a native primal-dual certificate, the reliable route's dual bound, "
        "the bracket of min-friction-angle or the stability proof of (e)); - for a closed "
        "form, which has none. Tie-break: share of optimal answers on which the minimum-norm "
        "tie-break ran (per-leg forces then do not depend on the solver). " + NORMS_NOTE,
    )


def table2(t2: Table2) -> Table:
    """Table 2 as measured beside the paper's VAX 8500 times, with the ratios."""
    out = []
    for scheme, r in t2.rows.items():
        cells = (r.build4, r.solve4, r.build5, r.solve5)
        out.append((f"({scheme}) {r.description}", r.variant if r.run else r.method,
                    (r.solver or "closed form") if r.run else "not run", *map(fmt, cells),
                    fmt(r.average), fmt(r.paper_t4), fmt(r.paper_t5), fmt(r.paper_average),
                    fmt(t2.ours(scheme, "a")), fmt(t2.paper(scheme, "a")),
                    fmt(t2.ours(scheme, "c")), fmt(t2.paper(scheme, "c"))))
    ours = {k: r.average for k, r in t2.rows.items() if r.run}
    paper = {k: r.paper_average for k, r in t2.rows.items()}
    return Table(
        "table2", "Table 2: time per solve, measured here beside the paper's VAX 8500",
        ("scheme", "variant (norm in the name)", "solver", "build 4 legs (ms)",
         "solve 4 legs (ms)", "build 5 legs (ms)", "solve 5 legs (ms)", "average total (ms)",
         "paper t4 (s)", "paper t5 (s)", "paper average (s)", "ours / (a)", "paper / (a)",
         "ours / (c)", "paper / (c)"),
        tuple(out),
        "Each scheme's variant under the pyramid at its own norm, through its reference "
        "solver, settings " f"{t2.settings!r}, every case and repetition. Solve: median over "
        "the stances with 4 and 5 legs in support. Build: the largest build time (a problem "
        "is built once per contact count and cached, later solves only set parameters). "
        "Average: mean build + solve time over every stance, as the paper's average column; "
        "the ratios divide averages (the claims page quotes these same ratios). "
        + ordering_note(ours, paper),
    )


def ordering_note(ours: dict[str, float], paper: dict[str, float]) -> str:
    """Say whether the methods rank by average time here as in the paper's Table 2."""
    run = [k for k in ours if math.isfinite(ours[k])]
    mine = sorted(run, key=lambda k: ours[k])
    theirs = sorted(run, key=lambda k: paper[k])
    line = " < ".join(f"({k})" for k in mine)
    if mine == theirs:
        return f"Fastest to slowest here: {line}, the paper's order."
    return (f"Fastest to slowest here: {line}; the paper's order of the same methods: "
            + " < ".join(f"({k})" for k in theirs) + ".")


def timing_all(data: ReportData) -> Table:
    """Median build and solve time of every variant with every solver."""
    rows = data.timed
    counts = sorted(int(n) for n in np.unique(rows["n_support"].to_numpy()))
    g = Groups.of(rows, ("variant", "solver"))
    size, build = g.count(), g.reduce(rows["build_time_s"].to_numpy(), "max")
    n_support = rows["n_support"].to_numpy()
    solve = {n: g.reduce(np.where(n_support == n, rows["solve_time_s"].to_numpy(), np.nan),
                         "median") for n in counts}
    out = []
    for code in g.present():
        variant, solver = g.names(code)
        cells = [fmt(1e3 * float(build[code]))]
        cells += [fmt(1e3 * float(solve[n][code])) for n in counts]
        out.append((variant, solver or "-", str(int(size[code])), *cells))
    out.sort(key=lambda r: (variant_order(r[0]), r[1]))
    return Table(
        "timing", "Time per solve of every variant and solver",
        ("variant", "solver", "rows", "build (ms)",
         *(f"solve {n} legs (ms)" for n in counts)),
        tuple(out), "Build: the largest build time (once per contact count, then cached); "
        "solve: medians over stances and repetitions. " + NORMS_NOTE,
    )


def agreement(result: Agreement) -> Table:
    """Per variant: the largest relative difference between two solvers' optimal rows."""
    out = []
    for r in result.rows:
        out.append((r.variant, r.unit or "-", str(r.solvers), str(r.stances), str(r.compared),
                    fmt(r.objective), fmt(r.objective_abs), r.objective_where,
                    "yes" if r.objective_holds else "no",
                    fmt(r.force), fmt(r.force_n), r.force_where,
                    "yes" if r.force_holds else "no", str(r.differing_statuses)))
    tol = f"{AGREEMENT_TOL:g}"
    return Table(
        "agreement", "Solver agreement: largest relative difference between two optimal rows",
        ("variant (norm in the name)", "objective unit", "solvers", "stances",
         "stances compared", "objective: largest relative difference",
         "objective: absolute", "where (solvers)", f"objective within {tol}",
         "forces: largest relative difference", "forces: absolute (N)",
         "where (component)", f"forces within {tol}", "stances with differing statuses"),
        tuple(out),
        "Over the stances (case, stance index) where at least two solvers answered optimal, "
        "at the chosen settings and the first repetition. Relative difference between the "
        "largest and the smallest value: |a - b| / max(|a|, |b|, s), s 1 % of the stance's "
        "load |f| (weight plus inertial force) in the objective's unit (|f| for N, |f|^2 for "
        "N^2, 1 for a dimensionless objective), so that an objective near zero does not "
        "inflate it. "
        "The objective is the one each route reports (in the formulation's unit). Forces: "
        "each world force component of each leg, s = |f|; an optimum that is not unique "
        "(no tie-break, or (e)'s any-feasible set) can differ here without either answer "
        "being wrong. Closed-form methods have no solver and are left out.",
    )


def agreement_verdict(result: Agreement, brief: bool = False) -> str:
    """Does "no two optimal rows of one variant and stance differ by more than the
    tolerance" hold: on the objectives (the requirement) and on the forces; where not."""
    claim = (f"No two optimal rows of one variant and stance differ by more than "
             f"{result.tol:g} relative")
    if not result.rows:
        return f"{claim}: nothing to compare (no variant has two solvers)."
    n = len(result.rows)
    obj, forces = result.breaking, result.breaking_forces
    head = (f"{claim}: in the objective, " + ("holds for every variant" if not obj else
            f"does not hold for {len(obj)} of {n} variants") + "; in the forces, "
            + ("holds for every variant" if not forces else
               f"does not hold for {len(forces)} of {n} variants") + ".")
    if brief or not (obj or forces):
        return head
    parts = []
    if obj:
        parts.append("Objectives: " + "; ".join(
            f"{r.variant} {fmt(r.objective)} ({r.objective_where})" for r in obj) + ".")
    if forces:
        parts.append("Forces: " + "; ".join(
            f"{r.variant} {fmt(r.force)} ({r.force_where})" for r in forces) + ".")
    return " ".join([head, *parts])


def solver_statuses(counts: pd.DataFrame) -> Table:
    """Status counts and the rates of verified and certified answers of each solver."""
    out = []
    for solver, r in counts.iterrows():
        cells = [str(int(r.get(s, 0))) for s in STATUS_ORDER]
        out.append((str(solver) or "- (closed form)", str(int(r["rows"])), *cells,
                    pct(r["verified"]), "-" if not solver else pct(r["certified"])))
    return Table("statuses", "Statuses, verified and certified answers per solver",
                 ("solver", "rows", *STATUS_ORDER, "verified (%)", "certified (%)"),
                 tuple(out), "Every variant and case at the chosen settings.")


def failures(groups: pd.DataFrame, limit: int = 40) -> Table:
    """Failed rows (error, inaccurate) grouped by solver, variant, status and reason.

    ``groups``: :func:`forcedist.reports.numbers.failure_groups` (reasons that
    differ only in their numbers form one group, shown by its first message).
    """
    out = [(str(s) or "-", str(v), str(st), str(m)[:200] or "-", str(n))
           for s, v, st, m, n in zip(groups["solver"], groups["variant"], groups["status"],
                                     groups["message"], groups["rows"], strict=True)]
    out.sort(key=lambda r: (-int(r[4]), r))
    note = f"{len(out) - limit} more groups not shown." if len(out) > limit else ""
    return Table("failures", "Failures and their reasons",
                 ("solver", "variant", "status", "reason (first of the group)", "rows"),
                 tuple(out[:limit]), note)


def pyramid_vs_cone(rows: Sequence[FrictionRow]) -> Table:
    """What each linearised friction model loses against the cone, same method and norm."""
    out = []
    for r in rows:
        out.append((r.method, norm_label(r.norm), r.linearised, r.unit or "-", r.tie_break,
                    str(r.stances), str(r.both), fmt(r.median), fmt(r.largest),
                    fmt(r.median_rel), fmt(r.largest_rel), str(r.rejects), str(r.reverse),
                    f"{fmt(r.peak_force_lin)} / {fmt(r.peak_force_cone)}",
                    f"{fmt(r.peak_eps_lin)} / {fmt(r.peak_eps_cone)}"))
    return Table(
        "pyramid-cone", "Pyramid vs cone: what linearising friction costs, same method and norm",
        ("method", "norm", "linearisation", "objective unit", "tie-break (lin / cone)",
         "stances", "both optimal", "median difference", "largest |difference|",
         "median relative", "largest |relative|", "rejected, cone accepts",
         "accepted, cone rejects", "peak force / peak load (lin / cone)",
         "peak epsilon (lin / cone)"),
        tuple(out),
        "Each row pairs two variants of one method at one norm, differing only in the "
        "friction model, each through its reference solver, joined stance by stance. "
        "Difference = linearised optimum minus cone optimum, in the objective's unit; "
        "relative: over |cone optimum| (left out where that is below 1e-6 of the load). "
        "Tie-break: share of optimal answers with the minimum-norm tie-break (the peaks "
        "compare forces, which are unique only with it). " + NORMS_NOTE,
    )


def claims(claims: dict[str, Any] | None) -> Table | None:
    """The claims page: each claim, its unit, the paper's number, ours, the band, the verdict."""
    if not claims:
        return None
    verdict = {True: "holds", False: "does not hold", None: "reported"}
    rows = tuple((str(c.get("claim", "")), str(c.get("unit", "-")), str(c.get("paper", "")),
                  str(c.get("forcedist", "")), str(c.get("band", "-")),
                  verdict.get(c.get("holds"), "reported"), str(c.get("note", "")))
                 for c in claims.get("claims", []))
    return Table("claims", "Paper vs forcedist",
                 ("claim", "unit", "paper", "forcedist", "band", "verdict", "why"), rows,
                 str(claims.get("note", "")))


def variant_solvers(stats: pd.DataFrame, variant: str, reference: str) -> Table:
    """One variant's solvers: rows, optimal, verified, certified, median solve time."""
    out = []
    if variant in set(stats.index.get_level_values(0).astype(str)):
        sel = stats.xs(variant, level=0)
        for solver, r in sel.iterrows():
            name = str(solver) or "closed form"
            out.append((name + (" (drawn)" if str(solver) == reference else ""),
                        str(int(r["rows"])), str(int(r["optimal"])), str(int(r["verified"])),
                        "-" if not solver else str(int(r["certified"])),
                        fmt(r["median_ms"])))
    return Table(f"solvers-{_slug(variant)}", f"Solvers of {variant}",
                 ("solver", "rows", "optimal", "verified", "certified", "median solve (ms)"),
                 tuple(out))


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")


def slug(text: str) -> str:
    """A name usable in an HTML id (lower case, dashes)."""
    return _slug(text)


def regions_loss(loss: pd.DataFrame) -> Table:
    """Per friction model: its region's area against the cone's, over every stance."""
    out = []
    for _, r in loss.iterrows():
        out.append((str(r["friction"]), str(int(r["stances"])), fmt(r["area_median"]),
                    fmt(r["area_min"]), fmt(r["area_max"]), pct(r["loss_median"]),
                    pct(r["loss_min"]), pct(r["loss_max"]), fmt(100 * r["margin_min"])))
    return Table(
        "region-loss", "Support region area against the cone's, every stance of the walk",
        ("friction model", "stances", "area median (m²)", "area min (m²)", "area max (m²)",
         "area lost vs cone: median (%)", "min (%)", "max (%)", "smallest CoM margin (cm)"),
        tuple(out),
        "Inner (conservative) polygons of the iterative projection, converged to 0.1 % in "
        "area; lost = 1 - area / cone's area, stance by stance. CoM margin: signed distance "
        "of the CoM to the region's boundary (negative: outside).")
