"""Cross-solver agreement on seeded random stances (hexapod and quadruped, uneven, some unstable).

Two contact counts only (6 and 4): every route compiles each cached problem once.

Every installed capable route must give Clarabel's verdict and, where the tolerance table
(:data:`formulations.fcases.TOLERANCES`) compares it, Clarabel's optimal objective.  With
``tie_break=True`` the accurate LP routes must also return the same forces.
"""

from __future__ import annotations

import numpy as np
import pytest
from formulations.fcases import hexapod, optimisers, quadruped, tolerance, unstable_quadruped

import forcedist
from forcedist import get_formulation, get_friction
from forcedist.bench.stances import perturbed
from forcedist.formulations.convex import Scaling
from forcedist.solvers import capable_solvers

STANCES = {
    "hexapod-6": hexapod(10),
    "hexapod-unstable": hexapod(12, com_x=2.0),
    "quadruped": quadruped(10, lateral=0.25),
    "quadruped-unstable": unstable_quadruped(11),
}


def test_the_set_has_stable_and_unstable_stances() -> None:
    verdicts = {k: forcedist.solve(s, "feasibility").status for k, s in STANCES.items()}
    assert verdicts == {"hexapod-6": "optimal",
                        "hexapod-unstable": "infeasible", "quadruped": "optimal",
                        "quadruped-unstable": "infeasible"}


@pytest.mark.parametrize("friction", ["pyramid", "cone"])
@pytest.mark.parametrize("method", optimisers())
def test_routes_agree(method: str, friction: str) -> None:
    formulation = get_formulation(method)
    routes = capable_solvers(formulation.problem_class_for(get_friction(friction)))
    disagreements = []
    for key, stance in STANCES.items():
        ref = forcedist.solve(stance, method, friction=friction, solver="clarabel")
        scale = formulation.objective_scale(Scaling.of(stance))
        for route in routes:
            tol = tolerance(route)
            sol = forcedist.solve(stance, method, friction=friction, solver=route)
            if sol.status == "inaccurate" and tol["inaccurate"]:
                ok = True  # reported as such; forcedist never passes it off as optimal
            elif ref.status == "infeasible":
                ok = sol.status == "infeasible"
            elif sol.status != "optimal":
                ok = False
            else:
                rtol = float(tol["rtol"])
                floor = max(float(sol.extras.get("tol", 0.0)), rtol * scale)
                diff = sol.objective - ref.objective
                ok = abs(diff) <= max(rtol * abs(ref.objective), floor)
            if not ok:
                disagreements.append((key, route, sol.status, sol.objective, ref.objective))
    assert not disagreements


EXACT_LP_ROUTES = ["clarabel", "highs", "scipy:highs", "qpsolvers:highs", "ecos", "piqp"]


@pytest.mark.parametrize("method", ["min-max-force", "min-sum-force", "max-margin"])
def test_tie_break_gives_the_same_forces(method: str) -> None:
    """LP optima are not unique; the lexicographic minimum-norm solve makes them so."""
    stance = STANCES["hexapod-6"]
    forces = {}
    for route in EXACT_LP_ROUTES:
        if route not in capable_solvers("LP"):
            continue
        sol = forcedist.solve(stance, method, friction="pyramid", solver=route, tie_break=True)
        assert sol.status == "optimal"
        assert sol.extras["tie_break"]["status"] == "optimal"
        forces[route] = sol.forces
    assert len(forces) >= 3
    ref = forces["clarabel"]
    for f in forces.values():
        np.testing.assert_allclose(f, ref, atol=2e-3 * stance.load)


@pytest.mark.parametrize("method", ["min-max-force", "min-sum-force"])
def test_tie_break_forces_do_not_depend_on_the_route(method: str) -> None:
    """Every route whose optimum is certified: the tie-break's set of optima is bounded by
    the certified optimum and solved on the default route, so the minimum-norm forces agree
    to 1e-5 of the load (measured: 0.08 N of 31 kN on ASV walk stances; 379 N with OSQP's
    own optimum before certification).  A first-order route whose optimum cannot be
    certified (OSQP's is 1e-5 off) is ``inaccurate`` and breaks no tie."""
    stance = STANCES["hexapod-6"]
    forces = {}
    for route in capable_solvers("LP"):
        sol = forcedist.solve(stance, method, friction="pyramid", solver=route, tie_break=True)
        if sol.status == "optimal" and sol.extras.get("tie_break", {}).get("status") == "optimal":
            forces[route] = sol.forces
    assert {"clarabel", "highs", "native:daqp", "native:highs", "native:clarabel"} <= set(forces)
    for route, f in forces.items():
        np.testing.assert_allclose(f, forces["clarabel"], atol=1e-5 * stance.load, err_msg=route)


#: Two ``optimal`` answers of one problem agree to this, relative to the larger objective
#: or, below it, to 1 % of the objective's unit (the load for forces): each route's
#: answer is certified within 1e-6 of the reliable route's optimum (docs/solvers.md).
AGREEMENT = 2e-6
#: min-friction-angle's certificate is its bracket: within 1e-5 of the objective.
BRACKET_AGREEMENT = 1e-5


@pytest.mark.parametrize("friction", ["pyramid", "cone"])
@pytest.mark.parametrize("method", optimisers())
def test_every_optimal_objective_is_its_forces_own_and_they_agree(method: str,
                                                                   friction: str) -> None:
    """Whatever route answered: ``objective`` is the returned forces' own objective
    (recomputed here by the formulation's evaluate; to 2e-7 of the load for the
    tie-break's second solve), and every ``optimal`` objective is within
    :data:`AGREEMENT` of every other one of the same stance (the 61 % and 6e-5
    disagreements between SCS, OSQP and HiGHS of issue 11 would fail it)."""
    formulation = get_formulation(method)
    model = get_friction(friction)
    routes = capable_solvers(formulation.problem_class_for(model))
    failures = []
    for key, stance in STANCES.items():
        unit = formulation.objective_scale(Scaling.of(stance))
        values = {}
        for route in routes:
            sol = forcedist.solve(stance, method, friction=friction, solver=route)
            if sol.status != "optimal" or sol.objective is None:
                continue
            own = formulation.evaluate(stance, model, sol.forces)
            if method != "feasibility" and abs(own - sol.objective) > 2e-7 * unit * (
                    1.0 + abs(sol.objective) / unit):
                failures.append((key, route, "own", own, sol.objective))
            values[route] = sol.objective
        if values:
            top, bottom = max(values.values()), min(values.values())
            spread = (top - bottom) / max(abs(top), abs(bottom), 1e-2 * unit)
            if spread > (BRACKET_AGREEMENT if method == "min-friction-angle" else AGREEMENT):
                failures.append((key, "spread", spread, values))
    assert not failures


@pytest.mark.parametrize("norm", ["inf", "1", "2"])
@pytest.mark.parametrize("method", ["min-max-force", "interaction-lp"])
def test_a_min_max_tie_break_without_t_is_the_generic_one(
        method: str, norm: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """A min-max formulation's tie-break declared without t (each contact's force at most
    the bound: ``Built.extra["tie_constraints"]``) gives the forces of the base's program
    (t kept beside the bound) on every stance: the same strictly convex problem in the
    forces."""
    formulation = get_formulation(method)
    kind = type(formulation)
    stances = [STANCES["hexapod-6"], *perturbed(STANCES["hexapod-6"], 4, seed=3)]
    formulation.clear_cache()  # type: ignore[attr-defined]
    ours = [forcedist.solve(s, method, norm=norm, tie_break=True) for s in stances]
    declare = kind.declare

    def keeping_t(self: object, sp: object, opts: dict[str, object]) -> object:
        built = declare(self, sp, opts)  # type: ignore[arg-type]
        assert built.extra.pop("tie_constraints", None) is not None
        return built

    formulation.clear_cache()  # type: ignore[attr-defined]
    monkeypatch.setattr(kind, "declare", keeping_t)
    try:
        base = [forcedist.solve(s, method, norm=norm, tie_break=True) for s in stances]
    finally:
        monkeypatch.undo()
        formulation.clear_cache()  # type: ignore[attr-defined]
    for s, a, b in zip(stances, ours, base, strict=True):
        assert a.status == b.status == "optimal"
        assert a.extras["tie_break"]["status"] == b.extras["tie_break"]["status"] == "optimal"
        assert a.objective == pytest.approx(b.objective, rel=1e-9, abs=1e-9 * s.load)
        np.testing.assert_allclose(a.forces, b.forces, atol=1e-5 * s.load)
