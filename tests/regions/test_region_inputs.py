"""Bad arguments of support_region and of a region's queries: forcedist's errors, no warnings."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

import forcedist
from forcedist.errors import InputError, OptionError
from forcedist.regions import Region


@pytest.fixture(autouse=True)
def _warnings_are_errors() -> Iterator[None]:
    """A leaked RuntimeWarning (overflow ...) fails the test."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


@pytest.fixture(scope="module")
def stance() -> forcedist.Stance:
    return forcedist.Stance.from_json(forcedist.data.path("asv-uneven.json"))


@pytest.fixture(scope="module")
def region(stance: forcedist.Stance) -> Region:
    return forcedist.support_region(stance)


@pytest.mark.parametrize("plane, shown", [
    ({}, "got {}"),
    ([0, 0, 0], "got [0, 0, 0]"),
    ([1.0, 2.0], "got [1.0, 2.0]"),
    ([True, False, False], "got [True, False, False]"),
    (["0", "0", "1"], "got ['0', '0', '1']"),
    ([np.inf, 0, 1], "got [inf, 0, 1]"),
    (None, "got None"),
])
def test_a_bad_plane_is_refused_quoting_what_was_given(stance: forcedist.Stance, plane: Any,
                                                       shown: str) -> None:
    with pytest.raises(OptionError, match="plane must be 'horizontal' or a non-zero") as info:
        forcedist.support_region(stance, plane=plane)
    assert shown in str(info.value)


def test_a_long_bad_plane_is_quoted_short(stance: forcedist.Stance) -> None:
    with pytest.raises(OptionError) as info:
        forcedist.support_region(stance, plane=list(range(1000)))
    assert len(str(info.value)) < 200 and "..." in str(info.value)


def test_a_huge_finite_normal_is_its_direction(stance: forcedist.Stance) -> None:
    """Components near the largest float: normalised without overflow (the plane of (1, 1, 1))."""
    huge = forcedist.support_region(stance, plane=[1e308] * 3)
    unit = forcedist.support_region(stance, plane=[1.0, 1.0, 1.0])
    assert np.array_equal(huge.plane.normal, unit.plane.normal)
    assert np.array_equal(huge.vertices, unit.vertices)


@pytest.mark.parametrize("height", ["1", True, np.bool_(False), [1.0], 1j])
def test_a_height_that_is_not_a_number_is_refused(stance: forcedist.Stance, height: Any) -> None:
    with pytest.raises(OptionError, match="height must be a number"):
        forcedist.support_region(stance, height=height)


def test_numeric_heights_are_taken(stance: forcedist.Stance) -> None:
    for height in (1, 1.0, np.float64(1.0), np.int64(1)):
        assert forcedist.support_region(stance, height=height).plane.origin[2] == 1.0
    with pytest.raises(OptionError, match="height must be finite"):
        forcedist.support_region(stance, height=float("nan"))


@pytest.mark.parametrize("plane", ["horizontal", [0.1, 0.2, 1.0]])
def test_a_plane_beyond_the_float_range_is_refused(stance: forcedist.Stance, plane: Any) -> None:
    with pytest.raises(OptionError, match="the plane is too far from the contacts"):
        forcedist.support_region(stance, height=1e308, plane=plane)


BAD_POINTS = [None, 5, "x", [], [[]], [1.0, 2.0, 3.0, 4.0], {}, [True, False], [[1, 2], [3]],
              np.zeros((2, 2, 2)), [1 + 2j, 0], ["1", "2"]]


@pytest.mark.parametrize("query", ["contains", "outer_contains", "margin"])
@pytest.mark.parametrize("point", BAD_POINTS, ids=repr)
def test_a_bad_point_is_an_input_error(region: Region, query: str, point: Any) -> None:
    with pytest.raises(InputError, match=r"point must be plane coordinates \(2,\) or a world "
                                         r"point \(3,\)"):
        getattr(region, query)(point)


@pytest.mark.parametrize("query", ["contains", "outer_contains", "margin"])
@pytest.mark.parametrize("point", [[np.nan, 0.0], [0.0, np.inf], [[0, 0], [0, -np.inf]]], ids=repr)
def test_a_point_that_is_not_finite_is_refused(region: Region, query: str, point: Any) -> None:
    with pytest.raises(InputError, match="point must be finite"):
        getattr(region, query)(point)


def test_huge_finite_points_are_answered_without_warnings(region: Region) -> None:
    assert region.contains([1e308, 1e308]) is False
    assert region.outer_contains([1e308, -1e308]) is False
    assert region.margin([1e308, 1e308]) == pytest.approx(-np.sqrt(2) * 1e308, rel=1e-12)
    assert region.margin([1e200, 0.0], "outer") == pytest.approx(-1e200, rel=1e-12)
    assert region.margin([-1.7e308, -1.7e308]) == -np.inf  # the distance is beyond the floats
    points = np.array([[0.1, 0.2], [1e200, 1e200], [3.0, 0.0]])
    together = region.margin(points)
    one_by_one = [region.margin(p) for p in points]
    assert together.tolist() == one_by_one and together[0] > 0 > together[2]


def test_huge_world_points_on_a_tilted_plane(stance: forcedist.Stance) -> None:
    tilted = forcedist.support_region(stance, plane=[0.3, 0.2, 1.0])
    margins = tilted.margin([[1e308, -1e308, 1e308], [0.1, 0.2, 5.0]])
    assert margins[0] < -1e307 and margins[1] == pytest.approx(tilted.margin([0.1, 0.2, 5.0]))


def test_points_of_the_documented_shapes_are_taken(region: Region) -> None:
    assert isinstance(region.margin((0.1, 0.2)), float)
    assert region.margin([0.1, 0.2]) == region.margin(np.array([0.1, 0.2, 9.0]))
    assert region.margin(np.zeros((0, 2))).shape == (0,)
    assert region.contains(np.zeros((0, 3))).shape == (0,)
    assert region.contains(np.array([[0, 0], [1, 0]], dtype=np.int64)).dtype == bool


def test_a_bad_boundary_is_an_option_error(region: Region) -> None:
    with pytest.raises(OptionError, match="boundary must be 'inner' or 'outer', got 'middle'"):
        region.margin([0.0, 0.0], "middle")


@pytest.mark.parametrize("solver", [["highs"], "", "no-such-route"])
def test_a_solver_that_is_no_routes_name_is_refused(stance: forcedist.Stance,
                                                     solver: object) -> None:
    with pytest.raises(InputError, match="solver"):
        forcedist.support_region(stance, solver=solver)  # type: ignore[arg-type]
