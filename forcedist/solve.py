"""``forcedist.solve``: the front door of the formulation registry.

Every answer leaves through :func:`finalize`, which verifies the forces
against equilibrium, friction and the stance's limits.  An optimiser's answer
that fails is ``inaccurate``; a closed-form answer keeps ``optimal`` and
reports what it breaks.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from typing import Any

import numpy as np

from forcedist.errors import InputError, SolverError, StanceError
from forcedist.formulations.base import (
    ROUTE_DTYPE,
    STATUS_DTYPE,
    BatchResult,
    Formulation,
    Result,
    get_formulation,
)
from forcedist.model.batch import Solutions
from forcedist.model.friction import FrictionModel, get_friction
from forcedist.model.metrics import METRIC_NAMES
from forcedist.model.solution import DEFAULT_TOLERANCES, Solution, Tolerances, verify
from forcedist.model.stance import Stance
from forcedist.model.stance_batch import StanceBatch, verify_batch

log = logging.getLogger(__name__)


def solve(
    stance: Stance,
    method: str,
    *,
    friction: str | FrictionModel | None = None,
    solver: str | None = None,
    tolerances: Tolerances | None = None,
    **options: Any,
) -> Solution:
    """Distribute the load wrench of ``stance`` over its contacts.

    Parameters
    ----------
    stance
        The contacts and the load wrench.
    method
        A registered formulation name (``forcedist methods`` lists them).
    friction
        ``"pyramid"`` (default, the paper's eq. (10)), ``"cone"`` or
        ``"polyhedral-K[-outer]"``; closed-form methods are checked against it.
    solver
        A solver route name, or ``None`` for a reliable default for the problem
        class; closed-form methods take none (a name is an ``InputError``).
    tolerances
        What "verified" means; :class:`forcedist.model.Tolerances` defaults.
    **options
        Options of the method (each method lists its own).

    Returns
    -------
    Solution
        Verified: ``verified`` and ``violations`` say how the forces fare.

    Raises
    ------
    InputError
        Bad input: an unknown method, solver, friction model or option, a solver
        for a closed-form method, or a stance the method cannot handle (e.g.
        collinear contacts).
    """
    if not isinstance(stance, Stance):
        raise InputError(f"stance must be a forcedist.Stance, got {type(stance).__name__}")
    formulation = get_formulation(method)
    if solver is not None and not formulation.optimiser:
        raise InputError(f"method {method!r} is closed-form: it takes no solver "
                         f"(got solver={solver!r}; leave it out)")
    model = get_friction(friction)
    formulation.check_options(options)
    try:
        result = formulation.solve(stance, model, solver, **options)
    except InputError:
        raise
    except SolverError as exn:
        log.info("%s: %s", method, exn)  # the answer says it: status error, its message
        result = Result("error", solver=getattr(exn, "solver", solver), message=str(exn))
    return finalize(stance, formulation, model, result, tolerances or DEFAULT_TOLERANCES)


def solve_many(
    stances: Sequence[Stance] | StanceBatch,
    method: str,
    *,
    friction: str | FrictionModel | None = None,
    solver: str | None = None,
    tolerances: Tolerances | None = None,
    **options: Any,
) -> Solutions:
    """Solve many stances with one method: the answers of :func:`solve`, as arrays.

    Parameters are those of :func:`solve`; ``stances`` is a sequence of
    :class:`Stance` (contact counts may differ) or a :class:`StanceBatch`.
    Stances are grouped by shape (contact count; stances with force limits or
    linear constraints on their own); a group is solved by the formulation's
    batched form where it has one (closed forms vectorised over the batch,
    optimisers on kept native sessions with the stances' parameters computed for
    the whole batch at once), one stance at a time otherwise.  Every answer is
    verified (over the whole batch at once) as :func:`solve` verifies one.  A
    stance the method cannot handle (collinear contacts for method (a)...) gets
    status ``error`` and the reason in ``messages``; bad options raise before
    anything is solved.

    Returns
    -------
    Solutions
        Arrays over the batch in the order given (``forces`` padded with NaN),
        ``solutions[i]`` the i-th :class:`Solution`.

    Raises
    ------
    InputError
        As :func:`solve` (an unknown method, friction model, solver or option; a
        solver for a closed form), before any stance is solved.
    """
    formulation = get_formulation(method)
    if solver is not None and not formulation.optimiser:
        raise InputError(f"method {method!r} is closed-form: it takes no solver "
                         f"(got solver={solver!r}; leave it out)")
    model = get_friction(friction)
    formulation.check_options(options)
    tol = tolerances or DEFAULT_TOLERANCES
    if isinstance(stances, StanceBatch):
        groups: list[tuple[list[int], StanceBatch | list[Stance]]] = [
            (list(range(len(stances))), stances)]
        counts = [stances.n] * len(stances)
    else:
        stances = list(stances)
        for i, stance in enumerate(stances):
            if not isinstance(stance, Stance):
                raise InputError(f"stances[{i}] must be a forcedist.Stance, "
                                 f"got {type(stance).__name__}")
        keyed: dict[tuple[int, bool], list[int]] = {}
        for i, stance in enumerate(stances):
            plain = not stance.has_limits and stance.linear_constraints is None
            keyed.setdefault((stance.n, plain), []).append(i)
        groups = []
        for (_, plain), idx in keyed.items():
            members = [stances[i] for i in idx]
            groups.append((idx, StanceBatch.from_stances(members) if plain else members))
        counts = [s.n for s in stances]
    out = _Collector(formulation.name, model.name, counts)
    for idx, group in groups:
        result = None
        if isinstance(group, StanceBatch):
            result = formulation.solve_batch(group, model, solver, **options)
        if result is not None and isinstance(group, StanceBatch):
            out.take_batch(idx, group, formulation, model, result, tol)
            continue
        members = [group.stance(i) for i in range(len(group))] if isinstance(
            group, StanceBatch) else group
        for i, stance in zip(idx, members, strict=True):
            try:
                out.take(i, solve(stance, method, friction=model, solver=solver,
                                  tolerances=tol, **options))
            except StanceError as exn:  # this stance only (e.g. collinear contacts)
                out.fail(i, str(exn))
    return out.solutions()


class _Collector:
    """The arrays of a :class:`Solutions`, filled group by group."""

    def __init__(self, method: str, friction: str, counts: list[int]) -> None:
        self.method, self.friction = method, friction
        N = len(counts)
        self.n = np.asarray(counts, dtype=np.int64)
        self.status = np.full(N, "error", dtype=STATUS_DTYPE)
        self.forces = np.full((N, int(self.n.max(initial=0)), 3), np.nan)
        self.objective = np.full(N, np.nan)
        self.verified = np.zeros(N, dtype=bool)
        self.solver = np.full(N, "", dtype=ROUTE_DTYPE)
        self.solve_time = np.zeros(N)
        self.build_time = np.zeros(N)
        self.metrics = {k: np.full(N, np.nan) for k in METRIC_NAMES}
        self.violations = {k: np.full(N, np.nan)
                           for k in ("friction", "normal_limits", "linear_constraints")}
        self.extras: Sequence[dict[str, Any] | None] = [None] * N
        self.messages: list[str | None] = [None] * N

    def take(self, i: int, sol: Solution) -> None:
        if not isinstance(self.extras, list):
            self.extras = list(self.extras)
        self.status[i] = sol.status
        if sol.forces is not None:
            self.forces[i, : len(sol.forces)] = sol.forces
        self.objective[i] = np.nan if sol.objective is None else sol.objective
        self.verified[i] = sol.verified
        self.solver[i] = sol.solver or ""
        self.solve_time[i], self.build_time[i] = sol.solve_time_s, sol.build_time_s
        for k, v in sol.metrics.items():
            self.metrics[k][i] = np.nan if v is None else v
        for k, v in sol.violations.items():
            self.violations[k][i] = v
        self.extras[i], self.messages[i] = sol.extras, sol.message  # type: ignore[index]

    def fail(self, i: int, message: str) -> None:
        self.status[i], self.messages[i] = "error", message

    def take_batch(self, idx: list[int], batch: StanceBatch, formulation: Formulation,
                   friction: FrictionModel, result: BatchResult, tol: Tolerances) -> None:
        rows = np.asarray(idx)
        status = result.status.astype(STATUS_DTYPE)
        has = (status == "optimal") | (status == "inaccurate")
        forces = result.forces
        forces_c = result.forces_c
        if not has.all():
            forces[~has] = np.nan
            forces_c = None
        bad = has & np.isnan(forces.reshape(len(status), -1).sum(axis=1))
        if bad.any():
            forces[bad] = np.nan
            status[bad] = "error"
            has &= ~bad
            forces_c = None
        verified, violations, metrics = verify_batch(batch, forces, friction, tol, forces_c)
        messages = list(result.messages)
        for j in np.flatnonzero(bad):
            messages[j] = "the method returned non-finite forces"
        if formulation.optimiser:
            demoted = (status == "optimal") & ~verified
            status[demoted] = "inaccurate"
            for j in np.flatnonzero(demoted):
                messages[j] = messages[j] or "the solver's answer fails forcedist's checks"
        n = batch.n
        objective = np.where(has, result.objective, np.nan)
        solver = result.solver if formulation.optimiser else np.full(len(rows), "", ROUTE_DTYPE)
        if len(rows) == len(self.extras) and n == self.forces.shape[1]:
            # the whole batch in one group, in order: adopt the arrays
            self.status, self.forces, self.objective = status, forces, objective
            self.verified, self.solver = verified, solver.astype(ROUTE_DTYPE)
            self.solve_time, self.build_time = result.solve_time_s, result.build_time_s
            self.metrics, self.violations = metrics, violations
            self.extras, self.messages = result.extras, messages  # (extras may be lazy)
            return
        self.status[rows] = status
        self.forces[rows, :n] = forces
        self.objective[rows] = objective
        self.verified[rows] = verified
        self.solver[rows] = solver
        self.solve_time[rows], self.build_time[rows] = result.solve_time_s, result.build_time_s
        for k, v in metrics.items():
            self.metrics[k][rows] = v
        for k, v in violations.items():
            self.violations[k][rows] = v
        extras = self.extras if isinstance(self.extras, list) else list(self.extras)
        for at, row in enumerate(idx):
            extras[row], self.messages[row] = result.extras[at], messages[at]
        self.extras = extras

    def solutions(self) -> Solutions:
        return Solutions(self.method, self.friction, self.status, self.n,
                         self.forces, self.objective, self.verified, self.metrics,
                         self.solver, self.solve_time, self.build_time,
                         self.violations, self.extras, self.messages)


def failed_checks(stance: Stance, violations: dict[str, float],
                  metrics: dict[str, float | None], tolerances: Tolerances) -> str:
    """What forcedist's verification found wrong with a force set, in the output's units."""
    allowed = tolerances.force * stance.load_scale
    parts = [f"{name.replace('_', ' ')} violated by {value:.3g} N" for name, value in
             violations.items() if value > allowed]
    for name in ("force_residual", "moment_residual"):
        value = metrics.get(name)
        if value is not None and value > tolerances.residual:
            parts.append(f"{name.replace('_', ' ')} {value:.2g} (relative)")
    detail = ", ".join(parts) or "the checks"
    return (f"the forces fail forcedist's checks: {detail} (tolerances {allowed:.3g} N, "
            f"{tolerances.residual:g} relative)")


def finalize(
    stance: Stance,
    formulation: Formulation,
    friction: FrictionModel,
    result: Result,
    tolerances: Tolerances = DEFAULT_TOLERANCES,
) -> Solution:
    """Verify a formulation's raw result and wrap it as a :class:`Solution`."""
    status, message = result.status, result.message
    forces = result.forces
    objective = result.objective
    if status not in ("optimal", "inaccurate"):
        forces, objective = None, None
    if forces is not None:
        forces = np.asarray(forces, dtype=float).reshape(stance.n, 3)
        if not np.isfinite(forces).all():
            status, forces, objective = "error", None, None
            message = "the method returned non-finite forces"
    if objective is not None and not np.isfinite(objective):
        objective = None
    verified = False
    violations: dict[str, float] = {}
    metrics: dict[str, float | None] = {}
    if forces is not None:
        verified, violations, metrics = verify(stance, forces, friction, tolerances)
        if not verified and formulation.optimiser and status in ("optimal", "inaccurate"):
            status = "inaccurate"
            failed = failed_checks(stance, violations, metrics, tolerances)
            message = f"{message}; {failed}" if message else failed
    return Solution(
        method=formulation.name,
        friction=friction.name,
        solver=result.solver if formulation.optimiser else None,
        status=status,
        forces=forces,
        objective=objective,
        metrics=metrics,
        verified=verified,
        violations=violations,
        solve_time_s=result.solve_time_s,
        build_time_s=result.build_time_s,
        extras=result.extras,
        message=message,
    )
