"""The base class of the optimisation formulations: declare once, cache, re-solve by parameters.

A subclass of :class:`ConvexFormulation` implements :meth:`~ConvexFormulation.declare`
(the objective and constraints over a shared :class:`~forcedist.formulations.convex.StanceProblem`)
and :meth:`~ConvexFormulation.evaluate` (the same objective recomputed from
forces, in newtons), and registers itself with ``@register``.  The base does
the rest: it builds the cvxpy problem once per structure and structural
options (cached), computes the stance's parameter values, solves the problem
as a :class:`~forcedist.formulations.program.Program` (on the native path by
default, or through any route asked for), certifies the answer, scales it
back and, where an LP's optimum is not unique, breaks ties among the optima
with a second, lexicographic solve.

Certification: a native route's answer is certified by its own primal-dual
pair (:mod:`forcedist.solvers.native.certify`).  Any other route's
``optimal`` is certified against the reliable native route's certified
optimum: its forces' own objective (:meth:`ConvexFormulation.evaluate`) must lie
within :data:`CROSS_CERTIFICATE_TOL` of it (relative, absolute below 1 % of the
load); otherwise it is ``inaccurate``.
``extras["certified_by"]`` says which.  With ``solver=None`` the route is
chosen by problem class and contact count
(:func:`forcedist.solvers.default_solver`), and an answer it cannot certify
is replaced by the reliable route's (``solver`` names it, ``extras["asked"]``
the first).

A built problem holds the last stance's parameter values, so a formulation
instance must not be used from two threads at once (use processes or one
instance per thread).
"""

from __future__ import annotations

import math
import time
from abc import abstractmethod
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from forcedist.errors import OptionError, SolverError, StanceError
from forcedist.formulations.base import BatchResult, Formulation, Result
from forcedist.formulations.batched import BatchAnswer, solve_program_batch
from forcedist.formulations.convex import Scaling, StanceProblem, Structure
from forcedist.formulations.express import TIE_BREAK_TOL, Express, bound_of
from forcedist.formulations.program import HotRoute, Program, Run
from forcedist.model.batch import LazyExtras
from forcedist.model.frames import to_foot_components
from forcedist.model.friction import FrictionModel
from forcedist.model.solution import Solution, Tolerances, verify
from forcedist.model.stance import Stance
from forcedist.model.stance_batch import StanceBatch
from forcedist.solvers import default_solver, reliable_solver

#: A non-native route's optimum is certified when its forces' objective lies within this
#: of the reliable native route's certified optimum: relative to max(|optimum|,
#: :data:`CROSS_FLOOR`), in solver units (forces over the load), so that two certified
#: routes agree to 2e-6 (relative) on any objective above 1 % of the load.
CROSS_CERTIFICATE_TOL = 1e-6
#: Below this optimum (solver units: 1 % of the load) the certificate is absolute.
CROSS_FLOOR = 1e-2
#: Built problems kept per formulation (least recently used dropped first).
CACHE_SIZE = 64
#: The short path (:meth:`ConvexFormulation.fast_solve`) stops on a structure once it
#: has given way more than this plus a third of the times it answered: each give-way
#: costs the general path's solve again (a main solve and a tie-break QP, about 100 us
#: on six contacts), each answer saves about 30 us.  On the study ``paper-native`` it
#: gave way 28 times in 4,767 (2026-12-19); ``interaction-lp``'s tie-break QP, which
#: DAQP does not always solve to the certificate, gives way on some stances every time.
SHORT_PATH_MISSES = 8

PROFILE_OPTION = {"profile": "solver settings profile: default (default) or high_accuracy"}
TIE_BREAK_OPTION = {
    "tie_break": "true (default): among the optima, return the minimum-norm force set "
                 "(a second, lexicographic QP solve); false: the first optimum found",
}
NORM_OPTION = {
    "norm": "inf (largest foot-frame component), 1 (foot-frame 1-norm) or 2 (Euclidean)",
}


def parse_norm(value: Any) -> str:
    """Normalise a ``norm`` option to ``"inf"``, ``"1"`` or ``"2"``."""
    text = str(value).lower()
    if isinstance(value, bool):
        raise OptionError(f"norm must be inf, 1 or 2, got {value!r}")
    if text in ("inf", "infinity") or (isinstance(value, float) and value == math.inf):
        return "inf"
    if text in ("1", "1.0", "2", "2.0"):
        return text[0]
    raise OptionError(f"norm must be inf, 1 or 2, got {value!r}")


def component_norm(zeta: cp.Expression, force: cp.Expression, norm: str) -> cp.Expression:
    """||ζ||_inf or ||ζ||_1 over foot-frame components, or the Euclidean ||F||."""
    if norm == "2":
        return cp.norm(force, 2)
    return cp.norm(zeta, "inf") if norm == "inf" else cp.norm(zeta, 1)


def norm_at_most(zeta: cp.Expression, force: cp.Expression, norm: str,
                 t: cp.Expression) -> list[cp.Constraint]:
    """A contact's force, measured as :func:`component_norm` measures it, at most t.

    With norm inf, ||ζ||_inf <= t is declared as the components' own bounds,
    -t <= ζ_j <= t: the same constraint without the epigraph variable of the norm that
    cvxpy would add beside t (LP (c) on six contacts: 66 rows and 19 columns against 72
    and 25; forcedist's simplex 38 % faster cold, 27 % warm, the same optima).
    """
    if norm == "inf":
        return [zeta <= t, -zeta <= t]
    return [component_norm(zeta, force, norm) <= t]


def numeric_norm(zeta: NDArray[np.float64], norm: str) -> NDArray[np.float64]:
    """Row norms of foot-frame components (n, 3), as :func:`component_norm` measures them."""
    order = {"inf": np.inf, "1": 1, "2": 2}[norm]
    return np.asarray(np.linalg.norm(zeta, ord=order, axis=1), dtype=float)


@dataclass
class Built:
    """A declared cvxpy problem and what the base needs to run it.

    Attributes
    ----------
    sp
        The shared variables and parameters.
    problem, objective, minimise
        The main problem, its objective expression and sense.
    extra
        The formulation's own parameters and state, by name.
    programs
        The structure's :class:`Program` objects, by name (``"main"``,
        ``"tie_break"``...); made on first use by :meth:`program`.
    """

    sp: StanceProblem
    problem: cp.Problem
    objective: cp.Expression
    minimise: bool
    build_time_s: float
    extra: dict[str, Any] = field(default_factory=dict)
    programs: dict[str, Program] = field(default_factory=dict)

    def program(self, name: str = "main", problem: cp.Problem | None = None) -> Program:
        """The program ``name`` (``problem`` declares it the first time; ``main`` is ours)."""
        found = self.programs.get(name)
        if found is None:
            if problem is None:
                if name != "main":
                    raise KeyError(name)
                problem = self.problem
            found = self.programs[name] = Program(problem, self.sp.values)
        return found


@dataclass(frozen=True)
class Ask:
    """Which route a solve was asked to use: a name, or ``None`` for the default."""

    solver: str | None
    contacts: int

    def route(self, problem_class: str) -> str:
        """The route to try first for ``problem_class``."""
        return self.solver or default_solver(problem_class, self.contacts)


class BatchRecords:
    """The extras of a batch's certified rows, row k's made by ``records(k)`` as the
    one-by-one path makes them: where its dual came from, its scale, the cache flag,
    the tie-break's record and the formulation's own (``extra(k)``)."""

    def __init__(self, route: str, tie_route: str | None, by: NDArray[Any],
                 F: NDArray[np.float64], L: NDArray[np.float64], origin: NDArray[np.float64],
                 extra: Callable[[int], dict[str, Any]] | None = None) -> None:
        self.route, self.tie_route, self.by = route, tie_route, by
        self.F, self.L, self.origin, self.extra = F, L, origin, extra

    def __call__(self, k: int) -> dict[str, Any]:
        extras: dict[str, Any] = {
            "certified_by": f"{self.route} ({self.by[k]}, certified with its batch)",
            "scale": {"force_N": float(self.F[k]), "length_m": float(self.L[k]),
                      "origin_m": self.origin[k].tolist()},
            "cached": True}
        if self.tie_route is not None:
            extras["tie_break"] = {"status": "optimal", "solver": self.tie_route,
                                   "solve_time_s": 0.0}
        if self.extra is not None:
            extras.update(self.extra(k))
        return extras


class ConvexFormulation(Formulation):
    """A formulation declared as a parametrised cvxpy problem (see the module docstring).

    Class attributes (beyond :class:`Formulation`'s)
    ------------------------------------------------
    structural_options
        Options that change the problem's shape (part of the cache key).
    objective_unit
        ``"N"``, ``"N^2"`` or ``"1"``: the unit of :meth:`evaluate` and of
        ``Result.objective``.
    single_solve
        True when a stance takes one solve (without tie-break or margin options);
        False for iterative schemes such as a bisection.
    """

    problem_class: ClassVar[str] = "LP"
    structural_options: ClassVar[tuple[str, ...]] = ()
    objective_unit: ClassVar[str] = "N"
    single_solve: ClassVar[bool] = True
    defaults: ClassVar[dict[str, Any]] = {"profile": "default", "tie_break": True}
    #: The express lane of the short path (:class:`Express`: the base's; a formulation with
    #: a short path of its own names its own, or gets none: :meth:`Express.takes`).
    express_lane: ClassVar[type[Express]] = Express

    def __init__(self) -> None:
        self._cache: OrderedDict[tuple[object, ...], Built] = OrderedDict()
        #: (friction, options) -> (resolved options, problem class): a solve's options
        #: are checked once, not at every stance
        self._resolved: dict[tuple[object, ...], tuple[dict[str, Any], str]] = {}
        #: :func:`hot_key` -> what :meth:`solve_with` resolved and built for it (:class:`Hot`)
        self._hot: OrderedDict[tuple[object, ...], Hot] = OrderedDict()

    def resolved(self, friction: FrictionModel, options: dict[str, Any]
                 ) -> tuple[dict[str, Any], str]:
        """:meth:`resolve` and :meth:`problem_class_for`, memoised for hashable options."""
        try:
            items = sorted(options.items())
            key: tuple[object, ...] = (friction.name, *items, *(type(v) for _, v in items))
            hash(key)
        except TypeError:
            opts = self.resolve(friction, options)
            return opts, self.problem_class_for(friction, **opts)
        found = self._resolved.get(key)
        if found is None:
            opts = self.resolve(friction, options)
            found = self._resolved[key] = (opts, self.problem_class_for(friction, **opts))
        return found

    # ----- what a subclass implements ---------------------------------------
    @abstractmethod
    def declare(self, sp: StanceProblem, opts: dict[str, Any]) -> Built:
        """Declare the problem on ``sp``: objective, sense, constraints (solver units)."""

    @abstractmethod
    def evaluate(self, stance: Stance, friction: FrictionModel, forces: NDArray[np.float64],
                 **options: Any) -> float:
        """The objective recomputed from world-frame forces (n, 3), in :attr:`objective_unit`."""

    def set_parameters(self, built: Built, stance: Stance, scale: Scaling,
                       opts: dict[str, Any]) -> None:
        """Set formulation-specific parameters (``built.sp.assign``; the shared ones are set)."""

    def objective_scale(self, scale: Scaling) -> float:
        """Factor from the solver-unit objective to :attr:`objective_unit`."""
        unit = self.objective_unit
        if unit == "N":
            return scale.force
        if unit == "N^2":
            return scale.force**2
        if unit == "1":
            return 1.0
        raise KeyError(unit)

    # ----- options and classes ------------------------------------------------
    def check_values(self, friction: FrictionModel, options: dict[str, Any]) -> None:
        """The values :meth:`resolve` checks (``tie_break``, ``norm``, ``profile``...)."""
        self.resolve(friction, options)

    def resolve(self, friction: FrictionModel, options: dict[str, Any]) -> dict[str, Any]:
        """Options with defaults filled in and values checked."""
        self.check_options(options)
        opts = {k: v for k, v in self.defaults.items() if k in self.options}
        opts.update(options)
        if opts.get("profile", "default") not in ("default", "high_accuracy"):
            raise OptionError(f"profile must be default or high_accuracy, got {opts['profile']!r}")
        if "tie_break" in opts and not isinstance(opts["tie_break"], bool):
            raise OptionError(f"tie_break must be true or false, got {opts['tie_break']!r}")
        return opts

    def problem_class_for(self, friction: FrictionModel, **options: Any) -> str:
        """LP (QP for a quadratic objective) under polyhedral friction, SOCP under the cone."""
        return self.problem_class if friction.linear else "SOCP"

    # ----- building and the cache -------------------------------------------
    def built_for(self, stance: Stance, friction: FrictionModel, opts: dict[str, Any],
                  cache: bool = True) -> tuple[Built, bool]:
        """The cached problem for this stance's structure (built now when missing)."""
        structure = Structure.of(stance, friction)
        key = (*structure.key, *((k, str(opts.get(k))) for k in self.structural_options))
        if cache and key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key], True
        start = time.perf_counter()
        built = self.declare(StanceProblem(structure), opts)
        built.build_time_s = time.perf_counter() - start
        if cache:
            self._cache[key] = built
            while len(self._cache) > CACHE_SIZE:
                self._cache.popitem(last=False)
        return built, False

    def clear_cache(self) -> None:
        """Forget every built problem (and with them their compiled forms and sessions)."""
        self._cache.clear()
        self._hot.clear()

    def cold_start(self) -> None:
        """Forget every kept problem's warm-start state, keep the problems and their
        compiled forms: the answers that follow do not depend on the solves before
        (a study cell's rows are the same in any process), and no problem is built or
        compiled again (about 0.1 s each)."""
        for built in {id(b): b for b in [*self._cache.values(),
                                          *(h.built for h in self._hot.values())]}.values():
            for program in built.programs.values():
                program.cold()

    # ----- solving --------------------------------------------------------------
    def solve(self, stance: Stance, friction: FrictionModel, solver: str | None,
              **options: Any) -> Result:
        return self.solve_with(stance, friction, solver, options)

    def solve_fresh(self, stance: Stance, friction: FrictionModel, solver: str | None,
                    **options: Any) -> Result:
        """Build and solve a new, uncached problem, compiled with parameters as constants.

        The benchmark's baseline: what a fresh cvxpy problem per stance costs (a
        cvxpy route).
        """
        return self.solve_with(stance, friction, solver, options, cache=False,
                               settings={"ignore_dpp": True})

    def solve_with(self, stance: Stance, friction: FrictionModel, solver: str | None,
                   options: dict[str, Any], cache: bool = True,
                   settings: dict[str, Any] | None = None) -> Result:
        """Solve ``stance``: set the parameters of the (cached) problem and run it.

        A stance of a structure solved before with the same options and route skips
        the options' resolution and the cache's lookup (:class:`Hot`); the rest is
        the same path.
        """
        key = hot_key(stance, friction, solver, options) if cache and not settings else None
        hot = self._hot.get(key) if key is not None else None
        if hot is not None:
            built, ask, problem_class, opts = hot.built, hot.ask, hot.problem_class, hot.opts
            cached = True
        else:
            opts, problem_class = self.resolved(friction, options)
            built, cached = self.built_for(stance, friction, opts, cache)
            ask = Ask(solver, stance.n)
        scale = Scaling.of(stance)
        built.sp.set_stance(stance, scale)
        self.set_parameters(built, stance, scale, opts)
        result = self.run(built, stance, scale, ask, problem_class, opts, settings or {})
        result.build_time_s = 0.0 if cached else built.build_time_s
        result.extras.setdefault("scale", scale.to_dict())
        result.extras["cached"] = cached
        if key is not None and hot is None:
            self._hot[key] = self.make_hot(built, ask, problem_class, opts)
            while len(self._hot) > CACHE_SIZE:
                self._hot.popitem(last=False)
        return result

    def make_hot(self, built: Built, ask: Ask, problem_class: str, opts: dict[str, Any]
                 ) -> Hot:
        """The :class:`Hot` memo of a structure, with its short path's routes where the
        formulation takes one (its answer is one solve, plus the tie-break, through the
        base's :meth:`run`)."""
        hot = Hot(built, ask, problem_class, opts)
        if not self.takes_short_path():
            return hot
        profile = opts.get("profile", "default")
        hot.main = built.program().hot(ask.route(problem_class), problem_class, profile)
        if opts.get("tie_break"):
            second = "QP" if problem_class in ("LP", "QP") else "SOCP"
            hot.tie = self.tie_program(built).hot(Ask(None, ask.contacts).route(second),
                                                  second, profile)
            if hot.tie is None:
                hot.main = None
        return hot

    def takes_short_path(self) -> bool:
        """True when :meth:`fast_solve` can answer this formulation: its answer is the
        base's one solve plus the tie-break (a formulation with its own :meth:`run`
        overrides this and :meth:`short_path`)."""
        return type(self).run is ConvexFormulation.run and self.single_solve

    def fast_solve(self, stance: Stance, friction: FrictionModel, solver: str | None,
                   options: dict[str, Any], tolerances: Tolerances) -> Solution | None:
        """:func:`forcedist.solve`'s answer by the short path (:meth:`short_path`), or
        ``None``: on a structure solved before (its :class:`Hot` memo), on a native
        route, while the short path answers often enough there to pay
        (:data:`SHORT_PATH_MISSES`; its answer, when it gives one, is the general
        path's, so whether it runs changes no answer)."""
        try:  # (hot_key's key, hashed once by the lookup)
            hot = self._hot.get(_hot_key(friction.name, solver, stance.structure_key, options))
        except TypeError:  # unhashable options: no memo
            return None
        if hot is None or hot.main is None or hot.misses > SHORT_PATH_MISSES + hot.hits // 3:
            return None
        express = hot.express
        if express is not None:
            if express.current:  # the common case first: the lane answers
                found = express(stance, tolerances)
                if found is not None:
                    hot.hits += 1
                    return found
                return self._short_path_after(hot, stance, friction, tolerances)
            express = hot.express = None
        if express is None and hot.hits:
            lane = self.express_lane
            if hot.express_possible is None:
                hot.express_possible = lane.possible(self, hot, friction)
            if hot.express_possible:
                express = hot.express = lane.make(self, hot, friction)
        found = express(stance, tolerances) if express is not None else None
        if found is not None:
            hot.hits += 1
            return found
        return self._short_path_after(hot, stance, friction, tolerances)

    def _short_path_after(self, hot: Hot, stance: Stance, friction: FrictionModel,
                          tolerances: Tolerances) -> Solution | None:
        """:meth:`fast_solve`'s short path where the express lane gave no answer (or there is
        none), and the count of hits and misses."""
        found = self.short_path(hot, stance, friction, tolerances)
        if found is None:
            hot.misses += 1
        else:
            hot.hits += 1
        return found

    def short_path(self, hot: Hot, stance: Stance, friction: FrictionModel,
                   tolerances: Tolerances) -> Solution | None:
        """The answer of a formulation whose answer is the base's one solve plus the
        tie-break, or ``None``.

        The stance's parameters, the back-end's answer and forcedist's certificate of
        it (:meth:`HotRoute.certified`), the tie-break's the same way, the forces and
        forcedist's verification of them (:func:`forcedist.model.solution.verify`).
        When all of it holds (both answers certified optimal, the forces verified), the
        answer is the one the general path gives, which the tests hold it to, field by
        field: the same operations on the same arrays, without the records the general
        path keeps for its other outcomes.  Anything else is ``None``, and the general
        path solves the stance and decides (a rescue, a confirmation, another route).
        """
        begun = self.fast_start(hot, stance)
        if begun is None:
            return None
        scale, run = begun
        assert run.objective is not None
        objective = run.objective * self.objective_scale(scale)
        return self.fast_finish(hot, stance, friction, scale, run, self.certificate_extras(run),
                                objective, tolerances)

    def fast_start(self, hot: Hot, stance: Stance) -> tuple[Scaling, Run] | None:
        """:meth:`short_path`'s first steps: the stance's parameters, the main program's
        certified answer (``None`` without one)."""
        assert hot.main is not None
        built, opts = hot.built, hot.opts
        scale = Scaling.of(stance)
        built.sp.set_stance(stance, scale)
        self.set_parameters(built, stance, scale, opts)
        run = hot.main.certified()
        return None if run is None else (scale, run)

    @staticmethod
    def certificate_extras(run: Run) -> dict[str, Any]:
        """The records of a native answer's certificate (``extras``): the checks, and for
        an ``optimal`` answer what certified it."""
        cert = run.certificate
        extras: dict[str, Any] = {"kkt": cert.to_dict()}
        if run.status == "optimal":
            extras["certified_by"] = f"{run.solver} ({cert.by})"
        return extras

    def fast_finish(self, hot: Hot, stance: Stance, friction: FrictionModel, scale: Scaling,
                    run: Run, extras: dict[str, Any], objective: float,
                    tolerances: Tolerances) -> Solution | None:
        """:meth:`short_path`'s last steps for an ``optimal`` answer: the tie-break where
        the options ask for it (its certified answer, or ``None``), the forces, their
        verification and the :class:`Solution` (``None`` unless verified)."""
        built = hot.built
        x, program = run._x, hot.main.program if hot.main is not None else None
        assert x is not None and program is not None and run.objective is not None
        tie = hot.tie
        if tie is not None:
            built.sp.assign(built.extra["objective_bound"],
                            np.array(tie_bound(built, run.objective)))
            second = tie.certified()
            if second is None:
                return None
            x, program = second._x, tie.program
            assert x is not None
            extras["tie_break"] = {"status": "optimal", "solver": tie.route,
                                   "solve_time_s": second.solve_time_s}
        forces = program.scaled_value(built.sp.q, x, scale.force).reshape(stance.n, 3)
        if not math.isfinite(objective):
            return None
        verified, violations, metrics = verify(stance, forces, friction, tolerances)
        if not verified:
            return None
        extras["scale"] = scale.to_dict()
        extras["cached"] = True
        return Solution(self.name, friction.name, run.solver, "optimal", forces, objective,
                        metrics, True, violations, run.solve_time_s, 0.0, extras, None)

    def solve_batch(self, batch: StanceBatch, friction: FrictionModel, solver: str | None,
                    **options: Any) -> BatchResult | None:
        """Many stances of one shape: the shared parameters for the whole batch at once.

        The stances' parameter values are computed together
        (:meth:`StanceProblem.batch_values`); then each stance runs as one
        :meth:`solve` would (its formulation's own parameters, route, certificate,
        verdict and tie-break), on a view of the batch's arrays
        (:meth:`StanceBatch.view`), without building a :class:`Stance`.
        """
        opts = self.resolve(friction, options)
        problem_class = self.problem_class_for(friction, **opts)
        first = batch.view(0)
        built, cached = self.built_for(first, friction, opts)
        sp = built.sp
        values = sp.batch_values(batch)
        count = len(batch)
        out = BatchResult.empty(count, batch.n)
        F, L, origin = batch.load_scale.tolist(), batch.size.tolist(), batch.centroid
        done = np.zeros(count, dtype=bool)
        if self.batchable(friction, count):
            done = self.solve_batched(built, batch, values, out, opts, problem_class, solver)
        for i in range(count):
            if done[i]:
                continue
            stance = first if i == 0 else batch.view(i)
            scale = Scaling(F[i], L[i], origin[i])
            for pid, array in values.items():
                sp.values[pid] = array[i]
            sp.R_T = stance.axes
            try:
                self.set_parameters(built, stance, scale, opts)
                result = self.run(built, stance, scale, Ask(solver, batch.n), problem_class,
                                  opts, {})
            except SolverError as exn:
                result = Result("error", solver=getattr(exn, "solver", solver),
                                message=str(exn))
            except StanceError as exn:
                result = Result("error", message=str(exn))
            out.status[i] = result.status
            if result.forces is not None and result.status in ("optimal", "inaccurate"):
                out.forces[i] = result.forces
            out.objective[i] = np.nan if result.objective is None else result.objective
            out.solver[i] = result.solver or ""
            out.solve_time_s[i] = result.solve_time_s
            result.extras.setdefault("scale", scale.to_dict())
            result.extras["cached"] = cached or i > 0
            out.extras[i], out.messages[i] = result.extras, result.message
        out.build_time_s[0] = 0.0 if cached else built.build_time_s
        return out

    def batchable(self, friction: FrictionModel, count: int) -> bool:
        """True when a batch can go through :meth:`solve_batched`: the base's one solve
        (and tie-break) per stance, no parameters of the formulation's own."""
        own = type(self)
        return (count >= 2 and own.run is ConvexFormulation.run
                and own.set_parameters is ConvexFormulation.set_parameters)

    def solve_batched(self, built: Built, batch: StanceBatch,
                      values: dict[int, NDArray[np.float64]], out: BatchResult,
                      opts: dict[str, Any], problem_class: str, solver: str | None
                      ) -> NDArray[np.bool_]:
        """The batch on the route's kept session (:mod:`forcedist.formulations.batched`).

        Fills ``out`` for the stances it certifies (and, with the tie-break, whose
        tie-break it certifies too) and returns which; the others are left to the
        one-by-one loop of :meth:`solve_batch`.
        """
        start = time.perf_counter()
        solved = self.batch_main(built, batch, values, opts, problem_class, solver)
        if solved is None:
            return np.zeros(len(batch), dtype=bool)
        return self.batch_decide(built, batch, values, out, opts, problem_class, *solved,
                                 start)

    def batch_decide(self, built: Built, batch: StanceBatch,
                     values: dict[int, NDArray[np.float64]], out: BatchResult,
                     opts: dict[str, Any], problem_class: str, first: BatchAnswer, route: str,
                     start: float) -> NDArray[np.bool_]:
        """What :meth:`solve_batched` makes of the batch's answers ``first`` (on ``route``,
        solving since ``start``): the certified ones, their tie-breaks, written into ``out``.
        A formulation with a verdict of its own decides here instead
        (:meth:`forcedist.formulations.feasibility.Feasibility.batch_decide`)."""
        count = len(batch)
        x, done = first.x, first.done.copy()
        tie_route = None
        if opts.get("tie_break") and done.any():
            x, tie_route = self.batch_tie_break(built, batch, values, first, done,
                                                problem_class, opts)
        forces = self.batch_forces(built, batch, x)
        F = batch.load_scale
        unit = {"N": F, "N^2": F * F, "1": np.ones(count)}[self.objective_unit]
        objective = first.objective * unit
        elapsed = (time.perf_counter() - start) / max(int(done.sum()), 1)
        rows_done = np.flatnonzero(done)
        out.status[rows_done] = "optimal"
        out.forces[rows_done] = forces[rows_done]
        out.objective[rows_done] = objective[rows_done]
        self.batch_records(batch, out, rows_done, route, tie_route, elapsed,
                           first.by[rows_done])
        return done

    def batch_main(self, built: Built, batch: StanceBatch,
                   values: dict[int, NDArray[np.float64]], opts: dict[str, Any],
                   problem_class: str, solver: str | None) -> tuple[BatchAnswer, str] | None:
        """The main problem of every stance of the batch on the route's kept session, and
        the route (``None`` when the batch cannot go that way)."""
        route = Ask(solver, batch.n).route(problem_class)
        program = built.program()
        for pid, array in values.items():  # the first stance's values (a first compile)
            built.sp.values[pid] = array[0]
        first = solve_program_batch(program, values, route, problem_class,
                                    opts.get("profile", "default"), len(batch))
        return None if first is None else (first, route)

    def batch_tie_break(self, built: Built, batch: StanceBatch,
                        values: dict[int, NDArray[np.float64]], first: BatchAnswer,
                        done: NDArray[np.bool_], problem_class: str, opts: dict[str, Any]
                        ) -> tuple[NDArray[np.float64], str]:
        """The tie-break of the ``done`` stances in one batch: the canonical answers with
        their forces replaced, and the tie-break's route.  ``done`` loses (in place)
        the stances whose tie-break is not certified."""
        sp = built.sp
        entry = built.program().compiled
        assert entry is not None
        select = entry.native.variables[sp.q.id]
        tie = self.tie_program(built)
        bound = built.extra["objective_bound"]
        rows = np.flatnonzero(done)
        slack = TIE_BREAK_TOL * (1.0 + np.abs(first.objective[rows]))
        bounds = first.objective[rows] + (slack if built.minimise else -slack)
        tie_values = {pid: array[rows] for pid, array in values.items()}
        tie_values[bound.id] = bounds
        sp.values[bound.id] = np.array(bounds[0])
        tie_class = "QP" if problem_class in ("LP", "QP") else "SOCP"
        tie_route = Ask(None, batch.n).route(tie_class)
        second = solve_program_batch(tie, tie_values, tie_route, tie_class,
                                     opts.get("profile", "default"), len(rows))
        x = first.x
        if second is None:
            done[:] = False
            return x, tie_route
        tie_entry = tie.compiled
        assert tie_entry is not None
        tie_select = tie_entry.native.variables[sp.q.id]
        q_tie = tie_select.sign * second.x[:, tie_select.index]
        done[rows[~second.done]] = False
        x = x.copy()
        x[rows[second.done][:, None], select.index] = select.sign * q_tie[second.done]
        return x, tie_route

    def batch_forces(self, built: Built, batch: StanceBatch, x: NDArray[np.float64]
                     ) -> NDArray[np.float64]:
        """The forces (N, n, 3) in newtons of the batch's canonical answers x (N, width)."""
        entry = built.program().compiled
        assert entry is not None
        select = entry.native.variables[built.sp.q.id]
        q = select.sign * x[:, select.index]
        return q.reshape(len(batch), batch.n, 3) * batch.load_scale[:, None, None]

    @staticmethod
    def batch_records(batch: StanceBatch, out: BatchResult, rows: NDArray[np.int64],
                      route: str, tie_route: str | None, elapsed: float, by: NDArray[Any],
                      extra: Callable[[int], dict[str, Any]] | None = None) -> None:
        """The route, time and extras of the batch's stances ``rows``: ``by`` where each
        row's certified dual came from (:attr:`BatchAnswer.by`, indexed by ``rows``),
        ``extra(k)`` the k-th row's own records, merged in (the extras made when read:
        :class:`BatchRecords`)."""
        out.solver[rows] = route
        out.solve_time_s[rows] = elapsed
        records = BatchRecords(route, tie_route, by, batch.load_scale[rows],
                               batch.size[rows], batch.centroid[rows], extra)
        target = out.extras
        if isinstance(target, LazyExtras):
            target.put(rows, records)
            return
        for k, i in enumerate(rows.tolist()):
            target[i] = records(k)

    def _solve(self, program: Program, ask: Ask, problem_class: str, opts: dict[str, Any],
               settings: dict[str, Any]) -> Run:
        """Solve a program through the asked route; an uncertified default gives way.

        With ``ask.solver`` ``None`` the default route of the class and size runs
        first; when its answer is not a definite, certified one (``inaccurate`` or
        ``error``) the reliable route answers instead, named in ``solver`` with the
        first in ``asked``.
        """
        profile = opts.get("profile", "default")
        route = ask.route(problem_class)
        try:
            hot = None if settings else program.hot(route, problem_class, profile)
            run = (hot.solve() if hot is not None
                   else program.solve(route, problem_class, profile, settings))
        except SolverError:
            if ask.solver is not None:
                raise
            run = Run("error", route, 0.0, "the default route failed")
        if ask.solver is not None or run.status not in ("inaccurate", "error"):
            return run
        reliable = reliable_solver(problem_class)
        if route != reliable:
            second = program.solve(reliable, problem_class, profile, settings)
            second.asked = route
            second.solve_time_s += run.solve_time_s
            return second
        return run

    def run(self, built: Built, stance: Stance, scale: Scaling, ask: Ask,
            problem_class: str, opts: dict[str, Any], settings: dict[str, Any]) -> Result:
        """One solve, certified, plus the tie-break where the optimum may not be unique."""
        run = self._solve(built.program(), ask, problem_class, opts, settings)
        result = self.result_from(built, scale, run)
        optimum = run.objective
        if result.status == "optimal" and not run.native:
            optimum = self.certify(built, stance, scale, run, result, problem_class, opts,
                                   settings)
        if result.status == "optimal" and opts.get("tie_break") and optimum is not None:
            self.break_tie(built, scale, result, optimum, ask, problem_class, opts, settings)
        return result

    def result_from(self, built: Built, scale: Scaling, run: Run) -> Result:
        """A :class:`Result` from a solve: forces and objective back in SI units."""
        result = Result(run.status, solver=run.solver, solve_time_s=run.solve_time_s,
                        message=run.message)
        if run.asked:
            result.extras["asked"] = run.asked
        if run.certificate is not None and run.status in ("optimal", "inaccurate"):
            result.extras.update(self.certificate_extras(run))
        if run.has_answer:
            result.forces = built.sp.forces_of(run, scale)
            value = run.objective
            if result.forces is None or value is None:
                result.status = "error"
                result.message = run.message or "the solver returned no solution"
                result.forces = None
            else:
                result.objective = float(value) * self.objective_scale(scale)
        return result

    def certify(self, built: Built, stance: Stance, scale: Scaling, run: Run, result: Result,
                problem_class: str, opts: dict[str, Any], settings: dict[str, Any]
                ) -> float | None:
        """Certify a non-native route's optimum by the reliable native route's.

        The forces' own objective (:meth:`evaluate`, in solver units) must lie within
        :data:`CROSS_CERTIFICATE_TOL` of the certified optimum; otherwise the answer
        is ``inaccurate``, with both values in ``extras["kkt"]``.  A certified
        answer's ``objective`` becomes its forces' own (the route's reported value
        may be off by its own tolerance).  Returns the certified optimum (solver
        units), or ``None``.
        """
        reliable = reliable_solver(problem_class)
        start = time.perf_counter()
        try:
            reference = built.program().solve(reliable, problem_class,
                                              opts.get("profile", "default"), settings)
        except SolverError as exn:
            reference = Run("error", reliable, 0.0, str(exn))
        elapsed = time.perf_counter() - start
        assert result.forces is not None
        achieved = self.evaluate(stance, built.sp.structure.friction, result.forces,
                                 **opts) / self.objective_scale(scale)
        optimum = reference.objective if reference.status == "optimal" else None
        record: dict[str, Any] = {"kind": "cross", "by": reliable,
                                  "reference_status": reference.status,
                                  "optimum": optimum, "achieved": achieved,
                                  "tol": CROSS_CERTIFICATE_TOL, "solve_time_s": elapsed}
        result.extras["kkt"] = record
        if optimum is None:
            result.status = "inaccurate"
            result.message = (f"not certified: the reliable route {reliable} gave "
                              f"{reference.status}")
            record["certified"] = False
            return None
        gap = abs(achieved - optimum) / max(abs(optimum), CROSS_FLOOR)
        record["gap"] = gap
        record["certified"] = gap <= CROSS_CERTIFICATE_TOL
        if gap > CROSS_CERTIFICATE_TOL:
            result.status = "inaccurate"
            result.message = (f"not certified: its forces' objective {achieved:.9g} is "
                              f"{gap:.2g} (relative) from the certified optimum "
                              f"{optimum:.9g} of {reliable}")
            return None
        result.extras["certified_by"] = f"{reliable} (dual bound)"
        # the objective is the returned forces' own, not the route's claim of it
        result.objective = achieved * self.objective_scale(scale)
        return optimum

    def break_tie(self, built: Built, scale: Scaling, result: Result, optimum: float,
                  ask: Ask, problem_class: str, opts: dict[str, Any],
                  settings: dict[str, Any]) -> Run:
        """Among the optima, the minimum-norm force set: a second, lexicographic solve.

        The first objective is kept within ``TIE_BREAK_TOL * (1 + |opt|)`` of its
        certified optimum (solver units); the second problem runs on the default
        route of its class (a QP under polyhedral friction, an SOCP under the cone),
        whatever route the first solve took, so the forces do not depend on it.
        ``extras["tie_break"]`` says what happened; its time is kept apart from the
        method's ``solve_time_s``.
        """
        program = self.tie_program(built)
        built.sp.assign(built.extra["objective_bound"], np.array(tie_bound(built, optimum)))
        second_class = "QP" if problem_class in ("LP", "QP") else "SOCP"
        run = self._solve(program, Ask(None, ask.contacts), second_class, opts, settings)
        info: dict[str, Any] = {"status": run.status, "solver": run.solver,
                                "solve_time_s": run.solve_time_s}
        if run.status == "optimal":
            forces = built.sp.forces_of(run, scale)
            if forces is not None:
                result.forces = forces
                # within TIE_BREAK_TOL of the certified optimum, which it reports
                result.objective = optimum * self.objective_scale(scale)
                result.extras["tie_break"] = info
                return run
        info["note"] = "kept the first solve's forces"
        if run.message:
            info["message"] = run.message
        result.extras["tie_break"] = info
        return run

    def tie_program(self, built: Built) -> Program:
        """The tie-break's program: min ||q||^2 over the optima (bound by a parameter).

        Its constraints are the problem's and the objective within the bound; or, where
        the declaration gives them (``built.extra["tie_constraints"]``, a function of the
        bound), constraints without the objective's epigraph variable: a min-max
        formulation's, each contact's force at most the bound (the problem's bounds only
        loosen as t grows, so the forces they allow with t <= bound are these).  The QP is
        then strictly convex in every variable under norm inf (DAQP takes no proximal
        iterations: LP (c)'s tie-break 35 -> 21 us in a loop of 60 six-contact stances).
        """
        program = built.programs.get("tie_break")
        if program is None:
            bound = cp.Parameter(name="objective_bound")
            without_t = built.extra.get("tie_constraints")
            if without_t is not None:
                cons = without_t(bound)
            else:
                keep = built.objective <= bound if built.minimise else built.objective >= bound
                cons = [*built.problem.constraints, keep]
            tie = cp.Problem(cp.Minimize(cp.sum_squares(built.sp.q)), cons)
            built.extra["objective_bound"] = bound
            program = built.program("tie_break", tie)
        return program


@dataclass(eq=False)
class Hot:
    """What :meth:`ConvexFormulation.solve_with` resolved and built for a :func:`hot_key`:
    the built problem, the route asked, the problem class and the resolved options; and,
    for :meth:`ConvexFormulation.fast_solve`, the main program's and the tie-break's
    routes (``main`` ``None`` where the formulation or its route takes no short path)."""

    built: Built
    ask: Ask
    problem_class: str
    opts: dict[str, Any]
    main: HotRoute | None = None
    tie: HotRoute | None = None
    #: the short path's answers and its give-ways on this memo
    hits: int = 0
    misses: int = 0
    #: the short path with its lookups done (:class:`Express`, made after a first hit
    #: where it is possible: ``None`` until that is known)
    express: Express | None = None
    express_possible: bool | None = None


def _hot_key(friction: str, solver: str | None, structure: object,
             options: dict[str, Any]) -> tuple[object, ...]:
    """:func:`hot_key`'s tuple (not hashed), as :meth:`ConvexFormulation.fast_solve` looks it
    up too (built without the unpacking when there are no options)."""
    if not options:
        return (friction, solver, structure)
    return (friction, solver, structure, *options.items(), *map(type, options.values()))


def hot_key(stance: Stance, friction: FrictionModel, solver: str | None,
            options: dict[str, Any]) -> tuple[object, ...] | None:
    """What a :class:`Hot` path is kept for: the structure (:class:`Structure`'s key),
    the route asked and the options as given, with their values' types (1, 1.0 and True
    are one key in a dict, not one option: ``tie_break=1`` is refused where True is
    taken); ``None`` for unhashable options."""
    key = _hot_key(friction.name, solver, stance.structure_key, options)
    try:
        hash(key)
    except TypeError:
        return None
    return key


def tie_bound(built: Built, optimum: float) -> float:
    """The tie-break's bound on the first objective: within TIE_BREAK_TOL of its optimum."""
    return bound_of(optimum, built.minimise)


class NormedFormulation(ConvexFormulation):
    """A formulation with a ``norm`` option on foot-frame force components.

    ``norm`` is ``inf`` (largest component), ``1`` or ``2`` (Euclidean); when it is
    not given, :attr:`linear_norm` applies under every friction model, so that a
    comparison of friction models compares one objective.  The problem is an LP
    unless the norm or the friction model is Euclidean, then an SOCP.
    """

    structural_options = ("norm",)
    options = {**NORM_OPTION, **TIE_BREAK_OPTION, **PROFILE_OPTION}
    #: The default norm (under every friction model).
    linear_norm: ClassVar[str] = "inf"

    def default_norm(self, friction: FrictionModel, options: dict[str, Any]) -> str:
        """The ``norm`` option, or the method's default (the same under every friction model)."""
        if options.get("norm") is not None:
            return parse_norm(options["norm"])
        return self.linear_norm

    def resolve(self, friction: FrictionModel, options: dict[str, Any]) -> dict[str, Any]:
        opts = super().resolve(friction, options)
        opts["norm"] = self.default_norm(friction, opts)
        return opts

    def problem_class_for(self, friction: FrictionModel, **options: Any) -> str:
        norm = self.default_norm(friction, options)
        return "LP" if friction.linear and norm != "2" else "SOCP"

    def force_norms(self, stance: Stance, friction: FrictionModel,
                    forces: NDArray[np.float64], **options: Any) -> NDArray[np.float64]:
        """The chosen norm of each force's foot-frame components (N), shape (n,)."""
        zeta = to_foot_components(forces, np.transpose(stance.axes, (0, 2, 1)))
        return numeric_norm(zeta, self.default_norm(friction, options))
