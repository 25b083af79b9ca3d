"""Solver routes as data: what each accepts, whether it is installed, how to run it.

A :class:`Route` names one way to reach a back-end (``clarabel`` through
cvxpy, ``qpsolvers:daqp``, ``scipy:highs`` ...).  Its capabilities are data
(:attr:`Route.classes`, :attr:`Route.reliable`); the code that runs a problem
is a :data:`Backend` callable, so a test can register a fake back-end that
lies in a known way (:func:`register_route`) and check that the solver layer
catches it.
"""

from __future__ import annotations

import functools
import importlib.metadata
import importlib.util
import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import cvxpy as cp

from forcedist.errors import InputError, UnknownSolverError

PROBLEM_CLASSES = ("LP", "QP", "SOCP")
LP_QP_SOCP = frozenset(PROBLEM_CLASSES)
LP_QP = frozenset({"LP", "QP"})
LP_SOCP = frozenset({"LP", "SOCP"})
LP_ONLY = frozenset({"LP"})
QP_ONLY = frozenset({"QP"})
NONE: frozenset[str] = frozenset()


@dataclass
class RawOutcome:
    """What a back-end reports, before the solver layer checks it.

    Attributes
    ----------
    status
        Normalised status claimed by the back-end (``optimal``,
        ``infeasible``, ``unbounded``, ``inaccurate`` or ``error``).
    raw_status
        The back-end's own status word.
    gap
        Absolute duality gap the back-end reports or that can be computed
        from its primal-dual pair, ``None`` where unavailable.
    message
        Anything the back-end said worth keeping.
    """

    status: str
    raw_status: str
    gap: float | None = None
    message: str | None = None
    #: Native routes: forcedist's certificate of the answer (or of the ray).
    certificate: Any = None
    #: Native routes: an ``infeasible``/``unbounded`` proved by a certified ray.
    proved: bool = False
    #: Native routes: time of the back-end's own calls, and its iteration count.
    backend_time_s: float | None = None
    iterations: int | None = None


#: Runs ``problem`` with back-end options ``settings`` and leaves the cvxpy
#: variables filled (or ``None`` when there is no solution).
Backend = Callable[[cp.Problem, dict[str, Any]], RawOutcome]


#: Modules found importable (a module once found stays so; a missing one is looked for
#: again at each ask, so that an install during a session is seen).
_FOUND: set[str] = set()


def _importable(module: str) -> bool:
    """True when ``module`` can be imported (remembered once true: this runs every solve)."""
    if module in _FOUND:
        return True
    if importlib.util.find_spec(module) is None:
        return False
    _FOUND.add(module)
    return True


@dataclass(frozen=True)
class Route:
    """One way to reach a solver back-end.

    Attributes
    ----------
    name
        Route name (``clarabel``, ``qpsolvers:daqp`` ...).
    classes
        Problem classes the route accepts.
    backend
        The callable that runs a problem (see :data:`Backend`).
    profile_key
        Key of the back-end's option names in :mod:`forcedist.solvers.profiles`.
    reliable
        Classes for which the route's ``infeasible`` and ``unbounded`` are
        trusted unconfirmed.
    modules
        Python modules that must import for the route to work.
    package
        Distribution whose version is reported (``pip show`` name).
    install
        How to install it when it is missing.
    refuses
        Why the route refuses some classes, by class (shown in the error).
    cvxpy_solver
        For cvxpy's own interfaces, cvxpy's solver name: the route is installed
        only when cvxpy also lists it in ``cvxpy.installed_solvers()``.
    native
        True for the native routes (:mod:`forcedist.solvers.native`).
    """

    name: str
    classes: frozenset[str]
    backend: Backend
    profile_key: str
    reliable: frozenset[str] = NONE
    modules: tuple[str, ...] = ()
    package: str = ""
    install: str = ""
    refuses: tuple[tuple[str, str], ...] = ()
    cvxpy_solver: str | None = None
    #: True for a ``native:`` route: its status is decided by forcedist's certificate.
    native: bool = False

    @property
    def installed(self) -> bool:
        """True when every module the route needs can be imported (and cvxpy sees it)."""
        if not all(_importable(m) for m in self.modules):
            return False
        return self.cvxpy_solver is None or self.cvxpy_solver in _cvxpy_installed()

    @property
    def version(self) -> str | None:
        """Installed version of :attr:`package`, ``None`` when it is missing."""
        try:
            return importlib.metadata.version(self.package)
        except importlib.metadata.PackageNotFoundError:
            return None

    def refusal(self, problem_class: str) -> str:
        """Why the route cannot take ``problem_class`` (empty when no reason is recorded)."""
        return dict(self.refuses).get(problem_class, "")


@functools.cache
def _cvxpy_installed() -> frozenset[str]:
    """``cvxpy.installed_solvers()``, once per process: it costs about 2 ms a call, which
    :attr:`Route.installed` paid on every solve."""
    return frozenset(cp.installed_solvers())


_ROUTES: dict[str, Route] = {}

#: The default route per problem class, by contact count: (largest count, route), in
#: order (``inf``: every count beyond the one before; a route not installed gives way to
#: its :data:`FALLBACK`, else to the next entry); beyond the last the reliable route of
#: :data:`RELIABLE` (see :func:`default_solver`).  The
#: crossovers, measured by ``forcedist bench`` (growth: each native route in a pair with
#: the default; medians of forcedist.solve in us, ring stances, 2 cores, on a machine
#: where DAQP's direct call on the six-contact LP took 114-118 us, 2026-12-22):
#:
#: - LP (c): forcedist's own simplex 154-162 / 295-299 / 526 / 852-914 / 1632 / 2577 /
#:   3339 / 4747-5320 / 34840-37033 at 4 / 8 / 12 / 16 / 20 / 24 / 28 / 32 / 64 contacts,
#:   DAQP 158-164 / 291-300 / 595 / 1020-1112 / 1775 / 3547 / 3990 / 6091-7585 /
#:   39329-41589, Clarabel 402-418 / 668-694 / 1203 / 1291-1364 / 2242 / 2177 / 2468 /
#:   2860-3131 / 5906-5964, HiGHS 467-489 / 725-756 / 1199 / 1399-1566 / 1933 / 2813 /
#:   3529 / 3942-4536 / 10760-11244 (ranges: three runs at 4, 8, 16, 32, 64, one between):
#:   the simplex up to 20 contacts (a toss-up with DAQP at 4 and 8, where its direct call
#:   is 30-40 % faster than DAQP's), Clarabel beyond; DAQP in its place where the kernel
#:   is not built.  Measured again after LP (c)'s declaration lost its epigraph variables
#:   (66 x 19 on six contacts) and the kernel's express answers (one run, two rounds of 20
#:   ring stances, a quiet machine where DAQP's direct call on the six-contact LP took
#:   43 us, 2026-12-22): the simplex 219 / 262 / 702 / 1106 / 1270 / 1750 / 2213 / 2703 /
#:   4804-4922 at 20 / 24 / 32 / 40 / 48 / 52 / 56 / 60 / 64 contacts, Clarabel 1286 /
#:   1085 / 1537 / 2038 / 2428 / 2743 / 2946 / 3282 / 3219-3273, DAQP 592 / 892 / 2017 /
#:   3871 / 6677 / 8574 / 10597 / 12208 / 14126-14264: the simplex up to 60 contacts,
#:   Clarabel beyond (at 64 the simplex's inverse, 194 x 194, no longer fits the core's
#:   cache); DAQP stands in for the simplex only up to 20 (:data:`FALLBACK`).  After the
#:   simplex's products along an edge and its violation scan lost their per-row call and
#:   division (bench growth, four runs, 2026-12-22): at 64 contacts the simplex 2856 /
#:   2999 / 3259 / 3270 against Clarabel 3295 / 3259 / 3534 / 3603 (at 48 / 56 / 60 in
#:   one of them 1262 / 1818 / 1914 against 4040 / 3243 / 3336): the simplex at every
#:   size forcedist takes (64, :data:`forcedist.model.limits.MAX_CONTACTS`).
#:   (2026-12-15, before the simplex: DAQP up to 16, a toss-up with Clarabel there.)
#:   HiGHS had the default beyond 16 on figures in which its kept basis re-solved the
#:   stance just solved (``forcedist.bench.growth``);
#: - QP (min-norm-friction): DAQP 239 / 221 / 296 / 366 / 595 at 4 / 8 / 16 / 32 / 64,
#:   Clarabel 242 / 284 / 484 / 686 / 1147: DAQP at every size forcedist takes (64;
#:   2026-12-15);
#: - SOCP: Clarabel, the one native route that takes cones.
DEFAULTS: dict[str, tuple[tuple[float, str], ...]] = {
    "LP": ((64, "native:simplex"), (math.inf, "native:clarabel")),
    "QP": ((64, "native:daqp"),),
    "SOCP": (),
}

#: A default's stand-in where it is not installed, and up to how many contacts it stands
#: in (forcedist's simplex needs the kernel; beyond 20 contacts DAQP is slower than the
#: next default, Clarabel: 2017 against 1537 us at 32, :data:`DEFAULTS`).
FALLBACK: dict[str, tuple[str, float]] = {"native:simplex": ("native:daqp", 20)}

#: The reliable route per class: the default beyond the crossovers, the route that
#: answers when a default's answer cannot be certified, and the first confirmer.
RELIABLE = {"LP": "native:highs", "QP": "native:clarabel", "SOCP": "native:clarabel"}

#: Routes asked, in order, to confirm an ``infeasible`` or ``unbounded`` from an unreliable one
#: (and an unproved ``unbounded`` from any; a route never confirms itself, and one not
#: installed is passed over: ECOS is an optional extra).
CONFIRMERS = {"LP": ("native:highs", "native:clarabel"), "QP": ("native:clarabel",),
              "SOCP": ("native:clarabel", "ecos", "scs")}


@contextmanager
def registered(route: Route) -> Iterator[Route]:
    """Context manager: register ``route`` for the duration of a ``with`` block."""
    undo = register_route(route, replace=True)
    try:
        yield route
    finally:
        undo()


def register_route(route: Route, *, replace: bool = False) -> Callable[[], None]:
    """Add ``route`` to the registry; returns a function that undoes it.

    Raises
    ------
    ValueError
        When the name is taken and ``replace`` is false.
    """
    previous = _ROUTES.get(route.name)
    if previous is not None and not replace:
        raise ValueError(f"solver route {route.name!r} registered twice")
    _ROUTES[route.name] = route

    def undo() -> None:
        if previous is None:
            _ROUTES.pop(route.name, None)
        else:
            _ROUTES[route.name] = previous

    return undo


def route_names() -> list[str]:
    """Every known route name, sorted."""
    return sorted(_ROUTES)


def get_route(name: str) -> Route:
    """A route by name; an unknown name raises with the valid ones listed."""
    if not isinstance(name, str):
        raise InputError(f"solver must be a str (a route's name) or None, got "
                         f"{type(name).__name__}")
    if name not in _ROUTES:
        raise UnknownSolverError(name, _ROUTES)
    return _ROUTES[name]


def capable_solvers(problem_class: str) -> list[str]:
    """Installed routes that accept ``problem_class``, sorted by name."""
    return [
        n for n, r in sorted(_ROUTES.items()) if problem_class in r.classes and r.installed
    ]


def default_solver(problem_class: str, contacts: int | None = None) -> str:
    """The default route for a class and a contact count (:data:`DEFAULTS`).

    Without a contact count, the reliable route (:data:`RELIABLE`).  A default
    whose back-end is not installed gives way to its :data:`FALLBACK`, else to the
    next one.
    """
    if problem_class not in RELIABLE:
        raise InputError(
            f"unknown problem class {problem_class!r}; valid: {', '.join(PROBLEM_CLASSES)}"
        )
    if contacts is not None:
        for bound, name in DEFAULTS[problem_class]:
            found = installed_or_fallback(name, contacts) if contacts <= bound else None
            if found is not None:
                return found
    return RELIABLE[problem_class]


def installed_or_fallback(name: str, contacts: int | None = None) -> str | None:
    """Route ``name`` where it is installed, else its :data:`FALLBACK` where that is (and
    ``contacts`` is within the stand-in's bound), else ``None``: how a table of default
    routes gives way."""
    stand_in, bound = FALLBACK.get(name, (None, math.inf))
    for candidate in (name, stand_in if contacts is None or contacts <= bound else None):
        route = _ROUTES.get(candidate) if candidate else None
        if route is not None and route.installed:
            return route.name
    return None


def reliable_solver(problem_class: str) -> str:
    """The reliable route of a class (:data:`RELIABLE`)."""
    return default_solver(problem_class)
