"""Stability verdicts on knife-edge stances (issue 11): never wrong, definite by default.

Stances 1e-3, 1e-5 and 1e-7 (relative) either side of their stability limit, pyramid
and cone (:mod:`knife`).  On every installed route capable of the margin problem's
class, no verdict is wrong: a stable stance is never ``infeasible`` (nor ``unstable``),
an unstable one never ``optimal`` (nor ``stable``).  The default route is definite
(the true verdict) at 1e-3 and 1e-5.  A small set runs in ``make test``; the full set
(100 lines, 600 stances per friction model) with ``pytest -m knife``.
"""

from __future__ import annotations

import numpy as np
import pytest
from knife import Knife, independent_margin, knife_edges

import forcedist
from forcedist.solvers import capable_solvers

SMALL = 8
FULL = 100


def _routes(friction: str) -> list[str]:
    return capable_solvers("LP" if friction == "pyramid" else "SOCP")


def _check(knife: Knife, route: str | None) -> forcedist.Solution:
    sol = forcedist.solve(knife.stance, "feasibility", friction=knife.line.friction,
                          solver=route)
    verdict = sol.extras.get("verdict")
    if knife.stable:
        assert sol.status != "infeasible" and verdict != "unstable", (knife.label, route, sol)
    else:
        assert sol.status != "optimal" and verdict != "stable", (knife.label, route, sol)
    if sol.status == "optimal":
        assert verdict == "stable" and sol.verified
    if sol.status == "infeasible":
        assert verdict == "unstable"
    return sol


@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_knife_edges_are_where_they_should_be(friction: str) -> None:
    """The independent margin has the true sign at 1e-3 and 1e-5 (1e-7 is below its
    own accuracy on some lines, which is why the truth comes from the limit)."""
    for knife in knife_edges(friction, SMALL):
        if knife.delta >= 1e-5:
            margin = independent_margin(knife.stance, friction)
            assert (margin > 0) == knife.stable, (knife.label, margin)


@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_default_route_is_right_and_definite(friction: str) -> None:
    definite = {d: 0 for d in (1e-3, 1e-5, 1e-7)}
    counts = dict(definite)
    for knife in knife_edges(friction, SMALL):
        sol = _check(knife, None)
        counts[knife.delta] += 1
        if sol.extras.get("verdict") != "marginal":
            definite[knife.delta] += 1
        if knife.delta >= 1e-5:
            assert sol.extras["verdict"] == ("stable" if knife.stable else "unstable"), (
                knife.label, sol.extras)
            truth = np.sign(1.0 if knife.stable else -1.0)
            assert np.sign(sol.extras["margin_N"]) == truth
    assert definite[1e-3] == counts[1e-3] and definite[1e-5] == counts[1e-5]


@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_no_route_is_ever_wrong(friction: str) -> None:
    for route in _routes(friction):
        for knife in knife_edges(friction, SMALL):
            _check(knife, route)


@pytest.mark.knife
@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_full_knife_edge_set(friction: str) -> None:
    knives = knife_edges(friction, FULL, first_seed=1000)
    for knife in knives:
        sol = _check(knife, None)
        if knife.delta >= 1e-5:
            assert sol.extras["verdict"] == ("stable" if knife.stable else "unstable")
    for route in _routes(friction):
        for knife in knives:
            _check(knife, route)


def _check_batch(knives: tuple[Knife, ...], friction: str) -> int:
    """solve_many's verdicts of knife-edge stances (its batched proofs): never wrong,
    definite at 1e-3 and 1e-5, as :func:`_check` asks of one solve; how many the batch
    decided itself."""
    many = forcedist.solve_many([k.stance for k in knives], "feasibility", friction=friction)
    batched = 0
    for i, knife in enumerate(knives):
        sol = many[i]
        verdict = sol.extras.get("verdict")
        if knife.stable:
            assert sol.status != "infeasible" and verdict != "unstable", knife.label
        else:
            assert sol.status != "optimal" and verdict != "stable", knife.label
        if sol.status == "optimal":
            assert verdict == "stable" and sol.verified
        if knife.delta >= 1e-5:
            assert verdict == ("stable" if knife.stable else "unstable"), knife.label
        batched += "certified with its batch" in str(sol.extras.get("certified_by"))
    return batched


@pytest.mark.usefixtures("every_group_batched")
@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_batched_verdicts_on_knife_edges(friction: str) -> None:
    """The small set through solve_many: most of it decided by the batch's own proofs."""
    knives = knife_edges(friction, SMALL)
    assert _check_batch(knives, friction) >= 0.8 * len(knives)


@pytest.mark.knife
@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_full_knife_edge_set_batched(friction: str) -> None:
    """The full set through solve_many (measured: 600 and 539 of 600 decided by the batch,
    pyramid and cone, none wrong)."""
    knives = knife_edges(friction, FULL, first_seed=1000)
    assert _check_batch(knives, friction) >= 0.8 * len(knives)
