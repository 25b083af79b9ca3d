"""Iterative projection of a convex set onto a plane: Bretl & Lall (2008).

T. Bretl and S. Lall, "Testing static equilibrium for legged robots", IEEE
Transactions on Robotics 24(4), 2008, section IV: the projection of a convex
set (there a polytope) onto two coordinates is found from its support
function alone.  Given a direction d, one optimisation returns a point v of
the set that maximises d·v (an extreme point).  The points found so far span
an *inner* polygon (their convex hull, inside the set); the lines
{x : d·x = d·v} bound an *outer* polygon (the intersection of the supporting
half-planes, which contains the set).  Between consecutive directions d_a,
d_b the two polygons differ by the triangle (v_a, o_ab, v_b), o_ab where the
two supporting lines cross; the algorithm queries the outward normal of the
edge v_a v_b whose triangle is largest, which either finds a new extreme point
or proves the edge is on the boundary (the triangle collapses).  It stops when
area(outer) - area(inner) <= tol area(outer).

The same loop serves an exact cone friction model: its set is convex but not
polyhedral, each query is then a second-order cone program, and the outer
polygon still bounds the set because each supporting line is exact.

Only the support oracle knows the problem; this module is plain geometry on
floats (no solver, no cvxpy), so it is as fast as the oracle lets it be.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from forcedist.regions.polygon import area, convex_hull, dedupe, halfplane_vertices

log = logging.getLogger(__name__)

#: Support oracle: the extreme point (2,) of the set in direction d, or None if the set is empty.
Support = Callable[[NDArray[np.float64]], "NDArray[np.float64] | None"]

#: First query directions: three at 120 degrees, so the first outer polygon is bounded.
INITIAL_ANGLES = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)
#: Consecutive directions closer than this (rad) are not split further.
MIN_ANGLE = 1e-9


@dataclass(frozen=True)
class Projection:
    """The outcome of :func:`project` (in the oracle's units).

    Attributes
    ----------
    directions, points, offsets
        Per query, counter-clockwise by angle: the unit direction d_i, the
        extreme point v_i found, and the support value h_i = d_i·v_i.
    inner
        Convex hull of the points (counter-clockwise), inside the set.
    outer
        Vertices of {x : d_i·x <= h_i}, containing the set.
    inner_area, outer_area
        Their areas.
    solves
        Oracle calls made.
    converged
        True when the areas met the tolerance before ``max_solves``.
    """

    directions: NDArray[np.float64]
    points: NDArray[np.float64]
    offsets: NDArray[np.float64]
    inner: NDArray[np.float64]
    outer: NDArray[np.float64]
    inner_area: float
    outer_area: float
    solves: int
    converged: bool


def _outer_vertex(da: tuple[float, float], ha: float, db: tuple[float, float],
                  hb: float) -> tuple[float, float] | None:
    det = da[0] * db[1] - da[1] * db[0]
    if det <= math.sin(MIN_ANGLE):
        return None
    return ((ha * db[1] - hb * da[1]) / det, (da[0] * hb - db[0] * ha) / det)


def _gap(va: tuple[float, float], vb: tuple[float, float],
         o: tuple[float, float] | None) -> float:
    """Area of the triangle (v_a, o, v_b) outside the edge v_a v_b (0 when o is not outside)."""
    if o is None:
        return 0.0
    cross = (vb[0] - va[0]) * (o[1] - va[1]) - (vb[1] - va[1]) * (o[0] - va[0])
    return max(0.0, -0.5 * cross)


def _new_direction(da: tuple[float, float], db: tuple[float, float], va: tuple[float, float],
                   vb: tuple[float, float]) -> tuple[float, float]:
    """Outward normal of the edge v_a v_b; the bisector of d_a, d_b when that fails.

    The normal lies between d_a and d_b in exact arithmetic (v_a and v_b are
    their extreme points); a numerically misplaced or zero-length edge falls
    back to the bisector, which keeps the directions sorted.
    """
    ex, ey = vb[0] - va[0], vb[1] - va[1]
    length = math.hypot(ex, ey)
    if length > 0.0:
        nx, ny = ey / length, -ex / length
        if (da[0] * ny - da[1] * nx) > 0.0 and (nx * db[1] - ny * db[0]) > 0.0:
            return nx, ny
    bx, by = da[0] + db[0], da[1] + db[1]
    norm = math.hypot(bx, by)
    return bx / norm, by / norm


def project(support: Support, tol: float, max_solves: int, abs_area: float = 0.0
            ) -> Projection | None:
    """Bretl & Lall's iterative projection of a convex set given by its support oracle.

    Parameters
    ----------
    support
        Maps a unit direction (2,) to an extreme point (2,), or ``None`` when
        the set is empty (asked first; later queries must not return ``None``).
    tol
        Stop when area(outer) - area(inner) <= tol area(outer).
    max_solves
        Stop (``converged`` false) after this many oracle calls.
    abs_area
        Also stop when the difference is below this (for regions of no area:
        a segment or a point).

    Returns
    -------
    Projection or None
        ``None`` when the set is empty.
    """
    dirs: list[tuple[float, float]] = []
    pts: list[tuple[float, float]] = []
    offs: list[float] = []
    for angle in INITIAL_ANGLES:
        d = (math.cos(angle), math.sin(angle))
        v = support(np.array(d))
        if v is None:
            if not dirs:
                return None
            raise RuntimeError("the support oracle found the set empty after a point of it")
        dirs.append(d)
        pts.append((float(v[0]), float(v[1])))
        offs.append(d[0] * pts[-1][0] + d[1] * pts[-1][1])
    solves = len(dirs)

    def pair_gap(i: int) -> float:
        j = (i + 1) % len(dirs)
        return _gap(pts[i], pts[j], _outer_vertex(dirs[i], offs[i], dirs[j], offs[j]))

    gaps = [pair_gap(i) for i in range(len(dirs))]
    inner = max(0.0, _area(pts))
    converged = False
    while True:
        total = sum(gaps)
        if total <= tol * (inner + total) or total <= abs_area:
            converged = True
            break
        if solves >= max_solves:
            log.warning("iterative projection stopped after %d solves: areas differ by %.3g "
                        "(relative %.3g, asked %.3g)", solves, total,
                        total / max(inner + total, 1e-300), tol)
            break
        i = max(range(len(gaps)), key=gaps.__getitem__)
        j = (i + 1) % len(dirs)
        d = _new_direction(dirs[i], dirs[j], pts[i], pts[j])
        v = support(np.array(d))
        solves += 1
        if v is None:
            raise RuntimeError("the support oracle found the set empty after a point of it")
        p = (float(v[0]), float(v[1]))
        # the known points are in the set: the support value is at least theirs
        h = max(d[0] * p[0] + d[1] * p[1], d[0] * pts[i][0] + d[1] * pts[i][1],
                d[0] * pts[j][0] + d[1] * pts[j][1])
        inner += max(0.0, -0.5 * ((pts[j][0] - pts[i][0]) * (p[1] - pts[i][1])
                                  - (pts[j][1] - pts[i][1]) * (p[0] - pts[i][0])))
        dirs.insert(i + 1, d)
        pts.insert(i + 1, p)
        offs.insert(i + 1, h)
        gaps[i] = pair_gap(i)
        gaps.insert(i + 1, pair_gap(i + 1))
    return _finish(dirs, pts, offs, solves, converged)


def _area(pts: list[tuple[float, float]]) -> float:
    n = len(pts)
    return 0.5 * sum(pts[k][0] * pts[(k + 1) % n][1] - pts[(k + 1) % n][0] * pts[k][1]
                     for k in range(n))


def _finish(dirs: list[tuple[float, float]], pts: list[tuple[float, float]], offs: list[float],
            solves: int, converged: bool) -> Projection:
    D, P, H = np.array(dirs), np.array(pts), np.array(offs)
    scale = max(float(np.ptp(P, axis=0).max()), 1e-300)
    inner = convex_hull(P, tol=1e-10 * scale)
    outer = dedupe(halfplane_vertices(D, H, fallback=P), 1e-9 * scale)
    inner_area = max(area(inner), 0.0)
    # the outer polygon holds the inner one: keep its area from falling below by rounding
    outer_area = max(area(outer), inner_area)
    return Projection(D, P, H, inner, outer, inner_area, outer_area, solves, converged)
