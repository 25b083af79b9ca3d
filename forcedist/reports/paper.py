"""The claims of Kumar & Waldron (1990) behind Fig. 4 and Table 2, checked on a results table.

The paper's terrain was random and is not given, so its figures are reproduced
as the claims they support: orderings and bands, one value per terrain seed,
with the tolerance of each claim stated once, in :data:`CLAIMS`.  Forces are
fractions of the case's peak load (the largest |f| over the walk, weight plus
inertial force), as the paper normalises.  The rows used are the paper's
methods (a)-(f) under the paper's pyramid, at the instants just before and
after lift-off and touch-down, solved by one reference route per method
(:data:`REFERENCE_SOLVERS`; the LPs use the tie-break, so the per-leg forces do
not depend on it).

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

#: The paper's methods and the rows that stand for them: (method, norm).
PAPER_METHODS: dict[str, tuple[str, str]] = {
    "a": ("equilibrating", ""),
    "b": ("interaction-lp", "inf"),
    "c": ("min-max-force", "inf"),
    "d": ("max-margin", ""),
    "e": ("feasibility", ""),
    "f": ("variable-compliance", ""),
}
#: Routes whose rows stand for an optimisation method, in order of preference.
REFERENCE_SOLVERS = ("highs", "clarabel", "scipy:highs")
PAPER_EVENTS = ("liftoff-before", "liftoff-after", "touchdown-before", "touchdown-after")
MU = 0.4

#: The ratios of Table 2's average times (VAX 8500) that the issue and the text quote.
PAPER_RATIOS = {("b", "c"): 4.7, ("d", "c"): 2.8, ("e", "c"): 0.58, ("c", "a"): 44.0,
                ("f", "a"): 1.61}


@dataclass
class CaseData:
    """The rows of one case (one terrain seed) for the paper's methods.

    Attributes
    ----------
    seed, terrain
        The case's terrain seed and kind (``flat`` is the paper's even terrain).
    rows
        Method letter to its rows, one per stance, sorted by stance.
    legs
        Leg names of the robot.
    peak_load
        The largest |f| over the case's stances (N).
    """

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
    paper
        The paper's number, as text.
    measure
        One value per case (terrain seed).
    band
        The tolerance: a test of every seed's value; ``None`` for a value that is
        reported, not asserted.
    tolerance
        The band in words, and why it is that wide.
    even
        Measured on even (flat) terrain cases instead of the uneven ones.
    """

    id: str
    method: str
    text: str
    paper: str
    measure: Callable[[CaseData], float]
    band: Callable[[float], bool] | None
    tolerance: str
    even: bool = False

    def applies(self, case: CaseData) -> bool:
        """True for the cases this claim is measured on."""
        return (case.terrain == "flat") == self.even

    def holds(self, values: list[float]) -> bool | None:
        """True when every seed's value lies in the band; ``None`` when reported only."""
        if self.band is None or not values:
            return None
        return all(self.band(v) for v in values)


def _interaction_ratio(c: CaseData) -> float:
    """Largest interaction force component over the largest equilibrating force, per stance.

    The component is method (b)'s own measure, its objective: the largest
    foot-frame component of the interaction forces q_h (see
    :mod:`forcedist.formulations.interaction_lp`).  The largest over the walk.
    """
    objective = c.rows["b"]["objective"].to_numpy(float)
    largest_equilibrating = c.rows["a"]["max_force"].to_numpy(float)
    return float(np.nanmax(objective / largest_equilibrating))


def _interaction_magnitude(c: CaseData) -> float:
    """Largest |F_b - F_a| (a vector magnitude) over the largest |F_a|, per stance."""
    a, b = c.forces("a"), c.forces("b")
    interaction = np.nanmax(np.linalg.norm(b - a, axis=2), axis=1)
    return float(np.nanmax(interaction / np.nanmax(np.linalg.norm(a, axis=2), axis=1)))


def _on_side_constraints(c: CaseData) -> float:
    """Fraction of stances where some loaded contact lies on a pyramid facet (eps >= mu/sqrt2)."""
    eps = c.leg("c", "eps")
    return float(np.mean(np.nanmax(eps, axis=1) >= 0.999 * MU / math.sqrt(2)))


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
    return float(np.nanmax(np.abs(c.forces("f") - c.forces("a"))) / c.peak_load)


def _verified(letter: str) -> Callable[[CaseData], float]:
    return lambda c: float(c.rows[letter]["verified"].mean())


def _stable(c: CaseData) -> float:
    return float((c.rows["e"]["status"] == "optimal").mean())


CLAIMS: tuple[Claim, ...] = (
    Claim("a-peak-force", "a", "equilibrating forces only: peak leg load about 40 % of the "
          "peak load (leg 2)", "0.40", lambda c: c.peak("a"), lambda v: 0.30 <= v <= 0.50,
          "0.30-0.50: the peak is set by the support pattern (4 legs, the weight shared "
          "by a few legs), not by the terrain; +-25 % covers our approximate ASV geometry"),
    Claim("a-epsilon-high", "a", "the friction ratio epsilon is high, almost 0.6, because (a) "
          "ignores the terrain", "almost 0.6", lambda c: c.epsilon("a"),
          lambda v: v > MU / math.sqrt(2),
          "> mu/sqrt2 = 0.283 (breaks the pyramid the LPs respect) on every seed: how high "
          "depends on the steepest foothold of the walk, which our seeded terrain sets"),
    Claim("b-interaction-small", "b", "interaction forces are under 20 % of the largest "
          "equilibrating force", "< 0.20", _interaction_ratio, lambda v: v < 0.20,
          "< 0.20 on every seed: the largest foot-frame interaction component (the objective "
          "of (b)) over the stance's largest equilibrating force; the page also gives the "
          "stricter vector magnitude |F_b - F_a| (b-interaction-magnitude, not asserted)"),
    Claim("b-interaction-magnitude", "b", "(the same, measured as vector magnitudes; the "
          "paper does not say which components)", "< 0.20", _interaction_magnitude,
          None, "reported only, not asserted: the paper's measure is a component"),
    Claim("b-friction-met", "b", "the interaction forces bring every friction ratio within "
          "the limit", "all met", _verified("b"), lambda v: v == 1.0,
          "every stance verified: friction within 1e-6 of the load"),
    Claim("c-peak-below-a", "c", "minimising the largest component gives smaller peak forces "
          "than (a): under 35 % against 40 %", "< 0.35",
          lambda c: c.peak("c") / c.peak("a"), lambda v: v < 1.0,
          "ratio (c)/(a) of peak forces < 1 on every seed (an ordering: the paper's 35 % "
          "and 40 % come from its own terrain)"),
    Claim("c-on-side-constraints", "c", "the solutions lie on the side constraints "
          "(epsilon 0.48 in the paper)", "0.48", _on_side_constraints, lambda v: v >= 0.9,
          ">= 90 % of stances have a contact on a pyramid facet (epsilon >= mu/sqrt2 = "
          "0.283). The paper's 0.48 cannot come from the inscribed pyramid measured against "
          "the normal, which caps epsilon at mu = 0.4 (see docs/paper.md)"),
    Claim("d-epsilon-below-c", "d", "maximising the distance from the side constraints gives "
          "much lower friction ratios than (c): 0.36 against 0.48", "0.36 / 0.48 = 0.75",
          lambda c: c.epsilon("d") / c.epsilon("c"), lambda v: v <= 0.9,
          "ratio (d)/(c) of the largest epsilon <= 0.9 on every seed (the paper: 0.75)"),
    Claim("d-peak-above-c", "d", "at the price of higher peak forces: about 50 % against "
          "under 35 %", "0.50 / 0.35", lambda c: c.peak("d") / c.peak("c"), lambda v: v > 1.0,
          "ratio (d)/(c) of peak forces > 1 on every seed"),
    Claim("e-stability", "e", "Phase I finds a feasible force set and so answers stability",
          "feasible", _stable, lambda v: v == 1.0,
          "every stance of the statically stable walk found feasible (status optimal); "
          "the unstable verdict is tested in tests/formulations"),
    Claim("f-unloads-poor-footholds", "f", "on uneven terrain it moves load away from the legs "
          "with poor footholds (legs 2 and 5 unload, 1 and 6 take more)", "qualitative",
          _unloading_correlation, lambda v: v < -0.3,
          "rank correlation between a leg's (a) epsilon (its foothold's tilt from the wrench "
          "axis) and its (f)/(a) normal-force ratio < -0.3 on every seed"),
    Claim("f-equals-a-on-even-terrain", "f", "identical to (a) on even terrain",
          "identical", _f_minus_a, lambda v: v < 1e-9,
          "largest |F_f - F_a| < 1e-9 of the peak load on a flat-ground walk (round-off)",
          even=True),
)


def case_data(table: pd.DataFrame) -> list[CaseData]:
    """The paper's methods' rows, one :class:`CaseData` per case that has all of them."""
    rows = table[(table["friction"] == "pyramid") & (table["repeat"] == 0)
                 & table["event"].isin(PAPER_EVENTS)]
    if "settings" in rows and (rows["settings"] == "default").any():
        rows = rows[rows["settings"] == "default"]
    out = []
    for _, group in rows.groupby(["case", "seed"], sort=True):
        chosen = {}
        for letter, (method, norm) in PAPER_METHODS.items():
            sel = group[(group["method"] == method) & (group["norm"] == norm)]
            if sel.empty:
                break
            solvers = [s for s in ("", *REFERENCE_SOLVERS) if (sel["solver"] == s).any()]
            solver = solvers[0] if solvers else sorted(sel["solver"].unique())[0]
            chosen[letter] = sel[sel["solver"] == solver].sort_values("stance_id")
        if len(chosen) < len(PAPER_METHODS):
            continue
        legs = [c.split(".", 1)[1] for c in table.columns if c.startswith("fn.")]
        first = group.iloc[0]
        out.append(CaseData(int(first["seed"]), str(first["terrain"]), chosen, legs,
                            float(group["load"].max())))
    return out


def time_ratios(cases: list[CaseData]) -> dict[str, float]:
    """Median build + solve time of each paper method (s), from the cases' reference rows."""
    times: dict[str, list[float]] = {}
    for c in cases:
        if c.terrain == "flat":
            continue
        for letter, r in c.rows.items():
            times.setdefault(letter, []).extend((r["build_time_s"] + r["solve_time_s"]).tolist())
    return {k: float(np.median(v)) for k, v in times.items()}


def evaluate_claims(table: pd.DataFrame) -> dict[str, Any]:
    """Every claim on every case of ``table``: the ``claims.json`` structure of the report.

    Returns
    -------
    dict
        ``{"claims": [{"claim", "paper", "forcedist", "holds", "note", "id", "values"}],
        "note": ...}``; ``holds`` is ``None`` where the table lacks the rows.
    """
    cases = case_data(table)
    entries = []
    for claim in CLAIMS:
        values = [claim.measure(c) for c in cases if claim.applies(c)]
        entries.append({
            "id": claim.id,
            "claim": f"({claim.method}) {claim.text}",
            "paper": claim.paper,
            "forcedist": _summary(values),
            "holds": claim.holds(values),
            "note": claim.tolerance,
            "values": values,
        })
    times = time_ratios(cases)
    for (num, den), paper in PAPER_RATIOS.items():
        if num in times and den in times:
            ours = times[num] / times[den]
            entries.append({
                "id": f"time-{num}-over-{den}",
                "claim": f"Table 2: time of ({num}) over time of ({den})",
                "paper": f"{paper:g}x",
                "forcedist": f"{ours:.3g}x",
                "holds": None,
                "note": "measured, not asserted: ordering "
                        + ("as the paper's" if (ours > 1) == (paper > 1) else
                           "differs from the paper's (see docs/paper.md)"),
                "values": [ours],
            })
    seeds = ", ".join(f"{c.terrain} {c.seed}" for c in cases) or "none"
    return {"claims": entries,
            "note": f"terrain seeds {seeds}; values are the median and range over seeds"}


def _summary(values: list[float]) -> str:
    if not values:
        return "no rows"
    v = np.asarray(values)
    if len(v) == 1:
        return f"{v[0]:.3g}"
    return f"{np.median(v):.3g} ({v.min():.3g} to {v.max():.3g})"
