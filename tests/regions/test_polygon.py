"""The region's plane geometry against scipy and hand-made cases (forcedist.regions.polygon)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

from forcedist.regions.polygon import (
    area,
    contains,
    convex_hull,
    dedupe,
    halfplane_vertices,
    signed_distance,
)

SQUARE = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])


@settings(max_examples=60, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31 - 1), count=st.integers(3, 40))
def test_hull_area_matches_scipy(seed: int, count: int) -> None:
    points = np.random.default_rng(seed).normal(size=(count, 2))
    hull = convex_hull(points, tol=1e-12)
    assert area(hull) == pytest.approx(ConvexHull(points).volume, rel=1e-12)
    assert np.all(contains(hull, points, tol=1e-12))


def test_hull_keeps_a_corner_when_rounding_puts_collinear_points_out_of_order() -> None:
    """The left edge's middle point has an x 3e-16 smaller than the corners' (a region's
    LP answers): the corner below it must stay (it did not, with a tolerance in the chain)."""
    x = -0.5773180963516868
    points = np.array([[0.8368954660214081, 0.6205809912966403],
                       [x, 0.6205809912966403], [x - 3e-16, 0.1174174527056785],
                       [x, -0.7936325710764545], [-0.1761261790585177, -0.7936325710764545],
                       [0.8368954660214081, -0.7936325710764545]])
    hull = convex_hull(points, tol=1e-10)
    assert len(hull) == 4 and area(hull) == pytest.approx(1.41421 * 1.41421, rel=1e-4)
    assert np.min(np.linalg.norm(hull - [x, -0.7936325710764545], axis=1)) < 1e-12


def test_hull_of_repeats_and_segments() -> None:
    twins = np.vstack([SQUARE, SQUARE + 1e-14, [[0.0, -1.0], [1.0, 0.0]]])
    np.testing.assert_allclose(area(convex_hull(twins, tol=1e-9)), 4.0)
    assert len(convex_hull(twins, tol=1e-9)) == 4
    segment = convex_hull([[0, 0], [1, 1], [0.5, 0.5 + 1e-15], [2, 2]], tol=1e-9)
    assert len(segment) == 2 and area(segment) == 0.0
    assert len(convex_hull([[1, 1], [1, 1 + 1e-13]], tol=1e-9)) == 1
    assert convex_hull(np.zeros((0, 2))).shape == (0, 2)


def test_signed_distance_inside_and_outside() -> None:
    d = signed_distance(SQUARE, [[0.0, 0.0], [0.5, 0.9], [3.0, 0.0], [2.0, 2.0]])
    np.testing.assert_allclose(d, [1.0, 0.1, -2.0, -np.sqrt(2)])
    assert signed_distance(np.zeros((0, 2)), [0, 0])[0] == -np.inf
    np.testing.assert_allclose(signed_distance([[0, 0], [2, 0]], [[1, 1], [3, 0]]), [-1, -1])
    repeated = np.vstack([SQUARE[:1], SQUARE[:1] + 1e-12, SQUARE[1:]])  # a 1e-12 edge
    np.testing.assert_allclose(signed_distance(repeated, [[0.5, 0.5]]), [0.5])


def test_halfplanes_drop_a_line_that_misses_the_polygon() -> None:
    """At the square's corner (1, 1) a diagonal line 1e-9 too far out (rounding of a
    support value) must not make a swallowtail: it is redundant and dropped."""
    angles = np.radians([0, 45, 90, 180, 270])
    D = np.column_stack([np.cos(angles), np.sin(angles)])
    H = np.array([1.0, np.sqrt(2) + 1e-9, 1.0, 1.0, 1.0])
    vertices = halfplane_vertices(D, H, fallback=np.zeros((5, 2)))
    assert area(vertices) == pytest.approx(4.0, abs=1e-8)
    assert np.all(signed_distance(vertices, [[0.5, 0.5], [0.99, 0.99]]) > 0)
    cut = halfplane_vertices(D, np.array([1.0, 1.2, 1.0, 1.0, 1.0]))  # x + y <= 1.2 sqrt 2
    legs = 2.0 - 1.2 * np.sqrt(2)
    assert area(cut) == pytest.approx(4.0 - legs**2 / 2, rel=1e-12)


def test_dedupe() -> None:
    ring = np.array([[0, 0], [1, 0], [1, 1e-13], [1, 1], [0, 1e-13]], dtype=float)
    assert len(dedupe(ring, 1e-9)) == 3
