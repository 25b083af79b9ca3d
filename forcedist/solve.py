"""``forcedist.solve``: the front door of the formulation registry.

Every answer leaves through :func:`finalize`, which verifies the forces
against equilibrium, friction and the stance's limits.  An optimiser's answer
that fails is ``inaccurate``; a closed-form answer keeps ``optimal`` and
reports what it breaks.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

import forcedist.kernel as kernel
from forcedist.errors import InputError, SolverError, StanceError
from forcedist.formulations.base import (
    ROUTE_DTYPE,
    STATUS_DTYPE,
    BatchResult,
    Formulation,
    Result,
    get_formulation,
)
from forcedist.model.batch import ExtrasColumns, Solutions
from forcedist.model.friction import FrictionModel, get_friction
from forcedist.model.metrics import METRIC_NAMES
from forcedist.model.solution import (
    DEFAULT_TOLERANCES,
    Solution,
    Tolerances,
    checked_tolerances,
    verify,
)
from forcedist.model.stance import Stance
from forcedist.model.stance_batch import StanceBatch, verify_batch
from forcedist.solvers.routes import get_route

log = logging.getLogger(__name__)

#: The violations every verified answer reports (:func:`forcedist.model.solution.verify`).
VIOLATION_NAMES = ("friction", "normal_limits", "linear_constraints")


#: A call's arguments checked once (:func:`checked_call`): (method, friction as given,
#: solver, the options' names) -> (formulation, friction model).  At most
#: :data:`CHECKED_CALLS` kept (then forgotten, and checked again).
_CHECKED: dict[tuple[Any, ...], tuple[Formulation, FrictionModel]] = {}
CHECKED_CALLS = 256


def checked_call(method: str, friction: str | FrictionModel | None, solver: str | None,
                 options: dict[str, Any]) -> tuple[Formulation, FrictionModel]:
    """The formulation and friction model of a call, its arguments checked (the method,
    a solver only for an optimiser, the friction model, the options' names): what every
    solve and solve_many asks first, found by one lookup when the same arguments came
    before (a registered name and a friction model stay what they are).

    Raises
    ------
    InputError
        As :func:`solve` says.
    """
    try:
        key = (method, friction, solver, *options) if options else (method, friction, solver)
        known = _CHECKED.get(key)
    except TypeError:  # an unhashable argument (a friction model's): checked each time
        key, known = None, None
    if known is not None:
        return known
    formulation = get_formulation(method)
    if solver is not None:
        if not formulation.optimiser:
            raise InputError(f"method {method!r} is closed-form: it takes no solver "
                             f"(got solver={solver!r}; leave it out)")
        get_route(solver)  # (an unknown name, "" included, raises with the valid ones)
    model = get_friction(friction)
    formulation.check_options(options)
    if key is not None:
        if len(_CHECKED) >= CHECKED_CALLS:
            _CHECKED.clear()
        _CHECKED[key] = (formulation, model)
    return formulation, model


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
    formulation, model = checked_call(method, friction, solver, options)
    tol = checked_tolerances(tolerances)
    fast = formulation.fast_solve(stance, model, solver, options, tol)
    if fast is not None:  # a certified, verified answer by the short path
        return fast
    try:
        result = formulation.solve(stance, model, solver, **options)
    except InputError:
        raise
    except SolverError as exn:
        log.info("%s: %s", method, exn)  # the answer says it: status error, its message
        result = Result("error", solver=getattr(exn, "solver", solver), message=str(exn))
    return finalize(stance, formulation, model, result, tol)


def solve_many(
    stances: Sequence[Stance] | StanceBatch,
    method: str,
    *,
    friction: str | FrictionModel | None = None,
    solver: str | None = None,
    tolerances: Tolerances | None = None,
    threads: int | None = None,
    **options: Any,
) -> Solutions:
    """Solve many stances with one method: the answers of :func:`solve`, as arrays.

    Parameters are those of :func:`solve`; ``stances`` is a sequence of
    :class:`Stance` (contact counts may differ) or a :class:`StanceBatch`.
    Stances are grouped by shape (contact count and which contacts have a normal-force
    limit; stances with linear constraints on their own); a group is solved by the
    formulation's batched form where it has one (closed forms vectorised over the
    batch, optimisers on kept native sessions with the stances' parameters computed
    for the whole batch at once; for an optimiser, a group of at least
    :data:`BATCH_FROM` stances by problem class, :data:`BATCH_FROM_ARRAYS` of a
    :class:`StanceBatch`),
    one stance at a time otherwise.  Every answer is
    verified (over the whole batch at once) as :func:`solve` verifies one.  A
    stance the method cannot handle (collinear contacts for method (a)...) gets
    status ``error`` and the reason in ``messages``; bad options raise before
    anything is solved.

    ``threads``: how many threads forcedist's simplex may split a batch over (runs of
    consecutive stances, at least 16 a thread, each warm-started on its own); ``None``:
    ``FORCEDIST_THREADS``, else the cores this process may run on
    (:func:`forcedist.kernel.threads`).  The answers are certified either way; where
    an LP's optimum is not unique, the vertex reported may depend on the split (its
    objective does not).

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
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):
        raise InputError(f"threads must be a positive int or None, got {threads!r}")
    with kernel.using_threads(threads):
        return _solve_many(stances, method, friction, solver, tolerances, options)


def _solve_many(stances: Sequence[Stance] | StanceBatch, method: str,
                friction: str | FrictionModel | None, solver: str | None,
                tolerances: Tolerances | None, options: dict[str, Any]) -> Solutions:
    """:func:`solve_many` with its threads set."""
    formulation, model = checked_call(method, friction, solver, options)
    tol = checked_tolerances(tolerances)
    group_of_stances = not isinstance(stances, StanceBatch)
    batch_from = _batch_from(formulation, model, options) if formulation.optimiser else 0
    alike: StanceBatch | None = None
    if isinstance(stances, StanceBatch):
        groups: list[tuple[NDArray[np.int64], StanceBatch | list[Stance]]] = [
            (np.arange(len(stances)), stances)]
        counts = np.full(len(stances), stances.n, dtype=np.int64)
    else:
        if isinstance(stances, (Stance, str, bytes)) or not hasattr(stances, "__iter__"):
            raise InputError("stances must be a sequence of forcedist.Stance or a "
                             f"forcedist.StanceBatch, got {type(stances).__name__}")
        stances = list(stances)
        alike = (StanceBatch.stacked_alike(stances)
                 if not formulation.optimiser or len(stances) >= batch_from else None)
    if alike is not None:  # one shape without limits or linear constraints: one batch
        groups = [(np.arange(len(stances)), alike)]
        counts = np.full(len(stances), alike.n, dtype=np.int64)
    elif not isinstance(stances, StanceBatch):
        # one batch per shape: the contact count and which contacts have a normal-force
        # limit; stances with linear constraints one by one
        if not all(isinstance(stance, Stance) for stance in stances):
            i, bad = next((i, s) for i, s in enumerate(stances) if not isinstance(s, Stance))
            raise InputError(f"stances[{i}] must be a forcedist.Stance, "
                             f"got {type(bad).__name__}")
        keys = [(len(s.contacts), s.linear_constraints is None, s.limited) for s in stances]
        keyed: dict[tuple[int, bool, tuple[int, ...]], list[int]] = {}
        if keys and keys.count(keys[0]) == len(keys):  # one shape (compared in C)
            keyed[keys[0]] = list(range(len(keys)))
        else:
            for i, key in enumerate(keys):
                rows_of = keyed.get(key)
                if rows_of is None:
                    keyed[key] = [i]
                else:
                    rows_of.append(i)
        sizes = [key[0] for key in keys]
        groups = []
        for (_, plain, _), rows in keyed.items():
            members = [stances[i] for i in rows]
            batched = plain and (not formulation.optimiser or len(rows) >= batch_from)
            groups.append((np.asarray(rows, dtype=np.int64),
                           StanceBatch.stacked(members) if batched else members))
        counts = np.asarray(sizes, dtype=np.int64)
    out = _Collector(formulation.name, model.name, counts)
    for idx, group in groups:
        done = 0
        if isinstance(group, StanceBatch) and (not formulation.optimiser or len(group) >= (
                batch_from if group_of_stances else BATCH_FROM_ARRAYS)):
            done = _solve_group(out, idx, group, formulation, model, solver, tol, options)
            if done == len(group):
                continue
        # one by one: a batch's stances as views of its arrays (checked when it was made)
        members = [group.view(i) for i in range(done, len(group))] if isinstance(
            group, StanceBatch) else group
        for i, stance in zip(idx[done:].tolist(), members, strict=True):
            try:
                # solve's short path first (the arguments were checked above), then solve
                fast = formulation.fast_solve(stance, model, solver, options, tol)
                if fast is not None:
                    out.take(i, fast)
                    continue
                out.take(i, solve(stance, method, friction=model, solver=solver,
                                  tolerances=tol, **options))
            except StanceError as exn:  # this stance only (e.g. collinear contacts)
                out.fail(i, str(exn))
    return out.solutions()


#: The fewest stances of one shape, given as :class:`Stance` objects, an optimiser solves
#: as a batch, by problem class; fewer go one by one through :func:`solve` (its express
#: lane on the stances' own cached arrays), as a batch's fixed cost (the stances stacked,
#: the batch's parameters, verification and records: 0.3-0.7 ms) is then more than what
#: it saves per stance.  Measured on six-contact ASV stances (one run each, us a stance,
#: batch / one by one): LP (c) 80/56 at 16, 66/54 at 32, 54/51 at 64, 48/51 at 96 and
#: 128; the verdict (e) 65/34, 44/35, 36/34, 33/35, 29/35; with the tie-break 147/119 at
#: 24, 117/113 at 64, 105/109 at 96; the QP 33/24 at 24, 26/25 at 40, 22/27 at 64; the
#: SOCP (c) under the cone 701/671 at 16, 646/662 at 32, 370/381 at 64, and its verdict
#: 271/241, 244/239, 224/236; at 2 stances 420-480 against 35-115.  After the simplex's
#: batch became one kernel call (lp_gathered), on a loaded machine (two runs): LP (c)
#: 106-109/91-99 at 32, 94-95/86-95 at 48, 83-86/86-91 at 64, 79-85/88 at 80; the verdict
#: 77-84/60-61, 65-68/58, 54-58/54-57, 52-54/57.  After the express lane's kernel answers
#: made one by one cheaper (medians of four interleaved passes, a quieter machine): LP (c)
#: 46.2/38.5 at 48, 42.8/39.1 at 64, 39.9/41.4 at 96, 36.1/38.9 at 128; the verdict
#: 35.6/25.8, 29.5/25.3, 24.5/23.2, 22.8/24.8; the QP 23.8/18.5, 20.6/17.9, 16.8/17.5,
#: 15.9/18.5.  Closed forms are batches at any size (vectorised: 6-8 us a stance at 100
#: against 20-350 one by one).
#: After the simplex's batch went on threads, gathered from the values, with its
#: extras made when read (2 threads, medians of five interleaved passes, 2026-12-22): LP
#: (c) 32.8/31.5 at 48, 28.3/30.8 at 64, 25.5/30.0 at 80; with the tie-break 57.2/61.2
#: at 48, 54.2/60.6 at 64; the verdict 26.3/23.3 at 64, 24.2/23.4 at 80, 22.0/24.0 at
#: 96 (its own entry, :data:`BATCH_FROM_METHOD`); the QP 20.1/18.6 at 64, 19.2/19.1 at
#: 80, 16.9/18.6 at 96.  The batch on one thread (the other core busy): LP (c) 40.3/34.0
#: at 48, 31.0/31.3 at 64, 27.3/29.5 at 80: LPs batch from 64, where one thread keeps up.
BATCH_FROM: dict[str, int] = {"LP": 64, "QP": 80, "SOCP": 32}

#: :data:`BATCH_FROM` of a method and problem class whose crossover is not its class's.
BATCH_FROM_METHOD: dict[tuple[str, str], int] = {("feasibility", "LP"): 96}

#: :data:`BATCH_FROM` for a :class:`StanceBatch`, whose stances go one by one as views of
#: its arrays (each view computes what the express lane reads that the batch has not, the
#: verdict's pseudo-inverse of G among them): LP (c) batch/one by one 176/57 us a stance
#: at 4, 78/60 at 8, 55/60 at 16, 49/63 at 32; the verdict 142/79, 80/75, 47/71, 32/71;
#: the QP 95/42, 52/38, 30/35, 19/37 (a validated Stance made from each row took 170 us).
BATCH_FROM_ARRAYS = 12

#: Contacts per slice of a closed form's batched solve (6144 six-contact stances).  A
#: slice's working arrays, some forty of (n, stances), stay in the core's cache and are
#: reused from one slice to the next, where a whole batch's would be fresh memory, page by
#: page.  Measured on 10^5 six-contact stances (median of 7, all three closed forms):
#: slices of 4096 to 8192 stances within 5 % of each other, 6144 the fastest, 2048 and
#: 12288 slower, the whole batch at once about twice as slow.
CLOSED_FORM_SLICE = 36_864


def _batch_from(formulation: Formulation, model: FrictionModel, options: dict[str, Any]
                ) -> int:
    """:data:`BATCH_FROM` of the optimiser's problem class under these options."""
    resolved = getattr(formulation, "resolved", None)
    problem_class = (resolved(model, options)[1] if resolved is not None
                     else formulation.problem_class_for(model))
    own = BATCH_FROM_METHOD.get((formulation.name, problem_class))
    if own is not None:
        return own
    return BATCH_FROM.get(problem_class, min(BATCH_FROM.values()))


def _solve_group(out: _Collector, idx: NDArray[np.int64], group: StanceBatch,
                 formulation: Formulation, model: FrictionModel, solver: str | None,
                 tol: Tolerances, options: dict[str, Any]) -> int:
    """Solve a batch by the formulation's batched form into ``out``: how many stances it took
    (from the first; 0 when the formulation has no batched form for these options).

    Closed forms go slice by slice (:data:`CLOSED_FORM_SLICE` contacts), each stance's
    answer independent of the others; optimisers get the whole batch (one kept session,
    one certificate pass).
    """
    count = len(group)
    step = max(count if formulation.optimiser else CLOSED_FORM_SLICE // group.n, 1)
    for start in range(0, count, step):
        stop = min(start + step, count)
        part = group if stop - start == count else group._rows(start, stop)
        result = formulation.solve_batch(part, model, solver, **options)
        if result is None:
            return start
        # a group's indices increase: one that has every row is the whole output, in order
        rows = slice(start, stop) if len(idx) == len(out.n) else idx[start:stop]
        out.take_batch(rows, part, formulation, model, result, tol)
    return count


class _Collector:
    """The arrays of a :class:`Solutions`, filled group by group (a batch slice by slice).

    Every row is written once, by :meth:`take`, :meth:`fail` or :meth:`take_batch`, each
    writing the whole row of every array allocated empty here (status, forces,
    objective, metrics, violations): the output is not filled twice.
    """

    def __init__(self, method: str, friction: str, counts: NDArray[np.int64]) -> None:
        self.method, self.friction = method, friction
        N = len(counts)
        self.n = counts
        self.status = np.empty(N, dtype=STATUS_DTYPE)
        self.forces = np.empty((N, int(self.n.max(initial=0)), 3))
        self.objective = np.empty(N)
        self.verified = np.zeros(N, dtype=bool)
        self.solver = np.zeros(N, dtype=ROUTE_DTYPE)  # "" everywhere
        self.solve_time = np.zeros(N)
        self.build_time = np.zeros(N)
        self.metrics = {k: np.empty(N) for k in METRIC_NAMES}
        self.violations = {k: np.empty(N) for k in VIOLATION_NAMES}
        self.extras: Sequence[dict[str, Any] | None] = [None] * N
        self.messages: list[str | None] = [None] * N
        #: Lazy extras of consecutive slices covering the batch from row 0, in order.
        self.columns: list[ExtrasColumns] = []
        #: Rows taken one by one, not filed yet (:meth:`take`).
        self.taken: list[tuple[int, Solution]] = []
        self.covered = 0

    def take(self, i: int, sol: Solution) -> None:
        """Row i is ``sol`` (filed with the other taken rows by :meth:`_file`, column by
        column: a row's dozen scalar writes into numpy arrays took 7 us a stance)."""
        self.taken.append((i, sol))

    def _file(self) -> None:
        """The rows :meth:`take` kept, written into the arrays, one assignment a column."""
        taken = self.taken
        if not taken:
            return
        self.taken = []
        rows = np.fromiter((i for i, _ in taken), dtype=np.int64, count=len(taken))
        sols = [sol for _, sol in taken]
        nan = math.nan
        self.status[rows] = [sol.status for sol in sols]
        self.objective[rows] = [nan if sol.objective is None else sol.objective
                                for sol in sols]
        self.verified[rows] = [sol.verified for sol in sols]
        self.solver[rows] = [sol.solver or "" for sol in sols]
        self.solve_time[rows] = [sol.solve_time_s for sol in sols]
        self.build_time[rows] = [sol.build_time_s for sol in sols]
        for k, values in self.metrics.items():
            values[rows] = [nan if (v := sol.metrics.get(k)) is None else v for sol in sols]
        for k, values in self.violations.items():
            values[rows] = [sol.violations.get(k, nan) for sol in sols]
        self.forces[rows] = nan
        by_count: dict[int, tuple[list[int], list[NDArray[np.float64]]]] = {}
        extras, messages = self._extras_list(), self.messages
        for i, sol in taken:
            if sol.forces is not None:
                at, forces = by_count.setdefault(len(sol.forces), ([], []))
                at.append(i)
                forces.append(sol.forces)
            extras[i], messages[i] = sol.extras, sol.message
        for n, (at, forces) in by_count.items():  # the rows of each contact count at once
            self.forces[at, :n] = forces

    def fail(self, i: int, message: str) -> None:
        self.status[i], self.messages[i] = "error", message
        self.forces[i] = self.objective[i] = np.nan
        for values in (*self.metrics.values(), *self.violations.values()):
            values[i] = np.nan

    def _extras_list(self) -> list[dict[str, Any] | None]:
        if not isinstance(self.extras, list):
            self.extras = list(self.extras)
        return self.extras

    def take_batch(self, rows: slice | NDArray[np.int64], batch: StanceBatch,
                   formulation: Formulation, friction: FrictionModel, result: BatchResult,
                   tol: Tolerances) -> None:
        """Verify a batch's result (:func:`verify_batch`) and file it at ``rows``.

        ``rows`` is a slice when the batch is consecutive rows of the output (a slice of
        a :class:`StanceBatch`), else the rows' indices.
        """
        self._file()  # (a batch of every row adopts its arrays: nothing may wait to be filed)
        count = len(batch)
        status = result.status.astype(STATUS_DTYPE, copy=False)
        has = status == "optimal"
        if not has.all():
            has |= status == "inaccurate"
        forces, forces_c = result.forces, result.forces_c
        if not has.all():
            forces[~has] = np.nan
            if forces_c is not None:
                forces_c[:, :, ~has] = np.nan
        total = (forces_c.reshape(-1, count).sum(axis=0) if forces_c is not None
                 else forces.reshape(count, -1).sum(axis=1))
        bad = has & np.isnan(total)
        messages = result.messages
        if bad.any():
            forces[bad] = np.nan
            if forces_c is not None:
                forces_c[:, :, bad] = np.nan
            status[bad] = "error"
            has &= ~bad
            messages = list(messages)
            for j in np.flatnonzero(bad):
                messages[j] = "the method returned non-finite forces"
        verified, violations, metrics = verify_batch(batch, forces, friction, tol, forces_c)
        if formulation.optimiser:
            demoted = (status == "optimal") & ~verified
            if demoted.any():
                status[demoted] = "inaccurate"
                messages = list(messages)
                for j in np.flatnonzero(demoted):
                    messages[j] = messages[j] or "the solver's answer fails forcedist's checks"
        n = batch.n
        objective = result.objective if has.all() else np.where(has, result.objective, np.nan)
        if (isinstance(rows, slice) and rows.start == 0 and rows.stop == len(self.n)
                and n == self.forces.shape[1]):
            # the whole batch in one group, in order: adopt the arrays
            self.status, self.objective = status, objective
            self.forces = np.ascontiguousarray(forces)
            self.verified = verified
            if formulation.optimiser:
                self.solver = result.solver.astype(ROUTE_DTYPE)
            self.solve_time, self.build_time = result.solve_time_s, result.build_time_s
            self.metrics, self.violations = metrics, violations
            self.extras, self.messages = result.extras, list(messages)  # (extras may be lazy)
            return
        self.status[rows] = status
        self.forces[rows, :n] = forces
        if n < self.forces.shape[1]:
            self.forces[rows, n:] = np.nan
        self.objective[rows] = objective
        self.verified[rows] = verified
        if formulation.optimiser:
            self.solver[rows] = result.solver
        self.solve_time[rows], self.build_time[rows] = result.solve_time_s, result.build_time_s
        for k, values in self.metrics.items():
            values[rows] = metrics[k]
        for k, values in self.violations.items():
            values[rows] = violations[k]
        extras = result.extras
        if isinstance(rows, slice):
            if rows.start == self.covered and isinstance(extras, ExtrasColumns):
                self.columns.append(extras)  # kept lazy: joined by solutions()
                self.covered = rows.stop
            else:
                self._extras_list()[rows] = list(extras)
            self.messages[rows] = list(messages)
            return
        listed = self._extras_list()
        for at, row in enumerate(rows.tolist()):
            listed[row], self.messages[row] = extras[at], messages[at]

    def solutions(self) -> Solutions:
        self._file()
        extras = self.extras
        if self.columns:
            joined = _join_columns(self.columns)
            if self.covered == len(self.n):
                extras = joined
            else:
                extras = list(extras)
                extras[: self.covered] = list(joined)
        return Solutions(self.method, self.friction, self.status, self.n,
                         self.forces, self.objective, self.verified, self.metrics,
                         self.solver, self.solve_time, self.build_time,
                         self.violations, extras, self.messages)


def _join_columns(parts: list[ExtrasColumns]) -> Sequence[dict[str, Any] | None]:
    """Consecutive slices' lazy extras as one sequence (still lazy when their names agree)."""
    if len(parts) == 1:
        return parts[0]
    keys = parts[0].columns.keys()
    if all(p.columns.keys() == keys for p in parts):
        return ExtrasColumns({k: np.concatenate([p.columns[k] for p in parts]) for k in keys},
                             np.concatenate([p.valid for p in parts]))
    return [e for p in parts for e in p]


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
    if objective is not None and not math.isfinite(float(objective)):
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
