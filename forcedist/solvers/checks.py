"""The solver layer's own checks of what a back-end claims.

"Some solvers return x even when they don't identify an optimum" (qpsolvers):
a claimed ``optimal`` is kept only when the variables are finite, the
problem's constraints hold to ``feasibility_tol`` (relative to each
constraint's magnitude) and the duality gap, where the back-end reports one,
is within ``gap_tol`` of 1 + |objective|.  forcedist's physical checks
(equilibrium residual, friction) come after, in :func:`forcedist.solve.finalize`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from forcedist.solvers.routes import RawOutcome


@dataclass(frozen=True)
class Verdict:
    """The checked status of a solve and why it differs from the claim, if it does."""

    status: str
    message: str | None
    violation: float | None
    gap: float | None


def has_nonfinite(problem: cp.Problem) -> bool:
    """True when any variable holds a NaN or an infinity."""
    for var in problem.variables():
        value = var.value
        if value is not None and not np.all(np.isfinite(value)):
            return True
    return False


def clear_values(problem: cp.Problem) -> None:
    """Forget every variable's value.

    A NaN left in a cached problem poisons its next compilation: cvxpy's
    canonicalisers seed auxiliary variables from current values
    (``norm_inf_canon`` sets ``t.value = expr.value``) and reject a NaN.
    """
    for var in problem.variables():
        var.value = None


def values_missing(problem: cp.Problem) -> bool:
    """True when some variable has no value."""
    return any(var.value is None for var in problem.variables())


def relative_violation(problem: cp.Problem) -> float:
    """Largest constraint violation, each divided by 1 + the largest |value| of its sides.

    Uses cvxpy's ``Constraint.violation`` on the current variable values, so
    equalities, inequalities and second-order cones are all covered.
    """
    worst = 0.0
    for con in problem.constraints:
        viol = np.max(np.abs(np.asarray(con.violation(), dtype=float)), initial=0.0)
        sides = [np.max(np.abs(np.asarray(a.value, dtype=float)), initial=0.0)
                 for a in con.args if a.value is not None]
        worst = max(worst, float(viol) / (1.0 + max(sides, default=0.0)))
    return worst


def check(problem: cp.Problem, raw: RawOutcome, gates: dict[str, float],
          residuals: bool = True) -> Verdict:
    """Downgrade a claimed ``optimal``/``inaccurate`` that the numbers do not support.

    ``residuals=False`` skips the constraint evaluation (about 0.8 ms on a
    six-contact LP, half a Clarabel re-solve): the registry skips it for a
    route reliable for the class, whose answers forcedist's own checks still
    verify in :func:`forcedist.solve.finalize`.

    Non-finite or missing values make the answer an ``error`` (and are cleared
    from the problem, see :func:`clear_values`); a constraint
    violation above ``gates["feasibility_tol"]`` or a relative duality gap
    above ``gates["gap_tol"]`` makes an ``optimal`` claim ``inaccurate``.
    """
    status, message = raw.status, raw.message
    if status not in ("optimal", "inaccurate"):
        return Verdict(status, message, None, raw.gap)
    if values_missing(problem) or has_nonfinite(problem):
        clear_values(problem)
        return Verdict("error", f"the back-end said {raw.raw_status} but returned "
                                "non-finite or missing values", None, raw.gap)
    violation = relative_violation(problem) if residuals else None
    notes = [message] if message else []
    if violation is not None and (
        not math.isfinite(violation) or violation > gates["feasibility_tol"]
    ):
        status = "inaccurate"
        notes.append(f"the solver's own constraints (its units) violated by {violation:.3g} "
                     f"(relative) although the back-end said {raw.raw_status}")
    gap = raw.gap
    if gap is not None:
        value = problem.value
        scale = 1.0 + (abs(float(value)) if value is not None and np.isfinite(value) else 0.0)
        if not math.isfinite(gap) or abs(gap) / scale > gates["gap_tol"]:
            status = "inaccurate"
            notes.append(f"duality gap {gap:.3g} although the back-end said {raw.raw_status}")
    return Verdict(status, "; ".join(notes) or None, violation, gap)
