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

from forcedist.errors import InputError, SolverError
from forcedist.formulations.base import Formulation, Result, get_formulation
from forcedist.model.batch import Solutions
from forcedist.model.friction import FrictionModel, get_friction
from forcedist.model.solution import DEFAULT_TOLERANCES, Solution, Tolerances, verify
from forcedist.model.stance import Stance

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
        log.warning("%s: %s", method, exn)
        result = Result("error", solver=getattr(exn, "solver", solver), message=str(exn))
    return finalize(stance, formulation, model, result, tolerances or DEFAULT_TOLERANCES)


def solve_many(
    stances: Sequence[Stance],
    method: str,
    *,
    friction: str | FrictionModel | None = None,
    solver: str | None = None,
    tolerances: Tolerances | None = None,
    **options: Any,
) -> Solutions:
    """Solve many stances with one method: :func:`solve` for each, as arrays.

    Parameters are those of :func:`solve`; ``stances`` may mix contact counts.

    Returns
    -------
    Solutions
        Arrays over the batch in the order of ``stances`` (``forces`` padded
        with NaN), ``solutions[i]`` the i-th :class:`Solution`.

    Raises
    ------
    InputError
        As :func:`solve`, before any stance is solved.
    """
    stances = list(stances)
    for i, stance in enumerate(stances):
        if not isinstance(stance, Stance):
            raise InputError(f"stances[{i}] must be a forcedist.Stance, "
                             f"got {type(stance).__name__}")
    formulation = get_formulation(method)
    model = get_friction(friction)
    formulation.check_options(options)
    solutions = [solve(s, method, friction=model, solver=solver, tolerances=tolerances,
                       **options) for s in stances]
    return Solutions.from_solutions(formulation.name, model.name, solutions,
                                    [s.n for s in stances])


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
        if not np.all(np.isfinite(forces)):
            status, forces, objective = "error", None, None
            message = "the method returned non-finite forces"
    if objective is not None and not np.isfinite(objective):
        objective = None
    verified = False
    violations: dict[str, float] = {}
    metrics: dict[str, float | None] = {}
    if forces is not None:
        verified, violations, metrics = verify(stance, forces, friction, tolerances)
        if status == "optimal" and formulation.optimiser and not verified:
            status = "inaccurate"
            message = message or "the solver's answer fails forcedist's checks"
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
