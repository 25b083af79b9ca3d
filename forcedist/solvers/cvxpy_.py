"""Back-ends reached through cvxpy's own solver interfaces.

:func:`cvxpy_backend` turns a cvxpy solver name (``"CLARABEL"``) or a cvxpy
:class:`~cvxpy.reductions.solvers.solver.Solver` instance (a custom
interface, as :mod:`forcedist.solvers.qpsolvers_` and
:mod:`forcedist.solvers.scipy_` define) into a :data:`Backend`: it calls
``problem.solve`` (by name: :func:`forcedist.solvers.resolve.solve_problem`,
the same solve with a faster re-solve) so cvxpy fills in the variables, normalises the status and
reads the duality gap from the solver's own statistics where it reports one.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import cvxpy as cp
import cvxpy.settings as cps
from cvxpy.reductions.solvers.solver import Solver

from forcedist.solvers.resolve import solve_problem
from forcedist.solvers.routes import Backend, RawOutcome

#: cvxpy status -> forcedist status.
STATUS = {
    cps.OPTIMAL: "optimal",
    cps.OPTIMAL_INACCURATE: "inaccurate",
    cps.USER_LIMIT: "inaccurate",
    cps.INFEASIBLE: "infeasible",
    cps.INFEASIBLE_INACCURATE: "infeasible",
    cps.INFEASIBLE_OR_UNBOUNDED: "infeasible",
    cps.UNBOUNDED: "unbounded",
    cps.UNBOUNDED_INACCURATE: "unbounded",
    cps.SOLVER_ERROR: "error",
}

#: Raw statuses whose ``infeasible`` no route's word settles (always confirmed).
NOT_FOUND = "not found"
DOUBTFUL = frozenset({cps.INFEASIBLE_INACCURATE, cps.INFEASIBLE_OR_UNBOUNDED, NOT_FOUND})

# cvxpy warns on every inaccurate status; the solver layer reports it in the status.
# Set once (``warnings.catch_warnings`` per solve is not thread-safe).
warnings.filterwarnings("ignore", message="Solution may be inaccurate")
# cvxpy's bound propagation multiplies infinite bounds by zero coefficients (0 * inf) on
# problems declared with constants, and numpy says so; the bounds it gets are not used.
warnings.filterwarnings("ignore", message="invalid value encountered in matmul",
                        category=RuntimeWarning, module=r"cvxpy\.utilities\.bounds")
# OSQP 1.x, called by cvxpy and qpsolvers without raise_error, says its default will
# change; their calls read the status, which is what forcedist normalises.
warnings.filterwarnings("ignore", message="The default value of raise_error",
                        category=PendingDeprecationWarning)


def _attr(obj: Any, *path: str) -> Any:
    for key in path:
        if obj is None:
            return None
        obj = obj.get(key) if isinstance(obj, dict) else getattr(obj, key, None)
    return obj


def _gap_from_stats(stats: Any) -> float | None:
    """The absolute duality gap in a back-end's raw statistics, when it reports one.

    ECOS and SCS keep it in ``info["gap"]``; OSQP (>= 1.0) in ``info.duality_gap``;
    PIQP and ProxQP in ``solution.info.duality_gap`` (ProxQP computes it even when
    its own ``check_duality_gap`` is off, which is how its "solved with a large
    gap" answers are caught).  Clarabel, HiGHS and DAQP report none through cvxpy.
    """
    for path in (("info", "gap"), ("info", "duality_gap"), ("solution", "info", "duality_gap"),
                 ("gap",)):
        value = _attr(stats, *path)
        if isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
    return None


def cvxpy_backend(solver: str | Solver) -> Backend:
    """A :data:`Backend` that runs a problem with ``problem.solve(solver=...)``.

    Parameters
    ----------
    solver
        A cvxpy solver name or a cvxpy ``Solver`` instance (a custom interface;
        its back-end is imported only when it solves).
    """

    def run(problem: cp.Problem, settings: dict[str, Any]) -> RawOutcome:
        if isinstance(solver, str):
            solve_problem(problem, solver, settings)
        else:
            problem.solve(solver=solver, **settings)
        raw = str(problem.status)
        stats = problem.solver_stats.extra_stats if problem.solver_stats is not None else None
        gap = _gap_from_stats(stats)
        if gap is not None and not math.isfinite(gap):
            gap = None if raw not in cps.SOLUTION_PRESENT else gap
        status = STATUS.get(raw, "error")
        message = None
        if isinstance(stats, dict) and stats.get("found") is False:
            raw, status = NOT_FOUND, "infeasible"
            message = "the back-end found no solution (qpsolvers does not say why)"
        elif raw in DOUBTFUL:
            message = f"the back-end could only say {raw}"
        elif raw in (cps.OPTIMAL_INACCURATE, cps.USER_LIMIT):
            message = f"the back-end stopped short of optimality ({raw})"
        return RawOutcome(status, raw, gap, message)

    return run


def needs_confirmation(raw: RawOutcome) -> bool:
    """True for an ``infeasible`` so vague that even a reliable route's word needs a second."""
    return raw.status == "infeasible" and raw.raw_status in DOUBTFUL
