"""Solver back-ends, their capabilities and settings profiles (knows no stance).

Formulations hand a parametrised :class:`cvxpy.Problem` to :func:`solve_cvxpy`
with the name of a solver route; the route runs it, leaves the variables
filled, and the solver layer checks and normalises what the back-end claims.
Route names are lower-case back-end names (``clarabel``, ``highs`` ...) for
cvxpy's own interface, ``qpsolvers:NAME`` and ``scipy:highs`` for the others.
One module per back-end family: :mod:`~forcedist.solvers.cvxpy_`,
:mod:`~forcedist.solvers.qpsolvers_`, :mod:`~forcedist.solvers.scipy_`;
:mod:`~forcedist.solvers.resolve` re-solves a compiled problem through cvxpy's
conic interfaces without rebuilding its sparse data.
"""

from forcedist.solvers.profiles import PROFILES
from forcedist.solvers.registry import Outcome, RouteCapabilityError, solve_cvxpy
from forcedist.solvers.routes import (
    PROBLEM_CLASSES,
    RawOutcome,
    Route,
    capable_solvers,
    default_solver,
    get_route,
    installed_or_fallback,
    register_route,
    registered,
    reliable_solver,
    route_names,
)

__all__ = [
    "PROBLEM_CLASSES",
    "PROFILES",
    "Outcome",
    "RawOutcome",
    "Route",
    "RouteCapabilityError",
    "capable_solvers",
    "default_solver",
    "get_route",
    "installed_or_fallback",
    "register_route",
    "registered",
    "reliable_solver",
    "route_names",
    "solve_cvxpy",
]
