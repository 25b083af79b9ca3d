"""A support region: the CoM positions of a plane at which a stance holds its load.

:class:`Region` is what :func:`forcedist.support_region` returns: the inner
polygon (convex hull of extreme points found, inside the true region), the
outer polygon (intersection of supporting half-planes, containing it), and
queries on them.  Coordinates are the plane's (m): world (x, y) on the
default horizontal plane.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from forcedist.errors import InputError, OptionError
from forcedist.regions.plane import Plane, shown
from forcedist.regions.polygon import area, signed_distance

#: Points within this fraction of the stance size of a boundary count as on it (the
#: solvers' accuracy on an extreme point: about 1e-8 of the stance size for Clarabel).
CONTAINS_TOL = 1e-7

STATUSES = ("ok", "degenerate", "unbounded", "empty")
#: Points with a coordinate beyond this (m) are measured to the polygon's nearest vertex,
#: without squares (they would overflow): the polygon's size (within the box, 1e3 stance
#: sizes) is then far below the distance's last digit, so the answer is the same.
FAR = 1e150


@dataclass(frozen=True, eq=False)
class Region:
    """The support region of one stance and friction model on one plane.

    Attributes
    ----------
    friction
        The friction model's name.
    plane
        The plane and its coordinates.
    vertices
        (k, 2) vertices of the inner polygon, counter-clockwise (m): extreme
        points of the region, so the inner polygon lies inside it.  Empty
        when no CoM position holds the load; 1 or 2 rows for a point or a
        segment.
    outer
        (m, 2) vertices of the outer polygon {x : directions @ x <= offsets},
        counter-clockwise, which contains the region.
    directions, offsets
        The supporting half-planes found: unit directions (m, 2) and support
        values (m,) (m), one per solve, by angle.
    com
        The stance's CoM in plane coordinates (2,) (projected along the normal).
    contacts
        The contacts projected on the plane (n, 2), for drawings.
    bounded
        False when the region reached the box the CoM is kept in (solver
        units: 1000 stance sizes; force closure makes every CoM feasible);
        the polygons are then the region clipped to that box.
    converged
        True when area(outer) - area(inner) <= tol area(outer) was met.
    tol
        The relative area tolerance asked for.
    solves
        Optimisations made (one per direction).
    inaccurate
        How many directions were answered only ``inaccurate`` in the end.
    fallbacks
        How many directions the default route answered ``inaccurate`` or
        ``error`` and the reliable route solved again (counted in ``solves``).
    time_s
        Wall time of the whole computation (set-up, any build, the solves).
    build_time_s
        Part of it spent declaring the cvxpy problem (0 when it was cached).
    solve_time_s
        Part of it spent in :func:`forcedist.solvers.solve_cvxpy`.
    solver
        The route used.
    length
        The stance size (m): the unit of the containment tolerance.
    """

    friction: str
    plane: Plane
    vertices: NDArray[np.float64]
    outer: NDArray[np.float64]
    directions: NDArray[np.float64]
    offsets: NDArray[np.float64]
    com: NDArray[np.float64]
    contacts: NDArray[np.float64]
    bounded: bool
    converged: bool
    tol: float
    solves: int
    inaccurate: int
    fallbacks: int
    time_s: float
    build_time_s: float
    solve_time_s: float
    solver: str
    length: float

    @property
    def inner(self) -> NDArray[np.float64]:
        """The inner polygon (the vertices): inside the true region."""
        return self.vertices

    @property
    def empty(self) -> bool:
        """True when no CoM position of the plane holds the load."""
        return len(self.vertices) == 0

    @property
    def status(self) -> str:
        """``empty``, ``unbounded``, ``degenerate`` (a point or a segment) or ``ok``."""
        if self.empty:
            return "empty"
        if not self.bounded:
            return "unbounded"
        return "degenerate" if len(self.vertices) < 3 else "ok"

    @property
    def area(self) -> float:
        """Area of the inner polygon (m^2; conservative), ``inf`` when unbounded."""
        return float("inf") if not self.bounded else max(area(self.vertices), 0.0)

    @property
    def outer_area(self) -> float:
        """Area of the outer polygon (m^2), 0 when empty, ``inf`` when unbounded."""
        if self.empty:
            return 0.0
        return float("inf") if not self.bounded else max(area(self.outer), self.area)

    def _points(self, point: ArrayLike) -> NDArray[np.float64]:
        """Plane coordinates (k, 2) of ``point``, checked (:class:`InputError` otherwise)."""
        shape = ("plane coordinates (2,) or a world point (3,) of finite numbers (m), "
                 "or several, (k, 2) or (k, 3)")
        try:
            kind = np.asarray(point).dtype.kind
            p = np.asarray(point, dtype=float)
        except (TypeError, ValueError) as exn:
            raise InputError(f"point must be {shape}, got {shown(point)}") from exn
        if kind not in "iufO" or p.ndim not in (1, 2) or p.shape[-1] not in (2, 3):
            raise InputError(f"point must be {shape}, got {shown(point)}")
        if not np.all(np.isfinite(p)):
            raise InputError(f"point must be finite, got {shown(point)}")
        with np.errstate(over="ignore"):  # beyond the float range: inf, answered by _far
            return self.plane.coordinates(p)

    def _polygon(self, boundary: str) -> NDArray[np.float64]:
        if boundary == "inner":
            return self.vertices
        if boundary == "outer":
            return self.outer if not self.empty else self.vertices
        raise OptionError(f"boundary must be 'inner' or 'outer', got {boundary!r}")

    def margin(self, point: ArrayLike, boundary: str = "inner") -> Any:
        """Signed distance (m) from a CoM position to the region's boundary: > 0 inside.

        Parameters
        ----------
        point
            Plane coordinates (2,) or a world point (3,), projected along the
            plane's normal; or several, (k, 2) or (k, 3).  Finite numbers.
        boundary
            ``"inner"`` (default): the inner polygon's boundary, so a positive
            margin is certain (up to solver tolerance) and the margin is at most
            the true one; ``"outer"``: the outer polygon's, at least the true one.

        Returns
        -------
        float or ndarray
            ``-inf`` for an empty region; a float for one point.

        Raises
        ------
        InputError
            ``point`` is not numbers of one of those shapes, or not finite.
        OptionError
            ``boundary`` is neither ``"inner"`` nor ``"outer"``.
        """
        polygon = self._polygon(boundary)
        pts = self._points(point)
        far = np.abs(pts).max(axis=1, initial=0.0) > FAR
        if np.any(far):
            d = np.empty(len(pts))
            d[far] = _far_distance(polygon, pts[far])
            d[~far] = signed_distance(polygon, pts[~far])
        else:
            d = signed_distance(polygon, pts)
        return float(d[0]) if np.ndim(point) == 1 else d

    def contains(self, point: ArrayLike) -> Any:
        """Does the (inner, conservative) region hold the CoM at ``point``?  See :meth:`margin`."""
        inside = np.asarray(self.margin(point, "inner")) >= -CONTAINS_TOL * self.length
        return bool(inside) if np.ndim(point) == 1 else inside

    def outer_contains(self, point: ArrayLike) -> Any:
        """Is ``point`` in the outer polygon?  False means certainly outside the region."""
        inside = np.asarray(self.margin(point, "outer")) >= -CONTAINS_TOL * self.length
        return bool(inside) if np.ndim(point) == 1 else inside

    @property
    def com_margin(self) -> float:
        """:meth:`margin` of the stance's own CoM (m): > 0 when the stance holds its load there."""
        return float(self.margin(self.com))

    def to_dict(self) -> dict[str, Any]:
        """The region as JSON-ready data (areas ``null`` when unbounded)."""
        finite = self.bounded
        return {
            "friction": self.friction, "status": self.status, "bounded": self.bounded,
            "converged": self.converged, "tol": self.tol,
            "area_m2": self.area if finite else None,
            "outer_area_m2": self.outer_area if finite else None,
            "com": self.com.tolist(),
            "com_margin_m": None if self.empty else self.com_margin,
            "vertices": self.vertices.tolist(), "outer": self.outer.tolist(),
            "solves": self.solves, "inaccurate": self.inaccurate,
            "fallbacks": self.fallbacks, "solver": self.solver,
            "time_s": self.time_s, "build_time_s": self.build_time_s,
            "solve_time_s": self.solve_time_s, "plane": self.plane.to_dict(),
        }


def _far_distance(polygon: NDArray[np.float64], points: NDArray[np.float64]
                  ) -> NDArray[np.float64]:
    """Signed distance (<= 0) of points far outside the polygon (a coordinate beyond :data:`FAR`).

    The distance to the nearest vertex, by :func:`numpy.hypot` (no square to overflow);
    ``-inf`` where it exceeds the float range, and for an empty polygon.
    """
    if len(polygon) == 0:
        return np.full(len(points), -np.inf)
    with np.errstate(over="ignore"):
        offsets = points[:, None, :] - polygon[None, :, :]
        return np.asarray(-np.hypot(offsets[..., 0], offsets[..., 1]).min(axis=1), dtype=float)
