"""Handing a cvxpy problem to a solver route: :func:`solve_cvxpy`.

The route runs the problem (every route leaves the cvxpy variables filled);
the solver layer then checks the claim (:mod:`forcedist.solvers.checks`) and
has an ``infeasible`` (or ``unbounded``) from a route not reliable for the
class, and an unproved ``unbounded`` from any route, confirmed by a reliable one
before it is reported.  Capabilities are data
(:mod:`forcedist.solvers.builtin`), never scattered ``if`` statements.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any

import cvxpy as cp

from forcedist.errors import (
    CapabilityError,
    ForcedistError,
    SolverError,
    SolverNotInstalledError,
)
from forcedist.solvers import builtin  # noqa: F401  (registers the built-in routes)
from forcedist.solvers.checks import Verdict, check
from forcedist.solvers.cvxpy_ import needs_confirmation
from forcedist.solvers.native.route import TOL_OPTION
from forcedist.solvers.profiles import settings_for
from forcedist.solvers.routes import (
    CONFIRMERS,
    PROBLEM_CLASSES,
    RawOutcome,
    Route,
    capable_solvers,
    default_solver,
    get_route,
    route_names,
)

log = logging.getLogger(__name__)

__all__ = [
    "PROBLEM_CLASSES",
    "Outcome",
    "Route",
    "capable_solvers",
    "default_solver",
    "get_route",
    "route_names",
    "solve_cvxpy",
]

#: cvxpy errors that are the caller's mistakes, not the back-end's: not wrapped.
_NOT_BACKEND = (cp.error.DCPError, cp.error.DPPError, cp.error.DGPError)


@dataclass
class Outcome:
    """What a solve reports.

    Attributes
    ----------
    status
        ``optimal``, ``infeasible``, ``unbounded``, ``inaccurate`` or ``error``.
    solver
        The route asked for.
    solve_time_s
        Time of the whole solve: the route (cvxpy's data step included), the
        checks and any confirmation; what a caller waits for a checked answer.
    message
        Why the status differs from the back-end's claim, or who confirmed it.
    raw_status
        The back-end's own status word.
    confirmed_by
        Route that confirmed or overturned an ``infeasible`` or ``unbounded``,
        else ``None``;
        when overturned, the variables hold that route's answer.
    violation, gap
        Relative constraint violation and absolute duality gap that were checked
        (``None`` where not measured or not reported).
    confirm_time_s
        Part of :attr:`solve_time_s` spent confirming.
    backend_time_s
        Part of :attr:`solve_time_s` spent in the route's own call.
    certificate, proved
        A native route's certificate (:class:`forcedist.solvers.native.Certificate`)
        and whether a ray proved its ``infeasible``/``unbounded``.
    """

    status: str
    solver: str
    solve_time_s: float
    message: str | None = None
    raw_status: str | None = None
    confirmed_by: str | None = None
    violation: float | None = None
    gap: float | None = None
    confirm_time_s: float = 0.0
    backend_time_s: float = 0.0
    #: Native routes: forcedist's certificate of the answer (``None`` otherwise).
    certificate: Any = None
    #: Native routes: an ``infeasible``/``unbounded`` proved by a certified ray.
    proved: bool = False


class RouteCapabilityError(CapabilityError):
    """A :class:`CapabilityError` that also says why the route refuses the class."""

    def __init__(self, route: Route, problem_class: str) -> None:
        super().__init__(route.name, problem_class, capable_solvers(problem_class))
        reason = route.refusal(problem_class)
        if reason:
            self.args = (f"{self.args[0]} ({route.name}: {reason})",)


def _run(route: Route, problem: cp.Problem, profile: str,
         settings: dict[str, Any]) -> tuple[RawOutcome, dict[str, float]]:
    options, gates = settings_for(route.profile_key, profile, settings)
    if "time_limit_ignored" in gates:
        log.warning("%s has no time limit setting; time_limit ignored", route.name)
    if route.native:
        options[TOL_OPTION] = gates["certificate_tol"]
    try:
        raw = route.backend(problem, options)
    except (ForcedistError, *_NOT_BACKEND):
        raise
    except Exception as exn:
        raise SolverError(route.name, f"{type(exn).__name__}: {exn}") from exn
    return raw, gates


def to_confirm(status: str, proved: bool, problem_class: str, reliable: frozenset[str],
               vague: bool = False) -> bool:
    """Whether a claim of ``status`` asks a second route before it is reported: an
    unproved ``infeasible`` or ``unbounded`` from a route not ``reliable`` for the class
    or in ``vague`` words, and every unproved ``unbounded`` (force distribution's
    objectives are bounded: an unbounded claim without a certified ray is a back-end's
    numerical trouble more often than an answer, a reliable route's too).  The rule of
    :func:`solve_cvxpy` and of the native path (``Program``) alike."""
    return status in ("infeasible", "unbounded") and not proved and (
        problem_class not in reliable or vague or status == "unbounded")


def _confirm(problem: cp.Problem, problem_class: str, route: Route, raw: RawOutcome,
             profile: str, settings: dict[str, Any]) -> tuple[Verdict, str | None]:
    """Ask a reliable route whether ``problem`` is infeasible (unbounded), as ``route`` claims.

    The confirming route gets the same profile and time limit, none of the
    first route's own options (their names are the first back-end's).
    """
    keep = {k: v for k, v in settings.items() if k == "time_limit"}
    claim = raw.status
    said = f"{route.name} said {claim} ({raw.raw_status})"
    for name in CONFIRMERS[problem_class]:
        other = get_route(name)
        if name == route.name or not other.installed:
            continue
        try:
            second, gates = _run(other, problem, profile, keep)
        except SolverError as exn:
            log.warning("confirming with %s failed: %s", name, exn)
            continue
        verdict = _verdict(other, problem, second, gates, problem_class)
        if verdict.status == claim and not needs_confirmation(second):
            return Verdict(claim, f"{said}; confirmed by {name}", None, None), name
        if verdict.status in ("optimal", "inaccurate", "unbounded", "infeasible") and not (
            needs_confirmation(second)
        ):
            message = f"{said}; overturned by {name}: {verdict.status}"
            if verdict.message:
                message += f" ({verdict.message})"
            return Verdict(verdict.status, message, verdict.violation, verdict.gap), name
    return Verdict("error", f"{said}; no reliable route could confirm it", None, None), None


def solve_cvxpy(
    problem: cp.Problem,
    solver: str | None,
    problem_class: str,
    profile: str = "default",
    **settings: Any,
) -> Outcome:
    """Solve ``problem`` through a route, check the answer and normalise the status.

    Parameters
    ----------
    problem
        A cvxpy problem (parameters set); its variables hold the answer afterwards.
    solver
        Route name, or ``None`` for :func:`default_solver` of the class.
    problem_class
        ``"LP"``, ``"QP"`` or ``"SOCP"``, as the formulation knows it.
    profile
        ``"default"`` or ``"high_accuracy"`` (see :mod:`forcedist.solvers.profiles`).
    **settings
        Back-end options by their own names, ``time_limit`` in seconds (mapped
        onto the back-end's option; ignored with a warning where it has none),
        ``feasibility_tol`` and ``gap_tol`` (the solver layer's gates).

    Raises
    ------
    UnknownSolverError, CapabilityError, SolverNotInstalledError
        For a bad route choice (input errors).
    SolverError
        When the back-end raises; its message is kept and chained (``from``).
    """
    name = solver or default_solver(problem_class)
    route = get_route(name)
    if problem_class not in route.classes:
        raise RouteCapabilityError(route, problem_class)
    if not route.installed:
        raise SolverNotInstalledError(name, f"not installed; install it with `{route.install}`")
    start = time.perf_counter()
    raw, gates = _run(route, problem, profile, settings)
    backend_time = time.perf_counter() - start
    verdict = _verdict(route, problem, raw, gates, problem_class)
    confirmed_by, confirm_time = None, 0.0
    if to_confirm(verdict.status, raw.proved, problem_class, route.reliable,
                  needs_confirmation(raw)):
        begin = time.perf_counter()
        verdict, confirmed_by = _confirm(problem, problem_class, route, raw, profile,
                                         settings)
        confirm_time = time.perf_counter() - begin
    if verdict.status != raw.status:
        log.info("%s: claimed %s, reported %s: %s", name, raw.raw_status, verdict.status,
                 verdict.message)
    return Outcome(verdict.status, name, time.perf_counter() - start, verdict.message,
                   raw.raw_status, confirmed_by, verdict.violation, verdict.gap, confirm_time,
                   backend_time, raw.certificate, raw.proved)


def _verdict(route: Route, problem: cp.Problem, raw: RawOutcome, gates: dict[str, float],
             problem_class: str) -> Verdict:
    """The checked status: a native route's certificate has decided it already.

    (A native route that fell back to cvxpy for a problem without a native form
    returns no certificate: its answer is checked like any cvxpy route's.)
    """
    if route.native and (raw.certificate is not None or raw.proved
                         or raw.status not in ("optimal", "inaccurate")):
        return Verdict(raw.status, raw.message, None, raw.gap)
    return check(problem, raw, gates, residuals=problem_class not in route.reliable)
