"""``forcedist.support_region``: where the centre of mass may go.

The region of a stance is the set of CoM positions c on a plane for which
contact forces exist that meet equilibrium with the body's load (equation (1)
of Kumar & Waldron (1990): R and M_c from the ``body`` block, the moment about
the world origin M_c + c × R) and every constraint of the stance: the friction
model, per-contact normal-force limits and the ``linear_constraints`` rows
(the robot's joint-torque limits through J^T F, so with them this is
jet-leg's "feasible region"; without them Bretl & Lall's static-equilibrium
region, extended to the inertial terms).  It is the projection of a convex set
of (forces, CoM) onto the plane, computed by Bretl & Lall's (2008) iterative
projection (:mod:`forcedist.regions.projection`): one LP per direction for a
polyhedral friction model, one SOCP for the exact cone.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np

from forcedist.errors import InputError, OptionError, SolverError
from forcedist.formulations.convex import Structure
from forcedist.model.friction import FrictionModel, Polyhedral, get_friction
from forcedist.model.stance import Stance
from forcedist.regions.plane import Load, Plane
from forcedist.regions.problem import BOX, Oracle, problem_for, route_for
from forcedist.regions.projection import project
from forcedist.regions.region import Region
from forcedist.solvers import get_route, reliable_solver
from forcedist.solvers.native import cold_start

log = logging.getLogger(__name__)

#: Default cap on the solves of one region.
MAX_SOLVES = 400
#: Areas differing by less than this (solver units, stance sizes squared) are equal:
#: the stopping rule of a region of no area (a segment, a point).
ABS_AREA = 1e-10
#: A point this close to the box (relative) means the region reached it: unbounded.
BOX_REACHED = 1.0 - 1e-6


def support_region(stance: Stance, *, friction: str | FrictionModel | None = None,
                   plane: Any = "horizontal", height: float | None = None,
                   solver: str | None = None, tol: float = 1e-3,
                   max_solves: int = MAX_SOLVES) -> Region:
    """The support region of ``stance``: CoM positions on a plane where it holds its load.

    Parameters
    ----------
    stance
        A stance with a ``body`` block (mass, CoM, inertia, motion): the load is
        R = m (a + g ẑ) and M_c = I α + ω × (I ω) about the CoM (equation (1)),
        both kept as the CoM moves.
    friction
        ``"pyramid"`` (default, equation (10)), ``"polyhedral-K"`` (inscribed),
        ``"polyhedral-K-outer"`` (circumscribed) or ``"cone"`` (exact, SOCPs).
    plane
        ``"horizontal"`` (default): the plane z = ``height``, coordinates world
        (x, y).  Or a normal vector (3,): the plane n·c = ``height`` (n
        normalised), coordinates along :attr:`Plane.axes`.
    height
        Where the plane is (m); default through the stance's CoM.
    solver
        A route of :mod:`forcedist.solvers` for the problem class (LP or SOCP);
        default :data:`forcedist.regions.ROUTES` (native DAQP for LPs up to 16
        contacts, native Clarabel beyond and for the cone), whose ``inaccurate``
        or ``error`` directions the class's reliable route solves again.
    tol
        Stop when area(outer) - area(inner) <= tol area(outer) (relative, in (0, 1)).
    max_solves
        Stop after this many solves (``converged`` false, with a warning).

    Returns
    -------
    Region
        Inner and outer polygons, area, containment and margins.

    Raises
    ------
    NoBodyError
        A stance with a wrench and no body (no CoM to move).
    GeometryError
        A load with no force part, or a force in the plane.
    OptionError, UnknownFrictionError, CapabilityError
        Bad options, friction model or route.

    Notes
    -----
    The joint-torque limits among ``linear_constraints`` are frozen at the
    stance's joint configuration, as jet-leg does: moving the CoM would move
    the body and so the legs' Jacobians, which the rows do not follow.  The
    same holds for the contacts and the load (R, M_c): only the CoM moves.

    The inner polygon is inside the true region and the outer one contains
    it, up to the solver's tolerance on each extreme point (Bretl & Lall 2008).
    """
    start = time.perf_counter()
    if not isinstance(stance, Stance):
        raise InputError(f"stance must be a forcedist.Stance, got {type(stance).__name__}")
    if not (isinstance(tol, int | float) and 0.0 < tol < 1.0):
        raise OptionError(f"tol must be a number in (0, 1), got {tol!r}")
    if not (isinstance(max_solves, int) and max_solves >= 3):
        raise OptionError(f"max_solves must be an integer >= 3, got {max_solves!r}")
    load = Load.of(stance)
    model = get_friction(friction)
    where = Plane.of(plane, height, load.com)
    load.check(where)
    structure = Structure.of(stance, model)
    problem_class = "LP" if isinstance(model, Polyhedral) else "SOCP"
    if solver is not None:
        get_route(solver)  # (an unknown name, "" or a non-str raises, listing the routes)
    route = solver or route_for(problem_class, stance.n)
    rp, cached = problem_for(structure, route)
    scale = rp.set_stance(stance, load, where)
    # each region's solves start cold (the first direction), so that the polygon of a
    # stance does not depend, to the last bit, on the regions computed before it
    cold_start(rp.problem)
    oracle = Oracle(rp, route, None if solver else reliable_solver(problem_class))
    try:
        proj = project(oracle, float(tol), max_solves, ABS_AREA)
    except RuntimeError as exn:  # the oracle contradicted itself
        raise SolverError(route, f"support region: {exn}") from exn
    com = where.coordinates(load.com)[0]
    contacts = where.coordinates(stance.positions)
    common: dict[str, Any] = dict(
        friction=model.name, plane=where, com=com, contacts=contacts, tol=float(tol),
        solves=oracle.solves, inaccurate=oracle.inaccurate, fallbacks=oracle.fallbacks,
        build_time_s=0.0 if cached else rp.build_time_s, solve_time_s=oracle.solve_time_s,
        solver=route, length=scale.length)
    if proj is None:
        none = np.zeros((0, 2))
        return Region(vertices=none, outer=none, directions=none, offsets=np.zeros(0),
                      bounded=True, converged=True, time_s=time.perf_counter() - start,
                      **common)
    bounded = bool(np.abs(proj.points).max() < BOX_REACHED * BOX)
    if not bounded:
        log.info("support region reaches the box of %g stance sizes: unbounded", BOX)
    return Region(vertices=rp.to_plane(proj.inner), outer=rp.to_plane(proj.outer),
                  directions=proj.directions,
                  offsets=proj.directions @ rp.base + scale.length * proj.offsets,
                  bounded=bounded, converged=proj.converged,
                  time_s=time.perf_counter() - start, **common)


def region_columns(stance: Stance, friction: str | FrictionModel | None = None,
                   **options: Any) -> dict[str, Any]:
    """A stance's region as flat values, for a results table (one row per stance and model).

    Returns
    -------
    dict
        ``region_status``, ``region_area_m2`` (inner, conservative),
        ``region_outer_area_m2``, ``com_margin_m`` (signed distance of the
        stance's CoM to the inner boundary; NaN when empty),
        ``region_solves``, ``region_time_s`` and ``region_converged``.
    """
    region = support_region(stance, friction=friction, **options)
    margin = float("nan") if region.empty else region.com_margin
    return {"region_status": region.status, "region_area_m2": region.area,
            "region_outer_area_m2": region.outer_area, "com_margin_m": margin,
            "region_solves": region.solves, "region_time_s": region.time_s,
            "region_converged": region.converged}
