"""One cvxpy problem of a formulation, solved through any route: :class:`Program`.

A formulation declares its problems once per structure (the main one, its
tie-break, a margin problem...).  Each is a :class:`Program`: the cvxpy
problem, and the parameter values of the current stance in a plain dict
(shared by every program of a structure, filled by
:meth:`forcedist.formulations.convex.StanceProblem.set_stance`), so that no
cvxpy object is touched on the native path:

- a ``native:`` route copies the values into the compiled problem's parameter
  vector (:mod:`forcedist.solvers.native`), applies the map, runs the kept
  session and reads the answer through index maps;
- any other route writes the values into the cvxpy parameters and runs
  :func:`forcedist.solvers.solve_cvxpy`.

Either way the solve returns a :class:`Run`, which reads variables, duals and
the objective the same way.  An ``infeasible`` or ``unbounded`` from a native
route that no certified ray proves is confirmed by the reliable native routes on
the same data where the solver layer's rule says so
(:func:`~forcedist.solvers.registry.to_confirm`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from forcedist.errors import CapabilityError, SolverError, SolverNotInstalledError
from forcedist.solvers import get_route, solve_cvxpy
from forcedist.solvers.native import Compiled, NativeOutcome, compiled_for, solve_data
from forcedist.solvers.native.certify import Certificate, within
from forcedist.solvers.native.compiler import ConicData
from forcedist.solvers.native.session import Answer, changed
from forcedist.solvers.profiles import settings_for
from forcedist.solvers.registry import RouteCapabilityError, to_confirm
from forcedist.solvers.resolve import CVXPY_KEYWORDS
from forcedist.solvers.routes import CONFIRMERS, Route


def set_value(param: cp.Parameter, value: Any) -> None:
    """``param.value = value`` without cvxpy's check where that check cannot fail.

    cvxpy's setter projects the value onto the parameter's attributes (nonneg,
    symmetric ...) and compares (about 50 us a parameter).  For a parameter
    without attributes the projection is the identity, so a finite float
    array of the right shape is stored as it is (the value cvxpy would
    store); anything else goes through the setter, which raises as before.
    """
    array = np.asarray(value, dtype=float)
    if (array.shape == param.shape and np.isfinite(array).all()
            and not any(v for v in param.attributes.values() if v is not None)):
        param.save_value(array)
    else:
        param.value = value


@dataclass
class Run:
    """The outcome of one :meth:`Program.solve`, whatever the route.

    Attributes
    ----------
    status
        ``optimal`` (certified on native routes), ``inaccurate``, ``infeasible``,
        ``unbounded`` or ``error``.
    solver
        The route whose answer this is (a confirming route when it overturned).
    solve_time_s
        The whole solve (data, back-end, checks, confirmation).
    message
        Why the status differs from the back-end's claim, or who confirmed it.
    certificate
        forcedist's certificate (native routes), else ``None``.
    proved
        ``infeasible``/``unbounded`` proved by a certified ray.
    confirmed_by
        The route that confirmed or overturned an ``infeasible``/``unbounded``.
    asked
        The route asked, when another one supplied the answer.
    """

    status: str
    solver: str
    solve_time_s: float
    message: str | None = None
    certificate: Any = None
    proved: bool = False
    confirmed_by: str | None = None
    asked: str | None = None
    backend_time_s: float = 0.0
    _program: Program | None = field(default=None, repr=False)
    _x: NDArray[np.float64] | None = field(default=None, repr=False)
    _y: NDArray[np.float64] | None = field(default=None, repr=False)
    _data: ConicData | None = field(default=None, repr=False)
    _objective: float | None = field(default=None, repr=False)

    @property
    def native(self) -> bool:
        """True when the answer came through the native path (x and y are kept)."""
        return self._x is not None

    @property
    def has_answer(self) -> bool:
        return self.status in ("optimal", "inaccurate")

    def value(self, var: cp.Variable) -> NDArray[np.float64] | None:
        """A variable's value in this answer (``None`` without one)."""
        if not self.has_answer:
            return None
        if self._x is not None and self._program is not None:
            entry = self._program.compiled
            assert entry is not None
            return entry.native.variable_value(var, self._x)
        value = var.value
        return None if value is None else np.asarray(value, dtype=float)

    def scaled_value(self, var: cp.Variable, unit: float) -> NDArray[np.float64] | None:
        """:meth:`value` times ``unit`` (the forces in newtons; ``None`` without an answer)."""
        if not self.has_answer:
            return None
        if self._x is not None and self._program is not None:
            return self._program.scaled_value(var, self._x, unit)
        value = self.value(var)
        return None if value is None else np.asarray(value, dtype=float) * unit

    def dual(self, con: cp.Constraint) -> NDArray[np.float64] | None:
        """A constraint's dual value in this answer (flat; ``None`` without one)."""
        if not self.has_answer:
            return None
        if self._y is not None and self._program is not None:
            entry = self._program.compiled
            assert entry is not None
            return entry.native.dual_value(con, self._y)
        value = con.dual_value
        return None if value is None else np.ravel(np.asarray(value, dtype=float))

    @property
    def objective(self) -> float | None:
        """The problem's objective at the answer (solver units, the problem's own sense)."""
        if not self.has_answer:
            return None
        return self._objective

    @property
    def dual_bound_error(self) -> float:
        """How far :attr:`dual_bound` can be from a true bound (solver units).

        Weak duality holds exactly only for an exactly dual-feasible y; with a
        stationarity residual r (and a dual-cone violation, both in the
        certificate's ``dual``), the bound moves by at most |r|_inf ||x*||_1, bounded
        here by twice the answer's ||x||_1 plus one.  Infinite without a certificate.
        """
        cert = self.certificate
        if cert is None or cert.dual is None or self._x is None or self._data is None:
            return math.inf
        return float(dual_bound_error(cert.dual, np.abs(self._data.c).max(initial=0.0),
                                      np.abs(self._x).sum()))

    @property
    def dual_bound(self) -> float | None:
        """The certified bound on the optimum from the dual (native, optimal): an upper
        bound for a maximisation, a lower bound for a minimisation; ``None`` otherwise."""
        cert = self.certificate
        if not self.native or cert is None or cert.dual_objective is None or self._program is None:
            return None
        return cert.dual_objective if self._program.minimise else -cert.dual_objective


def dual_bound_error(dual: Any, c_norm: Any, x_l1: Any) -> Any:
    """How far a dual bound can be from a true bound (solver units), from the
    certificate's relative dual violation, max |c| and ||x||_1 (floats, or arrays of a
    batch): |r|_inf ||x*||_1 with |r|_inf <= dual (1 + |c|) and ||x*||_1 bounded by twice
    the answer's ||x||_1 plus one (:attr:`Run.dual_bound_error`)."""
    return dual * (1.0 + c_norm) * 2.0 * (1.0 + x_l1)


_SETTINGS: dict[tuple[str, str], tuple[str, dict[str, Any], float]] = {}


def route_settings(route: str, profile: str, settings: dict[str, Any]
                    ) -> tuple[str, dict[str, Any], float]:
    """A native route's back-end key, its options and the certificate's tolerance
    (memoised per route and profile when no per-solve settings are given)."""
    if not settings and (route, profile) in _SETTINGS:
        return _SETTINGS[(route, profile)]
    info = get_route(route)
    own = {k: v for k, v in settings.items() if k not in CVXPY_KEYWORDS}
    options, gates = settings_for(info.profile_key, profile, own)
    found = (route.split(":", 1)[1], options, gates["certificate_tol"])
    if not settings:
        _SETTINGS[(route, profile)] = found
    return found


class Program:
    """A formulation's cvxpy problem with the values it is solved for (see the module docstring).

    Parameters
    ----------
    problem
        A DPP cvxpy problem over the structure's variables and parameters.
    values
        Parameter id -> value, shared by the structure's programs.
    """

    def __init__(self, problem: cp.Problem, values: dict[int, Any]) -> None:
        self.problem = problem
        self.values = values
        self.minimise = isinstance(problem.objective, cp.Minimize)
        self.parameters = problem.parameters()
        self._compiled: Compiled | None = None
        self._tried = False
        self._views: list[tuple[int, NDArray[np.float64]]] = []
        self._hot: dict[tuple[str, str, str], tuple[Route, HotRoute | None]] = {}

    def cold(self) -> None:
        """Forget the warm-start state (native sessions, cvxpy's solver cache), keep the
        compiled forms: the next solve answers as the first one did."""
        if self._compiled is not None:
            self._compiled.sessions.clear()
            self._compiled.options.clear()
            changed()
        self.problem._solver_cache = {}

    # ----- the two paths ---------------------------------------------------------
    def write_parameters(self) -> None:
        """Copy the values into the cvxpy parameters (for cvxpy routes and compiling)."""
        for param in self.parameters:
            set_value(param, self.values[param.id])

    @property
    def compiled(self) -> Compiled | None:
        """The native form (compiled at the first call; ``None`` if the problem has none)."""
        if not self._tried:
            self._tried = True
            self.write_parameters()
            self._compiled = compiled_for(self.problem)
            if self._compiled is not None:
                native = self._compiled.native
                self._views = [(param.id, native.slot(self._compiled.vector, param))
                               for param, _, _ in native.columns]
        return self._compiled

    def scaled_value(self, var: cp.Variable, x: NDArray[np.float64], unit: float
                     ) -> NDArray[np.float64]:
        """A variable's value in a canonical answer x of this (compiled) program, times
        ``unit`` (one product where the variable is a span of x)."""
        entry = self._compiled
        assert entry is not None
        select = entry.native.variables[var.id]
        if select.span is not None:
            return x[select.span[0]: select.span[1]] * unit
        return select.take(x) * unit

    def native_data(self) -> ConicData:
        """The conic data of the current values (the program must be native)."""
        entry = self.compiled
        assert entry is not None
        values = self.values
        found = entry.native.data_of(values)
        if found is not None:
            return found
        for pid, view in self._views:
            view[...] = values[pid]
        return entry.native.data(entry.vector)

    def solve(self, route: str, problem_class: str, profile: str = "default",
              settings: dict[str, Any] | None = None) -> Run:
        """Solve for the current values through ``route`` (see the module docstring).

        Raises
        ------
        UnknownSolverError, CapabilityError, SolverNotInstalledError
            For a bad route choice.
        SolverError
            When the back-end raises (its message kept).
        """
        settings = settings or {}
        info = get_route(route)
        if info.native:
            return self._solve_native(info, problem_class, profile, settings)
        self.write_parameters()
        start = time.perf_counter()
        outcome = solve_cvxpy(self.problem, route, problem_class, profile, **settings)
        run = Run(outcome.status, route, outcome.solve_time_s, outcome.message,
                  confirmed_by=outcome.confirmed_by, backend_time_s=outcome.backend_time_s,
                  _program=self)
        if outcome.confirmed_by and outcome.status in ("optimal", "inaccurate"):
            run.solver, run.asked = outcome.confirmed_by, route  # the confirmer's answer
        if run.has_answer:
            value = self.problem.objective.value
            run._objective = None if value is None else float(np.asarray(value))
        run.solve_time_s = time.perf_counter() - start
        return run

    def _solve_native(self, info: Route, problem_class: str, profile: str,
                      settings: dict[str, Any]) -> Run:
        route = info.name
        if problem_class not in info.classes:
            raise RouteCapabilityError(info, problem_class)
        if not info.installed:
            raise SolverNotInstalledError(route, f"not installed; install it with "
                                                 f"`{info.install}`")
        return self._native_run(route, problem_class, info.reliable, profile, settings,
                                route_settings(route, profile, settings))

    def _native_run(self, route: str, problem_class: str, reliable: frozenset[str],
                    profile: str, settings: dict[str, Any],
                    chosen: tuple[str, dict[str, Any], float]) -> Run:
        """A native route's solve after its checks: ``chosen`` is its back-end key, options
        and certificate tolerance (:func:`route_settings`), ``reliable`` the classes it is
        reliable for (an unproved claim of another class is confirmed)."""
        start = time.perf_counter()
        entry = self.compiled
        if entry is None:  # the route's own fallback to cvxpy (forcedist.solvers.native.route)
            self.write_parameters()
            via = solve_cvxpy(self.problem, route, problem_class, profile, **settings)
            run = Run(via.status, route, via.solve_time_s, via.message,
                      confirmed_by=via.confirmed_by, _program=self)
            if run.has_answer:
                value = self.problem.objective.value
                run._objective = None if value is None else float(np.asarray(value))
            return run
        data = self.native_data()
        outcome = self._native_outcome(entry, route, data, profile, settings, chosen)
        run = self._run_of(route, outcome, data)
        if to_confirm(outcome.status, outcome.certified, problem_class, reliable):
            run = self._confirm(entry, run, outcome, data, problem_class, profile, settings)
        run.solve_time_s = time.perf_counter() - start
        return run

    def hot(self, route: str, problem_class: str, profile: str = "default"
            ) -> HotRoute | None:
        """``route`` on this program with its checks passed and its settings read once
        (:class:`HotRoute`, kept per route, class and profile); ``None`` when the route
        is not a native one that can take the class here (:meth:`solve` then answers, or
        raises, as it does)."""
        key = (route, problem_class, profile)
        info = get_route(route)
        kept = self._hot.get(key)
        if kept is not None and kept[0] is info:  # (a route registered again is new)
            return kept[1]
        found = None
        if info.native and problem_class in info.classes and info.installed:
            found = HotRoute(self, route, problem_class, info.reliable, profile,
                             route_settings(route, profile, {}))
        self._hot[key] = (info, found)
        return found

    def _native_outcome(self, entry: Compiled, route: str, data: ConicData, profile: str,
                        settings: dict[str, Any],
                        chosen: tuple[str, dict[str, Any], float] | None = None
                        ) -> NativeOutcome:
        key, options, tol = chosen or route_settings(route, profile, settings)
        try:
            session = entry.session(key, data, options)
            return solve_data(session, data, tol)
        except (CapabilityError, SolverError):
            raise
        except Exception as exn:  # the back-end's own exception, kept
            raise SolverError(route, f"{type(exn).__name__}: {exn}") from exn

    def _run_of(self, route: str, outcome: NativeOutcome, data: ConicData) -> Run:
        answer: Answer = outcome.answer
        run = Run(outcome.status, route, 0.0, outcome.message, outcome.certificate,
                  outcome.certified, backend_time_s=answer.time_s, _program=self)
        if outcome.status in ("optimal", "inaccurate") and answer.x is not None:
            entry = self.compiled
            assert entry is not None
            run._x, run._y, run._data = answer.x, answer.y, data
            cert = outcome.certificate
            if (outcome.status == "optimal" and cert is not None
                    and cert.primal_objective is not None):
                # the certificate's primal objective: 1/2 x'Px + c'x + offset at this x
                value = cert.primal_objective
                run._objective = value if entry.native.minimize else -value
            else:
                run._objective = entry.native.objective_value(data, answer.x)
        return run

    def _confirm(self, entry: Compiled, run: Run, outcome: NativeOutcome, data: ConicData,
                 problem_class: str, profile: str, settings: dict[str, Any]) -> Run:
        """Ask the reliable native routes whether the claim stands (same data)."""
        claim = outcome.status
        said = f"{run.solver} said {claim} ({outcome.answer.raw_status})"
        keep = {k: v for k, v in settings.items() if k == "time_limit"}
        for name in CONFIRMERS[problem_class]:
            other = get_route(name)
            if (name == run.solver or not other.native or not other.installed
                    or problem_class not in other.classes):
                continue  # (the same data: native routes only)
            try:
                second = self._native_outcome(entry, name, data, profile, keep)
            except SolverError:
                continue
            if second.status == claim:
                run.message, run.confirmed_by = f"{said}; confirmed by {name}", name
                return run
            if second.status in ("optimal", "inaccurate", "infeasible", "unbounded"):
                new = self._run_of(name, second, data)
                new.asked, new.confirmed_by = run.solver, name
                new.message = f"{said}; overturned by {name}: {second.status}"
                return new
        run.status = "error"
        run.message = f"{said}; no reliable route could confirm it"
        return run


@dataclass(eq=False)
class HotRoute:
    """A program's native route with its checks passed and its settings read once
    (:meth:`Program.hot`): :meth:`solve` is :meth:`Program.solve` on that route, for a
    program solved again and again (the same data, session, certificate, rescue and
    confirmation; only the route's capability, installation and settings are not looked
    up again).
    """

    program: Program
    route: str
    problem_class: str
    reliable: frozenset[str]
    profile: str
    chosen: tuple[str, dict[str, Any], float]
    #: the lane's info array (:meth:`_lane_run`)
    _info: NDArray[np.float64] = field(default_factory=lambda: np.zeros(7), repr=False)

    def solve(self) -> Run:
        """:meth:`Program.solve` for the program's current values on this route."""
        return self.program._native_run(self.route, self.problem_class, self.reliable,
                                        self.profile, {}, self.chosen)

    def certified(self) -> Run | None:
        """The first step of :meth:`solve` alone: the back-end's answer for the current
        values and forcedist's certificate of it, as the :class:`Run` that :meth:`solve`
        would return when the pair is certified optimal; ``None`` for anything else (an
        uncertified pair, a claim of infeasibility, an error, a program not compiled
        yet), which only :meth:`solve` decides (rescue, confirmation, the back-end's
        error)."""
        program = self.program
        entry = program._compiled
        if entry is None:
            return None
        found = self._lane_of(entry)
        if found is not None:
            return self._lane_run(entry, found)
        start = time.perf_counter()
        data = program.native_data()
        key, options, tol = self.chosen
        try:  # solve_data's certificate without its rescue (solve() rescues)
            outcome = solve_data(entry.session(key, data, options), data, tol, polish=False)
        except Exception:  # solve() reports it, with the route's name
            return None
        if outcome.status != "optimal":
            return None
        run = program._run_of(self.route, outcome, data)
        run.solve_time_s = time.perf_counter() - start
        return run

    def session_of(self, entry: Compiled) -> Any:
        """The route's session of ``entry`` configured for this route's settings, or
        ``None``: no session yet (before a first solve), or one for other settings."""
        key, options, _ = self.chosen
        session = entry.sessions.get(key)
        kept = entry.options.get(key)
        if session is None or (kept is not options and kept != options):
            return None
        return session

    def _lane_of(self, entry: Compiled) -> tuple[Any, Any] | None:
        """The route's session and its one-call solve (:meth:`Session.lane`), or ``None``:
        no session for this route's settings (:meth:`session_of`), or a back-end without
        a lane."""
        session = self.session_of(entry)
        if session is None:
            return None
        lane = session.lane(entry.native)
        return None if lane is None else (session, lane)

    def _lane_run(self, entry: Compiled, found: tuple[Any, Any]) -> Run | None:
        """:meth:`certified` through the session's lane: the same gather, back-end call
        and certificate in one kernel call, the same :class:`Run`."""
        session, lane = found
        native, program, info = entry.native, self.program, self._info
        start = time.perf_counter()
        try:
            code = lane(native.sources(program.values), info)
        except (TypeError, ValueError, BufferError, KeyError):  # a value it cannot read
            return None
        elapsed = time.perf_counter() - start
        if code != 0 or info[0] != 1.0:
            return None
        primal, dual, gap, pobj, dobj, _ = info[1:].tolist()
        tol = self.chosen[2]
        if not within(tol, primal, dual, gap):
            return None
        data = native.gathered()
        value = pobj + data.offset
        cert = Certificate("optimal", True, primal, dual, gap, value, dobj + data.offset, tol,
                           "duals")
        run = Run("optimal", self.route, 0.0, None, cert, True, backend_time_s=elapsed,
                  _program=program)
        run._x, run._y, run._data = session.x.copy(), session.y.copy(), data
        run._objective = value if native.minimize else -value
        run.solve_time_s = time.perf_counter() - start
        return run
