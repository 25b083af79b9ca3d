"""Convex polygons in the plane: area, hull, containment and signed distance.

Polygons are (k, 2) arrays of vertices in counter-clockwise order, without the
first vertex repeated.  A "polygon" of one or two vertices is a point or a
segment (a degenerate region); of none, the empty set.  Everything here is
plain numpy: the region's geometry, not its optimisation.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: |sin| of the angle between two lines below which they are taken as parallel.
PARALLEL = 1e-12
#: Edges shorter than this fraction of the longest carry no direction (repeated vertices).
SHORT_EDGE = 1e-7


def dedupe(polygon: ArrayLike, tol: float) -> NDArray[np.float64]:
    """The polygon without consecutive vertices closer than ``tol`` (cyclically)."""
    p = np.asarray(polygon, dtype=float).reshape(-1, 2)
    keep: list[NDArray[np.float64]] = []
    for q in p:
        if not keep or np.linalg.norm(q - keep[-1]) > tol:
            keep.append(q)
    while len(keep) > 1 and np.linalg.norm(keep[-1] - keep[0]) <= tol:
        keep.pop()
    return np.array(keep).reshape(-1, 2)


def area(polygon: ArrayLike) -> float:
    """Signed area (shoelace formula): positive for counter-clockwise vertices."""
    p = np.asarray(polygon, dtype=float).reshape(-1, 2)
    if len(p) < 3:
        return 0.0
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _cross(o: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def convex_hull(points: ArrayLike, tol: float = 0.0) -> NDArray[np.float64]:
    """Vertices of the convex hull, counter-clockwise (Andrew's monotone chain).

    Parameters
    ----------
    points
        (k, 2) points.
    tol
        Afterwards, vertices within ``tol`` of the segment joining their
        neighbours are dropped (collinear points, repeats).  The chain itself
        uses exact turns: a tolerance there could drop a corner when rounding
        puts collinear points out of order.

    Returns
    -------
    ndarray, shape (m, 2)
        m >= 3 for a polygon with area; 1 or 2 for a point or a segment.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(p) == 0:
        return np.zeros((0, 2))
    p = np.unique(p, axis=0)  # sorted by x, then y
    if len(p) <= 2:
        return _thin(list(p), tol)

    def chain(seq: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        out: list[NDArray[np.float64]] = []
        for q in seq:
            while len(out) >= 2 and _cross(out[-2], out[-1], q) <= 0.0:
                out.pop()
            out.append(q)
        return out

    lower, upper = chain(p), chain(p[::-1])
    return _thin(lower[:-1] + upper[:-1], tol)


def _thin(hull: list[NDArray[np.float64]], tol: float) -> NDArray[np.float64]:
    """Drop vertices within ``tol`` of the segment between their neighbours (cyclically).

    Each pass drops such vertices but never two neighbours at once (a repeated
    vertex would otherwise vanish with its twin); passes repeat until none is left.
    """
    h = np.array(hull, dtype=float).reshape(-1, 2)
    while len(h) > 2:
        prev, nxt = np.roll(h, 1, axis=0), np.roll(h, -1, axis=0)
        ab = nxt - prev
        length2 = np.einsum("ij,ij->i", ab, ab)
        t = np.clip(np.einsum("ij,ij->i", h - prev, ab) / np.where(length2 > 0, length2, 1.0),
                    0.0, 1.0)
        dist = np.linalg.norm(h - (prev + t[:, None] * ab), axis=1)
        flagged = np.flatnonzero(dist <= tol)
        if not len(flagged):
            break
        drop: list[int] = []
        for i in flagged:
            if not drop or i != drop[-1] + 1:
                drop.append(int(i))
        if len(drop) > 1 and drop[0] == 0 and drop[-1] == len(h) - 1:
            drop.pop()  # the first and the last are neighbours too
        h = np.delete(h, drop, axis=0)
    if len(h) == 2 and np.linalg.norm(h[1] - h[0]) <= tol:
        h = h[:1]
    return h


def _segment_distance(points: NDArray[np.float64], a: NDArray[np.float64],
                      b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Distance of each point (k, 2) to the segment ab."""
    ab = b - a
    length2 = float(ab @ ab)
    if length2 == 0.0:
        return np.asarray(np.linalg.norm(points - a, axis=1), dtype=float)
    t = np.clip((points - a) @ ab / length2, 0.0, 1.0)
    return np.asarray(np.linalg.norm(points - (a + t[:, None] * ab), axis=1), dtype=float)


def signed_distance(polygon: ArrayLike, points: ArrayLike) -> NDArray[np.float64]:
    """Signed distance of points to the polygon's boundary: positive inside, negative outside.

    Exact for a convex counter-clockwise polygon: inside, the distance to the
    nearest edge line; outside, the distance to the nearest edge segment.  For
    a point or segment "polygon" every point is outside or on it (distance
    <= 0); for the empty polygon, ``-inf``.

    Parameters
    ----------
    polygon
        (m, 2) vertices, counter-clockwise.
    points
        (k, 2) or (2,) points.

    Returns
    -------
    ndarray, shape (k,)
    """
    poly = np.asarray(polygon, dtype=float).reshape(-1, 2)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(poly) == 0:
        return np.full(len(pts), -np.inf)
    if len(poly) == 1:
        return -np.asarray(np.linalg.norm(pts - poly[0], axis=1), dtype=float)
    ends = np.roll(poly, -1, axis=0)
    if len(poly) == 2:
        return -_segment_distance(pts, poly[0], poly[1])
    edges = ends - poly
    lengths = np.linalg.norm(edges, axis=1)
    ok = lengths > SHORT_EDGE * max(float(lengths.max()), 1e-300)
    normals = np.column_stack([edges[ok, 1], -edges[ok, 0]]) / lengths[ok, None]  # outward
    # (k, m): how far inside each edge line the point lies
    inside = ((poly[ok][None, :, :] - pts[:, None, :]) * normals[None, :, :]).sum(axis=2)
    depth = inside.min(axis=1)
    outside = depth < 0
    if np.any(outside):
        dist = np.min([_segment_distance(pts[outside], a, b)
                       for a, b in zip(poly[ok], ends[ok], strict=True)], axis=0)
        depth[outside] = -dist
    return np.asarray(depth, dtype=float)


def contains(polygon: ArrayLike, points: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
    """Is each point in the closed polygon (within ``tol``, in its length unit)?"""
    return signed_distance(polygon, points) >= -tol


def _crossings(d0: NDArray[np.float64], h0: NDArray[np.float64], d1: NDArray[np.float64],
               h1: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Where lines d0·x = h0 and d1·x = h1 cross (row-wise), and which pairs are parallel."""
    det = d0[:, 0] * d1[:, 1] - d0[:, 1] * d1[:, 0]
    parallel = np.abs(det) < PARALLEL
    safe = np.where(parallel, 1.0, det)
    x = (h0 * d1[:, 1] - h1 * d0[:, 1]) / safe
    y = (d0[:, 0] * h1 - d1[:, 0] * h0) / safe
    return np.column_stack([x, y]), parallel


def halfplane_vertices(directions: NDArray[np.float64], offsets: NDArray[np.float64],
                       fallback: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Vertices of the polygon {x : d_i·x <= h_i} for directions sorted by angle.

    Consecutive directions (cyclically) must turn by less than π, so the
    intersection is bounded.  Vertex i is where line i crosses the next line
    that bounds the polygon: a line that misses it (redundant, which rounding
    of the support values can cause at a corner) is dropped first, as its
    edge would have negative length.

    Parameters
    ----------
    directions
        (k, 2) unit vectors, counter-clockwise by angle, k >= 3.
    offsets
        (k,) support values h_i.
    fallback
        (k, 2) points; vertex i is ``fallback[i + 1]`` where lines i and i + 1
        are parallel to working precision (their crossing is undefined).
    """
    D = np.asarray(directions, dtype=float)
    H = np.asarray(offsets, dtype=float)
    F = None if fallback is None else np.asarray(fallback, dtype=float)
    keep = np.arange(len(D))
    while True:
        d0, h0 = D[keep], H[keep]
        nxt = np.roll(np.arange(len(keep)), -1)
        out, parallel = _crossings(d0, h0, d0[nxt], h0[nxt])
        if np.any(parallel):
            if F is None:
                raise ValueError("consecutive half-planes are parallel: give fallback points")
            out[parallel] = F[keep][nxt][parallel]
        if len(keep) <= 3:
            return out
        # edge on line i runs from vertex i-1 to vertex i, along (-d_y, d_x)
        tangent = np.column_stack([-d0[:, 1], d0[:, 0]])
        length = np.einsum("ij,ij->i", out - np.roll(out, 1, axis=0), tangent)
        worst = int(np.argmin(length))
        if length[worst] >= 0.0:
            return out
        keep = np.delete(keep, worst)
