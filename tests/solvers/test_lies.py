"""Known ways solvers lie on these problems, each injected through a fake back-end.

Two levels: the solver layer (:func:`forcedist.solvers.solve_cvxpy`: NaN,
status, constraint residual, duality gap, confirmation of ``infeasible``)
and end to end through :func:`forcedist.solve` on the shipped ASV stance with
the real ``min-max-force`` formulation (an LP under the pyramid), where
``finalize`` applies forcedist's own residual and friction checks.
"""

from __future__ import annotations

import dataclasses
from importlib.resources import files

import cvxpy as cp
import numpy as np
import pytest
from solvers import fakes
from solvers.solver_problems import CASES, infeasible_lp, unbounded_lp

import forcedist
from forcedist.errors import SolverError
from forcedist.model.stance import Stance
from forcedist.solvers import RawOutcome, registered, solve_cvxpy


@pytest.fixture(scope="module")
def asv() -> Stance:
    return Stance.from_json(str(files("forcedist") / "data" / "asv-uneven.json"))


@pytest.fixture(scope="module")
def reference(asv: Stance) -> forcedist.Solution:
    solution = forcedist.solve(asv, "min-max-force", solver="clarabel")
    assert solution.status == "optimal" and solution.verified
    return solution


def _lp(value: float = 1.0):  # min max |x_i| s.t. sum x = value: optimum value / 3
    case = CASES[0]()
    case.set(value)
    return case


# ----- ProxQP: false "infeasible" on pure LPs ---------------------------------------
def test_false_infeasible_is_overturned_by_reliable_route() -> None:
    case = _lp(3.0)
    with registered(fakes.proxqp_infeasible_route()):
        outcome = solve_cvxpy(case.problem, "fake:proxqp-infeasible", "LP")
    assert outcome.raw_status == "infeasible"
    assert outcome.status == "optimal" and outcome.confirmed_by == "native:highs"
    assert "overturned by native:highs" in (outcome.message or "")
    assert case.problem.value == pytest.approx(1.0, abs=1e-8)  # the reliable route's answer
    # The confirmation is part of what the caller waits for (not a speed assertion).
    assert 0 < outcome.confirm_time_s
    assert outcome.backend_time_s + outcome.confirm_time_s <= outcome.solve_time_s


def test_true_infeasible_is_confirmed() -> None:
    problem = infeasible_lp()
    with registered(fakes.proxqp_infeasible_route()):
        outcome = solve_cvxpy(problem, "fake:proxqp-infeasible", "LP")
    assert outcome.status == "infeasible" and outcome.confirmed_by == "native:highs"
    assert "confirmed by native:highs" in (outcome.message or "")


def test_false_infeasible_end_to_end(asv: Stance, reference: forcedist.Solution) -> None:
    with registered(fakes.proxqp_infeasible_route()):
        solution = forcedist.solve(asv, "min-max-force", solver="fake:proxqp-infeasible")
    assert solution.status == "optimal" and solution.verified
    assert "overturned" in (solution.message or "")
    assert solution.objective == pytest.approx(reference.objective, rel=1e-6)


# ----- ProxQP: "solved" with a large duality gap -------------------------------------
def test_large_duality_gap_is_inaccurate() -> None:
    case = CASES[2]()  # QP: min ||x||^2 s.t. a'x = b
    case.set(3.0)
    with registered(fakes.proxqp_gap_route()):
        outcome = solve_cvxpy(case.problem, "fake:proxqp-gap", "QP")
    assert outcome.raw_status == "optimal"
    assert outcome.status == "inaccurate"
    assert outcome.gap is not None and abs(outcome.gap) > 1e-2
    assert "duality gap" in (outcome.message or "")


def test_large_duality_gap_end_to_end(asv: Stance) -> None:
    with registered(fakes.proxqp_gap_route()):
        solution = forcedist.solve(asv, "min-max-force", solver="fake:proxqp-gap")
    assert solution.status == "inaccurate"
    assert "duality gap" in (solution.message or "")


# ----- OSQP: iteration limit with the variables filled in ----------------------------
@pytest.mark.parametrize("claim_solved", [True, False])
def test_iteration_limit_never_optimal(claim_solved: bool) -> None:
    case = _lp(3.0)
    with registered(fakes.osqp_limit_route(claim_solved)):
        outcome = solve_cvxpy(case.problem, "fake:osqp-limit", "LP")
    assert case.x.value is not None  # cvxpy filled them in
    assert outcome.raw_status == ("optimal" if claim_solved else "user_limit")
    assert outcome.status == "inaccurate", outcome


def test_iteration_limit_end_to_end(asv: Stance) -> None:
    with registered(fakes.osqp_limit_route(claim_solved=True)):
        solution = forcedist.solve(asv, "min-max-force", solver="fake:osqp-limit")
    assert solution.status == "inaccurate" and not solution.verified
    # The equilibrium is far off (the issue saw a residual of 1.5): forcedist measures it.
    worst = max(solution.metrics["force_residual"], solution.metrics["moment_residual"])
    assert worst > 1e-3


# ----- DAQP via qpsolvers: "found" with an all-NaN x ---------------------------------
def test_nan_solution_is_never_optimal() -> None:
    case = _lp(3.0)
    with registered(fakes.daqp_nan_route()):
        outcome = solve_cvxpy(case.problem, "fake:daqp-nan", "LP")
    assert outcome.raw_status == "optimal"
    assert outcome.status == "error"
    assert "non-finite" in (outcome.message or "")


def test_nan_solution_end_to_end(asv: Stance) -> None:
    with registered(fakes.daqp_nan_route()):
        solution = forcedist.solve(asv, "min-max-force", solver="fake:daqp-nan")
    assert solution.status == "error" and solution.forces is None
    assert not solution.verified


# ----- Clarabel: "insufficient progress" ---------------------------------------------
def test_insufficient_progress_is_inaccurate_not_optimal() -> None:
    case = _lp(3.0)
    with registered(fakes.clarabel_stalled_route()):
        outcome = solve_cvxpy(case.problem, "fake:clarabel-stalled", "LP")
    assert outcome.raw_status == "optimal_inaccurate"
    assert outcome.status == "inaccurate"
    assert case.problem.value == pytest.approx(1.0, abs=1e-6)  # the iterate is kept


def test_insufficient_progress_without_iterate_is_solver_error() -> None:
    case = _lp(3.0)
    with registered(fakes.clarabel_stalled_route(accept_unknown=False)):
        with pytest.raises(SolverError, match="FAKE_CLARABEL_STALLED") as info:
            solve_cvxpy(case.problem, "fake:clarabel-stalled", "LP")
    assert info.value.__cause__ is not None  # the back-end's exception, chained


def test_insufficient_progress_end_to_end(asv: Stance, reference: forcedist.Solution) -> None:
    with registered(fakes.clarabel_stalled_route()):
        solution = forcedist.solve(asv, "min-max-force", solver="fake:clarabel-stalled")
    assert solution.status == "inaccurate"
    assert solution.verified  # the stalled iterate happens to be good: forcedist says so
    np.testing.assert_allclose(solution.objective, reference.objective, rtol=1e-6)
    with registered(fakes.clarabel_stalled_route(accept_unknown=False)):
        failed = forcedist.solve(asv, "min-max-force", solver="fake:clarabel-stalled")
    assert failed.status == "error" and "FAKE_CLARABEL_STALLED" in (failed.message or "")


# ----- forcedist's own checks: a small residual the solver layer lets through --------
def test_small_residual_caught_by_finalize(asv: Stance) -> None:
    with registered(fakes.perturbed_route(1e-5)):
        case = _lp(3.0)
        outcome = solve_cvxpy(case.problem, "fake:perturbed", "LP")
        assert outcome.status == "optimal"  # within the solver layer's 1e-4 gate
        solution = forcedist.solve(asv, "min-max-force", solver="fake:perturbed")
    assert solution.status == "inaccurate" and not solution.verified
    # certified against the native dual bound, or caught by the verification after it
    assert ("not certified" in (solution.message or "")
            or "fails forcedist's checks" in (solution.message or ""))


# ----- the real back-ends: whatever they claim, "optimal" means accurate ----------------
@pytest.mark.parametrize(("route", "settings"), [
    ("qpsolvers:proxqp", {"check_duality_gap": False}),  # ProxQP's own default
    ("qpsolvers:proxqp", {}), ("proxqp", {}), ("osqp", {}), ("qpsolvers:osqp", {}),
    ("scs", {}), ("piqp", {}), ("qpsolvers:daqp", {}), ("highs", {})])
def test_real_optimal_claims_are_accurate(route: str, settings: dict[str, bool]) -> None:
    # min 1/2 ||x||^2 + x0 + x1 s.t. x0 + x1 >= 1, x >= 0: x = (1/2, 1/2), optimum 5/4.
    # Measured (proxsuite 0.8): ProxQP through qpsolvers without its duality-gap check
    # says "solved" at x = (0.656, 0.656), objective 1.741, gap 0.72: caught here.
    x = cp.Variable(2)
    problem = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(x) + cp.sum(x)),
                         [x[0] + x[1] >= 1, x >= 0])
    outcome = solve_cvxpy(problem, route, "QP", **settings)
    assert outcome.status in ("optimal", "inaccurate")
    if outcome.status == "optimal":
        assert problem.value == pytest.approx(1.25, abs=1e-4 * (1 + 1.25))


# ----- a false "unbounded" (dual infeasibility misdetected) ----------------------------
def _claims_unbounded(problem: cp.Problem, settings: dict) -> RawOutcome:
    for var in problem.variables():
        var.value = None
    return RawOutcome("unbounded", "dual_infeasible")


def test_false_unbounded_is_overturned_and_true_one_confirmed() -> None:
    route = fakes.fake_route("fake:unbounded", _claims_unbounded, "cvxpy:osqp")
    case = _lp(3.0)
    with registered(route):
        outcome = solve_cvxpy(case.problem, "fake:unbounded", "LP")
        assert outcome.status == "optimal"
        assert "overturned by native:highs" in (outcome.message or "")
        assert case.problem.value == pytest.approx(1.0, abs=1e-8)
        truly = solve_cvxpy(unbounded_lp(), "fake:unbounded", "LP")
    assert truly.status == "unbounded" and truly.confirmed_by in ("native:highs", "native:clarabel")
    assert "confirmed by" in (truly.message or "")


def test_a_reliable_routes_unproved_unbounded_is_confirmed_too() -> None:
    """An "unbounded" without a certified ray asks a second route even where the first is
    reliable for the class (force distribution's objectives are bounded; such a claim is
    a back-end's numerical trouble more often than an answer)."""
    route = dataclasses.replace(
        fakes.fake_route("fake:reliable-unbounded", _claims_unbounded, "cvxpy:osqp"),
        reliable=frozenset({"LP"}))
    case = _lp(3.0)
    with registered(route):
        outcome = solve_cvxpy(case.problem, "fake:reliable-unbounded", "LP")
    assert outcome.status == "optimal"
    assert "overturned by native:highs" in (outcome.message or "")
