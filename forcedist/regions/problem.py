"""The per-direction problem of a support region: one DPP cvxpy problem per structure.

For a direction d of the plane, the support function of the region is the
optimum of (solver units, :class:`~forcedist.formulations.convex.Scaling`:
forces over |R|, lengths over the stance size L, moments about the contacts'
centroid o)

    maximise    d·s                                   over the forces q and s
    subject to  sum_i F_i = R / |R|                   (force rows of equation (3))
                G q + [R̂]× E s = (M_c + (p_0 - o) × R) / (|R| L)   (moment rows)
                friction, normal-force limits, linear constraints (StanceProblem's)
                |s_k| <= BOX

where the CoM is c = p_0 + L E s, p_0 the centroid projected on the plane and
E (3 x 2) the plane's axes: the moment rows are sum_i (r_i - o) × F_i =
M_c + (c - o) × R, the load's moment affine in the CoM (equation (1)).  The
friction rows, the limits and the moment rows G of the grasp matrix are
:class:`~forcedist.formulations.convex.StanceProblem`'s own parameters; the
direction d, [R̂]× E and the right-hand side are this module's.  Nothing is
rebuilt per direction or per stance of the same structure: only parameter
values change, so cvxpy compiles the problem once (DPP) and the route
re-solves it.  The box keeps every problem bounded (a region reaching it is
reported unbounded: force closure) whatever the route.

A problem holds the last stance's parameter values: not for two threads at once.
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from forcedist.errors import OptionError, SolverError
from forcedist.formulations.convex import Scaling, StanceProblem, Structure
from forcedist.formulations.program import set_value
from forcedist.model.grasp import skew
from forcedist.model.stance import Stance
from forcedist.regions.plane import Load, Plane
from forcedist.solvers import Outcome, default_solver, installed_or_fallback, solve_cvxpy

#: The routes used when ``solver`` is not given: the one place to change.  Per problem
#: class, (largest contact count, route) pairs tried in order; the first whose bound the
#: stance meets and that is installed, or whose stand-in is
#: (:data:`forcedist.solvers.routes.FALLBACK`), is used (else the solver layer's
#: default).  Measured on regions (docs/regions.md): native DAQP was the fastest for LPs
#: up to 16 contacts, native Clarabel beyond 16 and for SOCPs; forcedist's own simplex is
#: faster than DAQP (CPU ms, medians of three, 2026-12-22: asv-six 6.9 against 8.2,
#: quadruped 4.5 against 4.7, asv-walk-four 9.4 against 11.1, the same areas), DAQP its
#: stand-in where it is not built.
ROUTES: dict[str, tuple[tuple[float, str], ...]] = {
    "LP": ((16, "native:simplex"), (math.inf, "native:clarabel")),
    "SOCP": ((math.inf, "native:clarabel"),),
}
#: Half-width of the box the CoM is kept in (solver units: stance sizes from the centroid).
BOX = 1e3
#: Built problems kept (least recently used dropped first).
CACHE_SIZE = 64

#: Built problems by (structure key..., route).
_CACHE: OrderedDict[tuple[object, ...], RegionProblem] = OrderedDict()


class RegionProblem:
    """The support-function problem of one structure (see the module docstring).

    Attributes
    ----------
    sp
        The shared variables and stance parameters.
    s
        The CoM's in-plane offset (solver units), a cvxpy Variable (2,).
    direction
        The query direction, a cvxpy Parameter (2,).
    problem
        The cvxpy problem, declared once.
    problem_class
        ``"LP"`` for polyhedral friction, ``"SOCP"`` for the cone.
    build_time_s
        Time to declare it (the first solve compiles it).
    """

    def __init__(self, structure: Structure) -> None:
        start = time.perf_counter()
        self.sp = sp = StanceProblem(structure)
        self.s = cp.Variable(2, name="com")
        self.direction = cp.Parameter(2, name="direction")
        self.moment_map = cp.Parameter((3, 2), name="RxE")
        self.rhs = cp.Parameter(6, name="w_region")
        force_rows = np.tile(np.eye(3), structure.n)
        lhs = cp.hstack([force_rows @ sp.q, sp.G @ sp.q + self.moment_map @ self.s])
        constraints = [lhs == self.rhs, *sp.friction(), *sp.limits,
                       self.s <= BOX, self.s >= -BOX]
        self.problem = cp.Problem(cp.Maximize(self.direction @ self.s), constraints)
        #: The parameters set per stance (all but the direction).
        self.shared = [p for p in self.problem.parameters() if p.id != self.direction.id]
        self.problem_class = "LP" if sp.linear else "SOCP"
        self.scale: Scaling | None = None
        self.base = np.zeros(2)
        self.build_time_s = time.perf_counter() - start

    def set_stance(self, stance: Stance, load: Load, plane: Plane) -> Scaling:
        """Set every parameter but the direction from ``stance``, its load and the plane.

        StanceProblem computes its parameters' values (``sp.values``); they are
        written into the cvxpy parameters here, once per stance, so each
        direction only sets its own.
        """
        self.scale = scale = Scaling.of(stance)
        sp = self.sp
        sp.set_stance(stance, scale)
        F, L, o = scale.force, scale.length, scale.origin
        try:
            with np.errstate(over="raise", invalid="raise"):
                p0 = o - float(plane.normal @ (o - plane.origin)) * plane.normal
                moment = (load.moment_com + np.cross(p0 - o, load.force)) / (F * L)
        except FloatingPointError:  # a height near the float range's end
            raise OptionError(f"the plane is too far from the contacts (its height or offset, "
                              f"{float(plane.normal @ plane.origin):g} m, overflows the "
                              "load's moment about it)") from None
        sp.assign(self.moment_map, skew(load.force / F) @ plane.axes.T)
        sp.assign(self.rhs, np.concatenate([load.force / F, moment]))
        for param in self.shared:
            set_value(param, sp.values[param.id])
        self.base = plane.coordinates(p0)[0]
        return scale

    def to_plane(self, s: NDArray[np.float64]) -> NDArray[np.float64]:
        """Plane coordinates (m) of solver-unit offsets s (k, 2)."""
        assert self.scale is not None
        return np.asarray(self.base + self.scale.length * np.asarray(s, dtype=float))


class Oracle:
    """The support oracle of :func:`forcedist.regions.projection.project` on a problem.

    Each call sets the direction and solves through :func:`forcedist.solvers.solve_cvxpy`
    (the one place a region's problems are solved); it counts the solves and their time.
    With ``fallback`` (the class's reliable route, for a default route), a direction the
    route answers only ``inaccurate`` or ``error`` is solved again by it, as the
    formulations do: the outer polygon is only as good as each support value.
    """

    def __init__(self, rp: RegionProblem, route: str, fallback: str | None = None) -> None:
        self.rp, self.route = rp, route
        self.fallback = fallback if fallback != route else None
        self.solves = 0
        self.inaccurate = 0
        self.fallbacks = 0
        self.solve_time_s = 0.0

    def _solve(self, route: str) -> Outcome:
        outcome = solve_cvxpy(self.rp.problem, route, self.rp.problem_class)
        self.solves += 1
        self.solve_time_s += outcome.solve_time_s
        return outcome

    def __call__(self, direction: NDArray[np.float64]) -> NDArray[np.float64] | None:
        rp = self.rp
        set_value(rp.direction, direction)
        outcome, route = self._solve(self.route), self.route
        if outcome.status in ("inaccurate", "error") and self.fallback is not None:
            self.fallbacks += 1
            outcome, route = self._solve(self.fallback), self.fallback
        value = rp.s.value
        if outcome.status in ("optimal", "inaccurate") and value is not None:
            self.inaccurate += outcome.status == "inaccurate"
            return np.asarray(value, dtype=float)
        if outcome.status == "infeasible":
            return None
        raise SolverError(route, f"support region, direction {np.round(direction, 6)}: "
                                 f"{outcome.status} ({outcome.message or outcome.raw_status})")


def route_for(problem_class: str, contacts: int) -> str:
    """The default route of a region's problem (:data:`ROUTES`)."""
    for bound, name in ROUTES[problem_class]:
        found = installed_or_fallback(name, contacts) if contacts <= bound else None
        if found is not None:
            return found
    return default_solver(problem_class, contacts)


def problem_for(structure: Structure, route: str) -> tuple[RegionProblem, bool]:
    """The cached problem of a structure and route (declared now when missing), and whether
    it was cached.

    One problem per route: cvxpy keeps one compiled chain per problem, and a
    problem solved by another route than its last recompiles it.
    """
    key = (*structure.key, route)
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key], True
    rp = RegionProblem(structure)
    _CACHE[key] = rp
    while len(_CACHE) > CACHE_SIZE:
        _CACHE.popitem(last=False)
    return rp, False


def clear_cache() -> None:
    """Drop every built region problem (the next region of each structure declares anew)."""
    _CACHE.clear()
