"""Every installed route against closed-form optima; capabilities, names, versions, profiles."""

from __future__ import annotations

import dataclasses
import importlib.metadata

import cvxpy as cp
import numpy as np
import pytest
from solvers.solver_problems import CASES, Case, infeasible_lp, unbounded_lp

from forcedist.errors import (
    CapabilityError,
    InputError,
    OptionError,
    SolverError,
    SolverNotInstalledError,
    UnknownSolverError,
)
from forcedist.solvers import (
    PROBLEM_CLASSES,
    Route,
    capable_solvers,
    default_solver,
    get_route,
    register_route,
    registered,
    route_names,
    solve_cvxpy,
)
from forcedist.solvers.cvxpy_ import cvxpy_backend
from forcedist.solvers.profiles import FAMILIES, settings_for

#: Absolute tolerance on the optimal objective, per route and profile: first-order
#: methods (SCS, OSQP) stop at looser default tolerances than interior-point and
#: active-set methods. The problems' optima are O(1).
TOLERANCE = {
    "default": {"scs": 1e-4, "osqp": 1e-3, "qpsolvers:osqp": 2e-3, "qpsolvers:proxqp": 1e-4,
                "*": 1e-6},
    "high_accuracy": {"scs": 1e-6, "osqp": 1e-6, "qpsolvers:osqp": 1e-6, "*": 1e-8},
}
#: Routes whose default-profile answer may be honestly "inaccurate" (loose default
#: tolerances above the solver layer's gate); every route must be "optimal" at high accuracy.
LOOSE_BY_DEFAULT = {"osqp", "qpsolvers:osqp", "scs"}
VALUES = (1.0, 2.5)


#: (route, case) pairs that must fail, and how: cvxpy's QP form of ||x - p||^2 with p a
#: parameter has auxiliary variables without quadratic cost, so P is singular.
REFUSED = {("qpsolvers:quadprog", "qp-projection"): "positive definite",
           ("native:quadprog", "qp-projection"): "positive definite"}


def _tolerance(route: str, profile: str, optimum: float) -> float:
    table = TOLERANCE[profile]
    return table.get(route, table["*"]) * (1.0 + abs(optimum))


def _pairs() -> list[tuple[str, Case]]:
    pairs = []
    for make in CASES:
        case = make()
        pairs += [(route, case) for route in capable_solvers(case.problem_class)]
    return pairs


@pytest.mark.parametrize("profile", ["default", "high_accuracy"])
@pytest.mark.parametrize(("route", "case"), _pairs(), ids=lambda p: getattr(p, "name", p))
def test_route_matches_closed_form(route: str, case: Case, profile: str) -> None:
    if (route, case.name) in REFUSED:
        case.set(VALUES[0])
        with pytest.raises(SolverError, match=REFUSED[route, case.name]):
            solve_cvxpy(case.problem, route, case.problem_class, profile)
        return
    for value in VALUES:  # a re-solve after a parameter change, as formulations do
        case.set(value)
        outcome = solve_cvxpy(case.problem, route, case.problem_class, profile)
        allowed = {"optimal", "inaccurate"} if (
            profile == "default" and route in LOOSE_BY_DEFAULT) else {"optimal"}
        assert outcome.status in allowed, outcome
        assert outcome.solver == route
        assert case.x.value is not None and np.all(np.isfinite(case.x.value))
        optimum = case.optimum(value)
        assert case.problem.value == pytest.approx(optimum,
                                                   abs=_tolerance(route, profile, optimum))


@pytest.mark.parametrize("route", capable_solvers("LP"))
def test_infeasible_lp_reported_infeasible(route: str) -> None:
    outcome = solve_cvxpy(infeasible_lp(), route, "LP")
    assert outcome.status == "infeasible", outcome
    if outcome.proved:  # a native route's certified Farkas ray is the proof
        assert outcome.certificate is not None and outcome.certificate.certified
    elif "LP" not in get_route(route).reliable:
        assert outcome.confirmed_by in ("native:highs", "native:clarabel")
        assert "confirmed by" in (outcome.message or "")


@pytest.mark.parametrize("route", capable_solvers("LP"))
def test_unbounded_lp_never_optimal(route: str) -> None:
    outcome = solve_cvxpy(unbounded_lp(), route, "LP")
    # qpsolvers cannot say "unbounded": its "not found" is overturned by a reliable route.
    # ProxQP and OSQP may stop at their iteration limit ("inaccurate"), never "optimal".
    assert outcome.status in ("unbounded", "inaccurate", "error"), outcome
    if route in ("clarabel", "highs", "scipy:highs") or route.startswith("qpsolvers:"):
        assert outcome.status == "unbounded", outcome


def test_capabilities_are_data() -> None:
    assert set(route_names()) >= {
        "clarabel", "ecos", "scs", "highs", "osqp", "piqp", "proxqp", "daqp",
        "qpsolvers:daqp", "qpsolvers:quadprog", "qpsolvers:piqp", "qpsolvers:proxqp",
        "qpsolvers:osqp", "qpsolvers:clarabel", "qpsolvers:highs", "scipy:highs"}
    assert route_names() == sorted(route_names())
    for name in route_names():
        route = get_route(name)
        assert route.classes <= set(PROBLEM_CLASSES) and route.classes
        assert route.reliable <= route.classes
        assert route.profile_key in FAMILIES, name
        assert route.install.startswith("pip install")
        for cls in set(PROBLEM_CLASSES) - route.classes:
            assert route.refusal(cls), f"{name} gives no reason for refusing {cls}"
    assert get_route("qpsolvers:quadprog").classes == {"QP"}
    assert get_route("scipy:highs").classes == {"LP"}
    assert "SOCP" not in get_route("qpsolvers:daqp").classes
    for cls in PROBLEM_CLASSES:
        default = default_solver(cls)
        assert cls in get_route(default).reliable
        assert default in capable_solvers(cls)


def test_defaults_by_contact_count_and_their_fallback() -> None:
    """The LP default follows DEFAULTS (forcedist's simplex at every count up to 64,
    Clarabel beyond, were a stance to have more); without the kernel DAQP stands in for
    the simplex up to 20 contacts only (FALLBACK's bound), Clarabel beyond."""
    assert [default_solver("LP", n) for n in (3, 20, 21, 60, 61, 64)] == ["native:simplex"] * 6
    assert default_solver("LP", 65) == "native:clarabel"
    assert default_solver("QP", 6) == "native:daqp" and default_solver("SOCP", 6) == (
        "native:clarabel")
    real = get_route("native:simplex")
    missing = dataclasses.replace(real, modules=("forcedist_no_such_kernel",))
    with registered(missing):
        assert not get_route("native:simplex").installed
        assert [default_solver("LP", n) for n in (3, 20, 21, 60, 61)] == [
            "native:daqp", "native:daqp", "native:clarabel", "native:clarabel",
            "native:clarabel"]
    assert default_solver("LP", 6) == "native:simplex"


def test_every_route_is_installed_here() -> None:
    # The project depends on every back-end (ECOS through the dev extra): none may vanish.
    missing = [n for n in route_names() if not get_route(n).installed]
    assert missing == []
    assert all(get_route(n).version for n in route_names())


def test_quadprog_refuses_lp_clearly() -> None:
    case = CASES[1]()
    case.set(1.0)
    with pytest.raises(CapabilityError, match=r"qpsolvers:quadprog.*cannot solve LP.*positive"):
        solve_cvxpy(case.problem, "qpsolvers:quadprog", "LP")


@pytest.mark.parametrize("route", ["qpsolvers:daqp", "highs", "osqp", "scipy:highs"])
def test_socp_refused_by_non_conic_routes(route: str) -> None:
    case = CASES[4]()
    case.set(1.0)
    with pytest.raises(CapabilityError) as info:
        solve_cvxpy(case.problem, route, "SOCP")
    assert "clarabel" in info.value.capable and "SOCP" in str(info.value)


def test_unknown_route_lists_valid_names() -> None:
    with pytest.raises(UnknownSolverError) as info:
        get_route("gurobi")
    message = str(info.value)
    for name in ("clarabel", "qpsolvers:daqp", "scipy:highs"):
        assert name in message
    assert isinstance(info.value, InputError)


def test_missing_backend_names_pip_install() -> None:
    ghost = Route("ghost", frozenset({"LP"}), cvxpy_backend("CLARABEL"), "cvxpy:clarabel",
                  modules=("forcedist_no_such_module",), package="forcedist-no-such",
                  install="pip install forcedist-no-such")
    with registered(ghost):
        assert "ghost" not in capable_solvers("LP")
        assert get_route("ghost").version is None
        case = CASES[1]()
        case.set(1.0)
        with pytest.raises(SolverNotInstalledError, match="pip install forcedist-no-such"):
            solve_cvxpy(case.problem, "ghost", "LP")
    with pytest.raises(UnknownSolverError):
        get_route("ghost")


def test_backend_exception_is_wrapped_with_message() -> None:
    x = cp.Variable(2)
    problem = cp.Problem(cp.Minimize(cp.sum_squares(x)), [x >= 1])
    # quadprog cannot take a positive semi-definite P: its own error comes through.
    y = cp.Variable(3)
    singular = cp.Problem(cp.Minimize(cp.sum_squares(y[:2]) + y[2]), [y >= 0])
    with pytest.raises(SolverError, match="qpsolvers:quadprog") as info:
        solve_cvxpy(singular, "qpsolvers:quadprog", "QP")
    assert info.value.__cause__ is not None
    assert solve_cvxpy(problem, "qpsolvers:quadprog", "QP").status == "optimal"


def test_resolved_versions() -> None:
    def version(dist: str) -> tuple[int, ...]:
        return tuple(int(p) for p in importlib.metadata.version(dist).split(".")[:2])

    assert version("qpsolvers") >= (4, 13)
    assert version("highspy") >= (1, 14)
    assert get_route("qpsolvers:highs").version == importlib.metadata.version("highspy")


def test_qpsolvers_highs_lp_optimum() -> None:
    # minimise x0 + 2 x1 s.t. x0 + x1 >= 3, x >= 0: optimum 3 at (3, 0).
    case = CASES[1]()
    case.set(3.0)
    outcome = solve_cvxpy(case.problem, "qpsolvers:highs", "LP")
    assert outcome.status == "optimal"
    np.testing.assert_allclose(case.x.value, [3.0, 0.0], atol=1e-9)
    assert case.problem.value == pytest.approx(3.0, abs=1e-9)


def test_duals_come_back_through_cvxpy() -> None:
    # minimise ||x||^2 s.t. a'x = b: the multiplier is -2 b / ||a||^2 (L = f + y (a'x - b)).
    case = CASES[2]()
    case.set(3.0)
    reference = None
    for route in ("clarabel", "qpsolvers:daqp", "qpsolvers:clarabel"):
        solve_cvxpy(case.problem, route, "QP", "high_accuracy")
        dual = float(np.asarray(case.problem.constraints[0].dual_value))
        reference = dual if reference is None else reference
        assert dual == pytest.approx(reference, abs=1e-6), route
    assert abs(reference) == pytest.approx(2 * 3.0 / 9.0, abs=1e-6)


def test_profiles_map_onto_own_option_names() -> None:
    opts, gates = settings_for("cvxpy:clarabel", "high_accuracy", {"time_limit": 2})
    assert opts["tol_gap_abs"] <= 1e-9 and opts["time_limit"] == 2.0
    assert gates["feasibility_tol"] < settings_for("cvxpy:clarabel", "default", {})[1][
        "feasibility_tol"]
    assert settings_for("cvxpy:scs", "default", {"time_limit": 1})[0] == {"time_limit_secs": 1.0}
    assert settings_for("cvxpy:ecos", "high_accuracy", {})[0]["feastol"] <= 1e-9
    opts, gates = settings_for("qpsolvers:quadprog", "default", {"time_limit": 1})
    assert opts == {} and gates["time_limit_ignored"] == 1.0
    with pytest.raises(OptionError, match="high_accuracy"):
        settings_for("cvxpy:clarabel", "fast", {})


def test_generous_time_limit_changes_nothing() -> None:
    case = CASES[0]()
    case.set(1.0)
    for route in ("clarabel", "highs", "scipy:highs", "qpsolvers:daqp", "qpsolvers:highs"):
        outcome = solve_cvxpy(case.problem, route, "LP", time_limit=30)
        assert outcome.status == "optimal", route
        assert case.problem.value == pytest.approx(1.0 / 3.0, abs=1e-8)


@pytest.mark.parametrize(("route", "index", "cls"), [
    ("clarabel", 4, "SOCP"), ("highs", 0, "LP"), ("scs", 4, "SOCP"), ("osqp", 2, "QP")])
def test_time_limit_stops_backend(route: str, index: int, cls: str) -> None:
    # A 1 ns limit is exceeded after the first iteration: the answer is never "optimal".
    case = CASES[index]()
    case.set(1.0)
    outcome = solve_cvxpy(case.problem, route, cls, time_limit=1e-9)
    assert outcome.status == "inaccurate", outcome
    assert outcome.raw_status in ("user_limit", "optimal_inaccurate")


def test_time_limit_without_iterate_is_solver_error() -> None:
    case = CASES[0]()
    case.set(1.0)
    with pytest.raises(SolverError, match="Time limit reached"):
        solve_cvxpy(case.problem, "scipy:highs", "LP", time_limit=1e-9)


@pytest.mark.parametrize("cls", PROBLEM_CLASSES)
def test_none_picks_the_reliable_default(cls: str) -> None:
    case = next(c for c in (make() for make in CASES) if c.problem_class == cls)
    case.set(2.5)
    outcome = solve_cvxpy(case.problem, None, cls)
    assert outcome.solver == default_solver(cls) and outcome.status == "optimal"
    assert case.problem.value == pytest.approx(case.optimum(2.5), abs=1e-6)


@pytest.mark.parametrize("route", capable_solvers("LP"))
def test_variable_attributes_and_bounds(route: str) -> None:
    # minimise sum(x) - sum(y), x >= 0, -1 <= y <= 1/2, x0 + y0 >= 2, x1 - y1 >= 1:
    # y0 = 1/2 forces x0 = 3/2; x1 - y1 = 1 at best, so the optimum is 3/2 - 1/2 + 1 = 2.
    x, y = cp.Variable(3, nonneg=True), cp.Variable(2, bounds=[-1, 0.5])
    problem = cp.Problem(cp.Minimize(cp.sum(x) - cp.sum(y)),
                         [x[0] + y[0] >= 2, x[1] - y[1] >= 1])
    outcome = solve_cvxpy(problem, route, "LP", "high_accuracy")
    assert outcome.status == "optimal", outcome
    assert problem.value == pytest.approx(2.0, abs=_tolerance(route, "high_accuracy", 2.0))
    assert np.all(x.value >= -1e-6) and np.all(y.value <= 0.5 + 1e-6)


@pytest.mark.parametrize("route", ["highs", "scipy:highs", "qpsolvers:highs", "qpsolvers:daqp",
                                   "qpsolvers:clarabel"])
def test_lp_duals_match_clarabel(route: str) -> None:
    # min t s.t. x <= t, -x <= t, sum(x) = s, x0 >= 0 at s = 3: x = t = 1; stationarity
    # gives the unique multipliers 1/3 on each x_i <= t and |y| = 1/3 on the equality.
    case = CASES[0]()
    case.set(3.0)
    solve_cvxpy(case.problem, "clarabel", "LP", "high_accuracy")
    expected = [np.atleast_1d(c.dual_value).astype(float) for c in case.problem.constraints]
    np.testing.assert_allclose(expected[0], [1 / 3] * 3, atol=1e-7)
    outcome = solve_cvxpy(case.problem, route, "LP", "high_accuracy")
    assert outcome.status == "optimal"
    for con, want in zip(case.problem.constraints, expected, strict=True):
        np.testing.assert_allclose(np.atleast_1d(con.dual_value), want, atol=1e-6)


def test_register_route_undo_and_duplicates() -> None:
    fake = Route("fake:plain", frozenset({"LP"}), cvxpy_backend("CLARABEL"), "cvxpy:clarabel",
                 modules=("cvxpy",), package="cvxpy", install="pip install cvxpy")
    undo = register_route(fake)
    try:
        assert "fake:plain" in capable_solvers("LP")
        with pytest.raises(ValueError, match="registered twice"):
            register_route(fake)
    finally:
        undo()
    assert "fake:plain" not in route_names()
    # Replacing a built-in route and undoing it restores the original.
    original = get_route("clarabel")
    with registered(Route("clarabel", frozenset({"LP"}), original.backend, "cvxpy:clarabel")):
        assert get_route("clarabel").classes == {"LP"}
    assert get_route("clarabel") is original


def test_cvxpy_routes_need_cvxpy_to_list_the_solver() -> None:
    hidden = Route("fake:hidden", frozenset({"LP"}), cvxpy_backend("CLARABEL"),
                   "cvxpy:clarabel", modules=("cvxpy",), package="cvxpy",
                   install="pip install cvxpy", cvxpy_solver="NO_SUCH_CVXPY_SOLVER")
    assert not hidden.installed
    assert get_route("clarabel").installed and get_route("clarabel").cvxpy_solver == "CLARABEL"
