"""The claims of Kumar & Waldron (1990) behind Fig. 4 and Table 2, checked on a results table.

The paper's terrain was random and is not given, so its figures are reproduced
as the claims they support: orderings and bands, one value per terrain seed,
with the tolerance of each claim stated once, in :data:`CLAIMS`.  Each claim
has one unit (a fraction of the peak load, a ratio of two methods' peaks, a
share of stances, a rank correlation), in which the paper's number, ours and
the band are all given.  Forces are fractions of the case's peak load (the
largest |f| over the walk, weight plus inertial force), as the paper
normalises.  The rows used are the paper's methods (a)-(f) under the paper's
pyramid (each at its own norm: (b) and (c) at ``inf``), at the instants just
before and after lift-off and touch-down, through each variant's reference
solver (:mod:`forcedist.reports.data`; the LPs use the tie-break, so the
per-leg forces do not depend on it).

The paper's numbers are about its robot, the ASV: the claims are measured on
the cases whose robot is ``asv`` only.  The Table 2 ratios of the claims page
are those of :func:`forcedist.reports.numbers.table2`, the same numbers the
Table 2 section shows.

:func:`evaluate_claims` turns a table into the ``claims.json`` structure that
the report renders as its "paper vs forcedist" page; ``tests/paper`` asserts
each claim on a reduced run of the shipped spec.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from forcedist.reports.data import (
    PAPER_ROBOT,
    REFERENCE_SOLVERS,
    ReportData,
    fmt,
    from_frame,
    peak_loads,
    variant_label,
)
from forcedist.reports.numbers import TIME_RATIOS, Table2, table2

__all__ = ["CLAIMS", "MU", "PAPER_EVENTS", "PAPER_METHODS", "REFERENCE_SOLVERS", "CaseData",
           "Claim", "case_data", "evaluate_claims", "format_value"]

#: The paper's methods and the rows that stand for them: (method, norm).
PAPER_METHODS: dict[str, tuple[str, str]] = {
    "a": ("equilibrating", ""),
    "b": ("interaction-lp", "inf"),
    "c": ("min-max-force", "inf"),
    "d": ("max-margin", ""),
    "e": ("feasibility", ""),
    "f": ("variable-compliance", ""),
}
PAPER_EVENTS = ("liftoff-before", "liftoff-after", "touchdown-before", "touchdown-after")
MU = 0.4


@dataclass
class CaseData:
    """The rows of one case (one terrain seed) for the paper's methods.

    Attributes
    ----------
    case, seed, terrain
        The case's name, terrain seed and kind (``flat`` is the paper's even terrain).
    rows
        Method letter to its rows, one per stance, sorted by stance.
    legs
        Leg names of the robot.
    peak_load
        The largest |f| over the case's stances (N).
    """

    case: str
    seed: int
    terrain: str
    rows: dict[str, pd.DataFrame]
    legs: list[str]
    peak_load: float

    def forces(self, letter: str) -> np.ndarray:
        """World forces (stances, legs, 3), NaN for legs in swing."""
        r = self.rows[letter]
        return np.stack([r[[f"{q}.{leg}" for q in ("fx", "fy", "fz")]].to_numpy(float)
                         for leg in self.legs], axis=1)

    def leg(self, letter: str, quantity: str) -> np.ndarray:
        """A per-leg quantity (``fn``, ``eps``) as (stances, legs)."""
        return self.rows[letter][[f"{quantity}.{leg}" for leg in self.legs]].to_numpy(float)

    def peak(self, letter: str) -> float:
        """Largest contact force over the walk, as a fraction of the peak load."""
        return float(self.rows[letter]["max_force"].max() / self.peak_load)

    def epsilon(self, letter: str) -> float:
        """Largest friction ratio epsilon over the walk."""
        return float(self.rows[letter]["max_friction_ratio"].max())


@dataclass(frozen=True)
class Claim:
    """One claim of the paper, how it is measured, and the band it must meet.

    Attributes
    ----------
    id
        Short name (also the test's id).
    method
        The paper's method letter(s).
    text
        The claim as the paper makes it.
    unit
        The one unit of the paper's number, ours and the band (``%``-units are
        shares, shown as percentages).
    paper
        The paper's number in that unit, as text (``< 0.875``, ``about 0.6``).
    paper_value
        That number, when the paper gives one (``None``: qualitative).
    measure
        One value per case (terrain seed), in ``unit``.
    band
        The test each seed's value must pass; ``None`` for a value that is
        reported, not asserted.
    band_text
        The band in the unit (``0.30 to 0.50``, ``< 1``).
    tolerance
        Why the band is what it is (why the claim holds when it does).
    ordering
        The band tests an ordering (or a sign), not the paper's number: the
        page then says how far ours is from the paper's number.
    even
        Measured on even (flat) terrain cases instead of the uneven ones.
    """

    id: str
    method: str
    text: str
    unit: str
    paper: str
    paper_value: float | None
    measure: Callable[[CaseData], float]
    band: Callable[[float], bool] | None
    band_text: str
    tolerance: str
    ordering: bool = False
    even: bool = False

    def applies(self, case: CaseData) -> bool:
        """True for the cases this claim is measured on."""
        return (case.terrain == "flat") == self.even

    def holds(self, values: list[float]) -> bool | None:
        """True when every seed's value lies in the band; ``None`` when reported only."""
        if self.band is None or not values:
            return None
        return all(self.band(v) for v in values)


def _max(values: np.ndarray, axis: int | None = None) -> Any:
    """The largest finite value (along ``axis``), NaN where there is none (no warning)."""
    values = np.asarray(values, dtype=float)
    filled = np.where(np.isnan(values), -np.inf, values)
    out = filled.max(axis=axis) if values.size else np.float64(np.nan)
    return np.where(np.isneginf(out), np.nan, out)


def _interaction_ratio(c: CaseData) -> float:
    """Largest interaction force component over the largest equilibrating force, per stance.

    The component is method (b)'s own measure, its objective: the largest
    foot-frame component of the interaction forces q_h (see
    :mod:`forcedist.formulations.interaction_lp`).  The largest over the walk.
    """
    objective = c.rows["b"]["objective"].to_numpy(float)
    largest_equilibrating = c.rows["a"]["max_force"].to_numpy(float)
    return float(_max(objective / largest_equilibrating))


def _interaction_magnitude(c: CaseData) -> float:
    """Largest |F_b - F_a| (a vector magnitude) over the largest |F_a|, per stance."""
    a, b = c.forces("a"), c.forces("b")
    interaction = _max(np.linalg.norm(b - a, axis=2), axis=1)
    return float(_max(interaction / _max(np.linalg.norm(a, axis=2), axis=1)))


def _on_side_constraints(c: CaseData) -> float:
    """Share of stances where some loaded contact lies on a pyramid facet (eps >= mu/sqrt2)."""
    eps = c.leg("c", "eps")
    answered = np.isfinite(eps).any(axis=1)
    return float(np.mean(_max(eps[answered], axis=1) >= 0.999 * MU / math.sqrt(2)))


def _unloading_correlation(c: CaseData) -> float:
    """Correlation of a leg's (a) friction ratio with its (f)/(a) normal-force ratio.

    Under method (a) a leg's epsilon is, to first order, the tangent of the angle
    between its foothold normal and the wrench axis (the in-plane forces are
    small): a poor foothold has a high epsilon.  Method (f) should unload such
    legs, so the correlation over (stance, leg) pairs is negative.
    """
    eps_a = c.leg("a", "eps").ravel()
    change = (c.leg("f", "fn") / c.leg("a", "fn")).ravel()
    ok = np.isfinite(eps_a) & np.isfinite(change)
    first = pd.Series(eps_a[ok]).rank()
    second = pd.Series(change[ok]).rank()
    return float(first.corr(second))


def _f_minus_a(c: CaseData) -> float:
    """Largest |F_f - F_a| over legs and stances, over the peak load."""
    return float(_max(np.abs(c.forces("f") - c.forces("a"))) / c.peak_load)


def _verified(letter: str) -> Callable[[CaseData], float]:
    return lambda c: float(c.rows[letter]["verified"].mean())


def _stable(c: CaseData) -> float:
    return float((c.rows["e"]["status"] == "optimal").mean())


_PYRAMID_EDGE = MU / math.sqrt(2)

CLAIMS: tuple[Claim, ...] = (
    Claim("a-peak-force", "a", "equilibrating forces only: peak leg load about 40 % of the "
          "peak load (leg 2)", "fraction of the peak load", "0.40", 0.40,
          lambda c: c.peak("a"), lambda v: 0.30 <= v <= 0.50, "0.30 to 0.50",
          "the paper's 0.40 within +-25 %: the peak is set by the support pattern (4 legs, "
          "the weight shared by a few legs), not by the terrain; +-25 % covers our "
          "approximate ASV geometry"),
    Claim("a-epsilon-high", "a", "the friction ratio epsilon is high, almost 0.6, because (a) "
          "ignores the terrain", "friction ratio epsilon", "almost 0.6", 0.6,
          lambda c: c.epsilon("a"), lambda v: v > _PYRAMID_EDGE, f"> {_PYRAMID_EDGE:.3f}",
          "above mu/sqrt2 (it breaks the pyramid the LPs respect) on every seed: how high "
          "depends on the steepest foothold of the walk, which our seeded terrain sets",
          ordering=True),
    Claim("b-interaction-small", "b", "interaction forces are under 20 % of the largest "
          "equilibrating force", "fraction of the largest equilibrating force", "< 0.20",
          0.20, _interaction_ratio, lambda v: v < 0.20, "< 0.20",
          "the paper's bound itself, on every seed: the largest foot-frame interaction "
          "component (the objective of (b)) over the stance's largest equilibrating force; "
          "the next line gives the stricter vector magnitude |F_b - F_a|"),
    Claim("b-interaction-magnitude", "b", "(the same, measured as vector magnitudes; the "
          "paper does not say which components)",
          "fraction of the largest equilibrating force", "< 0.20", 0.20,
          _interaction_magnitude, None, "reported only",
          "not asserted: the paper's measure is a component"),
    Claim("b-friction-met", "b", "the interaction forces bring every friction ratio within "
          "the limit", "% of stances verified", "100", 1.0, _verified("b"),
          lambda v: v == 1.0, "100",
          "every stance verified: friction within 1e-6 of the load"),
    Claim("c-peak-below-a", "c", "minimising the largest component gives smaller peak forces "
          "than (a): under 35 % against 40 %", "ratio (c)/(a) of peak forces",
          "< 0.875 (0.35 / 0.40)", 0.35 / 0.40, lambda c: c.peak("c") / c.peak("a"),
          lambda v: v < 1.0, "< 1",
          "an ordering, on every seed: (c) below (a); the paper's 35 % and 40 % come from "
          "its own terrain and robot, so the size of the gap is not asserted",
          ordering=True),
    Claim("c-on-side-constraints", "c", "the solutions lie on the side constraints "
          "(epsilon 0.48 in the paper)", "% of stances with a contact on a pyramid facet",
          "100 (every solution)", 1.0, _on_side_constraints, lambda v: v >= 0.9, ">= 90",
          f"a contact with epsilon >= mu/sqrt2 = {_PYRAMID_EDGE:.3f} on >= 90 % of stances "
          "of every seed. The paper's 0.48 cannot come from the inscribed pyramid measured "
          "against the normal, which caps epsilon at mu = 0.4 (see docs/paper.md)"),
    Claim("d-epsilon-below-c", "d", "maximising the distance from the side constraints gives "
          "much lower friction ratios than (c): 0.36 against 0.48",
          "ratio (d)/(c) of peak epsilon", "0.75 (0.36 / 0.48)", 0.36 / 0.48,
          lambda c: c.epsilon("d") / c.epsilon("c"), lambda v: v <= 0.9, "<= 0.9",
          "an ordering with a margin, on every seed: (d) at least 10 % below (c)",
          ordering=True),
    Claim("d-peak-above-c", "d", "at the price of higher peak forces: about 50 % against "
          "under 35 %", "ratio (d)/(c) of peak forces", "> 1.43 (0.50 / 0.35)", 0.50 / 0.35,
          lambda c: c.peak("d") / c.peak("c"), lambda v: v > 1.0, "> 1",
          "an ordering, on every seed: (d) above (c)", ordering=True),
    Claim("e-stability", "e", "Phase I finds a feasible force set and so answers stability",
          "% of stances found feasible", "100 (the walk is stable)", 1.0, _stable,
          lambda v: v == 1.0, "100",
          "every stance of the statically stable walk found feasible (status optimal); "
          "the unstable verdict is tested in tests/formulations"),
    Claim("f-unloads-poor-footholds", "f", "on uneven terrain it moves load away from the legs "
          "with poor footholds (legs 2 and 5 unload, 1 and 6 take more)",
          "rank correlation", "negative (qualitative)", None, _unloading_correlation,
          lambda v: v < -0.3, "< -0.3",
          "on every seed, the rank correlation between a leg's (a) epsilon (its foothold's "
          "tilt from the wrench axis) and its (f)/(a) normal-force ratio is clearly "
          "negative", ordering=True),
    Claim("f-equals-a-on-even-terrain", "f", "identical to (a) on even terrain",
          "largest |F_f - F_a| / peak load", "0 (identical)", 0.0, _f_minus_a,
          lambda v: v < 1e-9, "< 1e-9",
          "round-off only, on a flat-ground walk", even=True),
)


def _percent(unit: str) -> bool:
    return unit.startswith("%")


def format_value(value: float, unit: str) -> str:
    """A claim's value in its unit: shares as percentages, others to 3 digits."""
    if not math.isfinite(value):
        return "-"
    if _percent(unit):
        return f"{100 * value:.3g}"
    if value != 0 and abs(value) < 1e-3:
        return f"{value:.1e}"
    return f"{value:.3g}"


def _summary(values: list[float], unit: str) -> str:
    if not values:
        return "no rows"
    v = np.asarray(values, dtype=float)
    if len(v) == 1:
        return format_value(float(v[0]), unit)
    if format_value(float(v.min()), unit) == format_value(float(v.max()), unit):
        return f"{format_value(float(v[0]), unit)} on every seed"
    return (f"{format_value(float(np.median(v)), unit)} "
            f"({format_value(float(v.min()), unit)} to {format_value(float(v.max()), unit)})")


def case_data(data: ReportData | pd.DataFrame) -> list[CaseData]:
    """The paper's methods' rows, one :class:`CaseData` per ASV case that has all of them.

    Per method letter: the variant (method, pyramid, the method's norm of
    :data:`PAPER_METHODS`) through its reference solver, at the chosen settings
    and the first repetition, the paper's event instants only.
    """
    if isinstance(data, pd.DataFrame):
        data = from_frame(data)
    chosen: dict[str, tuple[str, str, str]] = {}
    for letter, (method, norm) in PAPER_METHODS.items():
        variant = variant_label(method, "pyramid", norm)
        if variant in data.reference:
            chosen[letter] = (method, norm, data.reference[variant])
    if len(chosen) < len(PAPER_METHODS):
        return []
    ref = data.reference_rows()  # the chosen solvers are the variants' reference solvers
    paper = {variant_label(m, "pyramid", n) for m, n, _ in chosen.values()}
    mask = ((ref["robot"] == PAPER_ROBOT) & ref["event"].isin(PAPER_EVENTS)
            & ref["variant"].isin(paper)).to_numpy()
    columns = ["case", "terrain", "seed", "stance_id", "method", "norm", "solver", "load",
               "status", "verified", "objective", "max_force", "max_friction_ratio"]
    wanted = ref.loc[mask, columns]
    if wanted.empty:
        return []
    rows = wanted.join(data.take(data.leg_columns(), wanted))
    peaks = peak_loads(data.table)
    out = []
    for case, group in rows.groupby("case", observed=True, sort=True):
        picked = {}
        for letter, (method, norm, solver) in chosen.items():
            sel = group[(group["method"] == method) & (group["norm"] == norm)
                        & (group["solver"] == solver)]
            if sel.empty:
                break
            picked[letter] = sel.sort_values("stance_id")
        if len(picked) < len(PAPER_METHODS):
            continue
        first = group.iloc[0]
        out.append(CaseData(str(case), int(first["seed"]), str(first["terrain"]), picked,
                            list(data.legs), peaks[str(case)]))
    return out


def evaluate_claims(data: ReportData | pd.DataFrame,
                    times: Table2 | None = None) -> dict[str, Any]:
    """Every claim on every ASV case of the table: the ``claims.json`` structure of the report.

    ``times`` is the report's :func:`forcedist.reports.numbers.table2` (computed
    when not given): the Table 2 ratios of the claims page are its numbers.

    Returns
    -------
    dict
        ``{"claims": [{"id", "claim", "unit", "paper", "forcedist", "band",
        "holds", "note", "values"}], "note": ..., "cases": [...]}``; ``holds`` is
        ``None`` where the table lacks the rows or the claim is reported only.
    """
    if isinstance(data, pd.DataFrame):
        data = from_frame(data)
    cases = case_data(data)
    entries = []
    for claim in CLAIMS:
        values = [claim.measure(c) for c in cases if claim.applies(c)]
        entries.append({
            "id": claim.id, "claim": f"({claim.method}) {claim.text}", "unit": claim.unit,
            "paper": claim.paper, "forcedist": _summary(values, claim.unit),
            "band": claim.band_text, "holds": claim.holds(values),
            "note": _note(claim, values), "values": values,
        })
    if cases:
        times = times if times is not None else table2(data)
        for num, den in TIME_RATIOS:
            ours, paper = times.ours(num, den), times.paper(num, den)
            if not math.isfinite(ours):
                continue
            same = (ours > 1) == (paper > 1)
            entries.append({
                "id": f"time-{num}-over-{den}",
                "claim": f"Table 2: average time of ({num}) over that of ({den})",
                "unit": "ratio of average times", "paper": fmt(paper),
                "forcedist": fmt(ours), "band": "reported only", "holds": None,
                "note": "measured, not asserted (the same numbers as Table 2 above): "
                        + ("the same side of 1 as the paper's" if same else
                           "the other side of 1 from the paper's (see docs/paper.md)"),
                "values": [ours],
            })
    seeds = ", ".join(f"{c.terrain} {c.seed}" for c in cases) or "none"
    return {"claims": entries, "cases": [c.case for c in cases],
            "note": f"ASV cases, terrain seeds {seeds}; values are the median and range "
                    "over seeds, in each claim's unit"}


def _note(claim: Claim, values: list[float]) -> str:
    """Why the claim holds (its band's reason), and how far ours is from the paper's number."""
    note = claim.tolerance
    if claim.ordering and claim.paper_value and values:
        ours = float(np.median(values))
        change = ours / claim.paper_value - 1.0
        note += (f". The paper's number {format_value(claim.paper_value, claim.unit)} is "
                 f"{'matched' if abs(change) <= 0.1 else 'not matched'}: ours is "
                 f"{100 * change:+.0f} % from it")
    return note
