"""Native routes in the registry: ``solve_cvxpy(problem, "native:KEY", ...)``.

:func:`native_backend` is the :data:`~forcedist.solvers.routes.Backend` of a
route ``native:KEY``: it compiles the problem once (kept per problem object),
reads the parameter values into its parameter vector, applies the map, runs
the kept session and writes the answer back into the cvxpy problem (variables,
constraints' duals, status and value), as ``problem.solve`` would; the status
is forcedist's, decided by the certificate (:func:`forcedist.solvers.native.solve_data`).
"""

from __future__ import annotations

from typing import Any

import cvxpy as cp
import cvxpy.settings as cps

from forcedist.errors import SolverError
from forcedist.solvers.native import compiled_for, solve_data
from forcedist.solvers.native.certify import CERTIFICATE_TOL
from forcedist.solvers.routes import Backend, RawOutcome

#: The option that carries the certificate's tolerance to a native back-end.
TOL_OPTION = "certificate_tol"

#: The cvxpy route of the same back-end, for a problem that has no native form (a
#: variable with bounds, which cvxpy's inversion clips, or a non-DPP problem).
EQUIVALENT = {"clarabel": "clarabel", "daqp": "daqp", "highs": "highs", "osqp": "osqp",
              "piqp": "piqp", "proxqp": "proxqp", "quadprog": "qpsolvers:quadprog",
              # forcedist's own simplex has no cvxpy interface: the reliable LP route's
              "simplex": "highs"}

_CVXPY_STATUS = {"optimal": cps.OPTIMAL, "inaccurate": cps.OPTIMAL_INACCURATE,
                 "infeasible": cps.INFEASIBLE, "unbounded": cps.UNBOUNDED,
                 "error": cps.SOLVER_ERROR}


def native_backend(key: str) -> Backend:
    """The back-end callable of route ``native:<key>`` (see the module docstring)."""

    def run(problem: cp.Problem, settings: dict[str, Any]) -> RawOutcome:
        entry = compiled_for(problem)
        options = dict(settings)
        tol = float(options.pop(TOL_OPTION, CERTIFICATE_TOL))
        if entry is None:
            return _through_cvxpy(key, problem, options)
        native = entry.native
        vector = native.parameter_vector(entry.vector)
        data = native.data(vector)
        session = entry.session(key, data, options)
        outcome = solve_data(session, data, tol)
        answer = outcome.answer
        has_answer = outcome.status in ("optimal", "inaccurate")
        x = answer.x if has_answer else None
        value = native.objective_value(data, x) if x is not None else None
        native.write_back(x, answer.y if has_answer else None, _CVXPY_STATUS[outcome.status],
                          value)
        cert = outcome.certificate
        return RawOutcome(outcome.status, answer.raw_status,
                          gap=None if cert is None else cert.gap, message=outcome.message,
                          certificate=cert, proved=outcome.certified,
                          backend_time_s=answer.time_s, iterations=answer.iterations)

    return run


def _through_cvxpy(key: str, problem: cp.Problem, options: dict[str, Any]) -> RawOutcome:
    """A problem without a native form: the same back-end through cvxpy (checked as such)."""
    from forcedist.solvers.profiles import settings_for
    from forcedist.solvers.routes import get_route

    name = EQUIVALENT[key]
    route = get_route(name)
    own, _ = settings_for(route.profile_key, "default", {})
    if not route.installed:
        raise SolverError(f"native:{key}", f"this problem has no native form and {name} is "
                                           "not installed")
    raw = route.backend(problem, own)
    note = f"no native form: solved through {name}"
    raw.message = f"{note}; {raw.message}" if raw.message else note
    return raw
