"""forcedist.support_region on hand-worked stances: areas, shifts, cuts, errors, degenerate cases.

On flat ground the contacts' moments about horizontal axes come from their
normal forces alone, so (for enough friction) the region is the support
polygon moved by the load: with the CoM at height h and a horizontal
acceleration a, by h a / g; with a moment M_c about the CoM, by
(M_cy, -M_cx) / R_z (the zero-moment point must lie in the polygon).
"""

from __future__ import annotations

import numpy as np
import pytest
from regions.rcases import SQUARE, G, square

import forcedist
from forcedist import Contact, LinearConstraints, RigidBody, Stance
from forcedist.errors import (
    CapabilityError,
    GeometryError,
    InputError,
    OptionError,
    UnknownFrictionError,
)
from forcedist.regions import NoBodyError, region_columns, route_for

FRICTIONS = ["pyramid", "polyhedral-8", "polyhedral-8-outer", "cone"]
#: The polygons' vertices are LP/SOCP optima: this close (m) to the exact ones.
VERTEX_TOL = 1e-6


def _same_polygon(found: np.ndarray, expected: np.ndarray, tol: float = VERTEX_TOL) -> None:
    """Every expected vertex is found and every found vertex is on an expected edge or vertex."""
    for v in expected:
        assert np.min(np.linalg.norm(found - v, axis=1)) < tol, (v, found)
    from forcedist.regions.polygon import signed_distance

    assert np.all(np.abs(signed_distance(expected, found)) < tol)


@pytest.mark.parametrize("friction", FRICTIONS)
def test_flat_square_is_the_support_polygon(friction: str) -> None:
    region = forcedist.support_region(square(), friction=friction)
    square_xy = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    _same_polygon(region.vertices, square_xy)
    assert region.status == "ok" and region.bounded and region.converged
    assert region.area == pytest.approx(4.0, rel=1e-9)
    assert region.outer_area == pytest.approx(4.0, rel=1e-9)
    # the CoM (0.1, 0.2) is 0.8 m from the nearest edge (y = 1)
    assert region.com_margin == pytest.approx(0.8, abs=1e-7)
    assert region.contains([0.99, -0.99]) and not region.contains([1.01, 0.0])
    assert region.outer_contains([0.5, 0.5, 7.0]) and not region.outer_contains([0.0, 1.2])
    assert region.margin([3.0, 0.0]) == pytest.approx(-2.0, abs=1e-7)
    assert region.margin([2.0, 2.0], "outer") == pytest.approx(-np.sqrt(2), abs=1e-7)
    np.testing.assert_allclose(region.com, [0.1, 0.2])
    np.testing.assert_allclose(region.contacts, SQUARE[:, :2])


@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_acceleration_moves_the_region_by_h_a_over_g(friction: str) -> None:
    a, h = np.array([1.5, -1.0, 0.0]), 1.2  # |a_x| / g = 0.15 < mu / sqrt 2
    region = forcedist.support_region(square(com=(0.0, 0.0, h), acceleration=tuple(a)),
                                      friction=friction)
    shift = h * a[:2] / G
    expected = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) + shift
    _same_polygon(region.vertices, expected)
    assert region.area == pytest.approx(4.0, rel=1e-6)


def test_moment_about_the_com_moves_the_region() -> None:
    """Angular acceleration alpha_x with I_xx = 1: M_c = (alpha_x, 0, 0), shift (0, -M_cx / R_z)."""
    body = RigidBody(mass=10.0, com=np.array([0.0, 0.0, 1.0]), inertia=np.diag([1.0, 2.0, 3.0]),
                     angular_acceleration=np.array([20.0, 0.0, 0.0]))
    stance = Stance(square().contacts, body=body, mu=0.5)
    region = forcedist.support_region(stance)
    dy = -20.0 / (10.0 * G)
    _same_polygon(region.vertices, np.array([[-1, -1 + dy], [1, -1 + dy], [1, 1 + dy],
                                             [-1, 1 + dy]]))


def test_friction_models_differ_where_friction_binds() -> None:
    """a_x / g = 0.4 with mu = 0.5: beyond the pyramid's mu / sqrt 2, within the cone's mu."""
    stance = square(acceleration=(0.4 * G, 0.0, 0.0))
    pyramid = forcedist.support_region(stance, friction="pyramid")
    assert pyramid.status == "empty" and pyramid.area == 0.0 and pyramid.outer_area == 0.0
    assert not pyramid.contains([0.0, 0.0]) and pyramid.margin([0.0, 0.0]) == -np.inf
    assert pyramid.solves == 1 and np.isnan(region_columns(stance)["com_margin_m"])
    for friction in ("cone", "polyhedral-4-outer"):
        region = forcedist.support_region(stance, friction=friction)
        assert region.status == "ok" and region.area == pytest.approx(4.0, rel=1e-6)


def test_a_com_outside_its_region_has_a_negative_margin() -> None:
    """Unstable where it stands, stable elsewhere: the CoM 0.5 m past the edge x = 1."""
    stance = square(com=(1.5, 0.0, 1.0))
    region = forcedist.support_region(stance)
    assert region.status == "ok" and not region.contains(region.com)
    assert region.com_margin == pytest.approx(-0.5, abs=1e-7)
    assert forcedist.solve(stance, "feasibility").status == "infeasible"
    assert region_columns(stance)["com_margin_m"] == pytest.approx(-0.5, abs=1e-7)


def _knee_row(limit: float, lever: float) -> LinearConstraints:
    """A joint of contact 0 with axis ŷ, lever (-lever, 0, 0) to the foot: J = (0, 0, lever).

    tau = -J^T F_0 = -lever F_z0, and |tau| <= limit gives the two rows of
    ``forcedist.robots.kinematics.torque_constraints``: -J^T q <= limit, J^T q <= limit.
    """
    row = np.zeros(12)
    row[:3] = -np.array([0.0, 0.0, lever])
    return LinearConstraints(np.array([row, -row]), np.array([limit, limit]))


@pytest.mark.parametrize("friction", ["pyramid", "cone"])
@pytest.mark.parametrize("limit", ["torque", "normal"])
def test_a_torque_limit_cuts_the_corner_of_its_foot(friction: str, limit: str) -> None:
    """F_z0 <= W / 4: the CoM must keep x + y <= 1/2 (hand-worked below).

    With normal forces alone (flat ground), c = sum_i lambda_i r_i with
    lambda_i = F_zi / W on the simplex.  The least lambda_0 that puts c at
    x + y = s > 0 is s / 2 (the functional x + y is 2 at contact 0, 0 at
    contacts 1 and 3, -2 at contact 2), so lambda_0 <= 1/4 cuts the square
    along x + y = 1/2: the corner triangle of legs 1.5 goes, area 4 - 1.125.
    """
    weight = 10.0 * G
    if limit == "torque":
        stance = square(linear_constraints=_knee_row(limit=0.3 * weight / 4, lever=0.3))
    else:
        stance = square(max_normal_force=weight / 4)
    region = forcedist.support_region(stance, friction=friction)
    expected = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, -0.5], [-0.5, 1.0], [-1.0, 1.0]])
    _same_polygon(region.vertices, expected)
    assert region.area == pytest.approx(2.875, rel=1e-6)
    full = forcedist.support_region(square(), friction=friction)
    assert region.area < full.area and np.all(full.outer_contains(region.vertices))


def test_tilted_plane_scales_the_area_by_one_over_cos() -> None:
    """A static load is vertical: the region is the prism over the square cut by the plane."""
    normal = np.array([0.0, 0.3, 1.0])
    region = forcedist.support_region(square(), plane=normal, height=1.0)
    assert region.area == pytest.approx(4.0 * np.linalg.norm(normal) / normal[2], rel=1e-6)
    world = region.plane.world(region.vertices)
    np.testing.assert_allclose(world @ normal / np.linalg.norm(normal), 1.0, atol=1e-9)
    same = forcedist.support_region(square(), plane=[0.0, 0.0, 2.0])
    np.testing.assert_allclose(same.plane.axes, np.eye(3)[:2], atol=1e-15)
    assert same.area == pytest.approx(4.0, rel=1e-9)


def test_height_matters_only_under_horizontal_loads() -> None:
    stance = square(com=(0.0, 0.0, 1.0), acceleration=(1.0, 0.0, 0.0))
    low = forcedist.support_region(stance, height=0.5)
    assert low.vertices[:, 0].max() == pytest.approx(1.0 + 0.5 / G, abs=VERTEX_TOL)
    assert low.plane.origin[2] == 0.5 and low.com[0] == pytest.approx(0.0)


def test_two_feet_give_a_segment() -> None:
    contacts = (Contact("a", [1.0, 0.0, 0.0], [0, 0, 1]), Contact("b", [-1.0, 0.0, 0.0], [0, 0, 1]))
    body = RigidBody(mass=5.0, com=np.array([0.0, 0.0, 0.5]), inertia=np.eye(3))
    region = forcedist.support_region(Stance(contacts, body=body, mu=0.6))
    assert region.status == "degenerate" and region.converged and region.area == 0.0
    _same_polygon(region.vertices, np.array([[-1.0, 0.0], [1.0, 0.0]]))
    assert region.contains([0.3, 0.0]) and not region.contains([0.3, 0.01])
    assert region.outer_area < 1e-8


def test_force_closure_is_unbounded() -> None:
    """Four feet pinching a body from four sides, mu = 1: any CoM can be held."""
    pos = [[1, 0, 0], [-1, 0, 0], [0, 1, 0.3], [0, -1, -0.3]]
    normals = [[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0]]
    contacts = tuple(Contact(f"c{i}", p, q) for i, (p, q) in enumerate(zip(pos, normals,
                                                                           strict=True)))
    body = RigidBody(mass=1.0, com=np.zeros(3), inertia=np.eye(3))
    region = forcedist.support_region(Stance(contacts, body=body, mu=1.0))
    assert not region.bounded and region.status == "unbounded"
    assert region.area == np.inf and region.outer_area == np.inf
    assert region.contains([40.0, -60.0]) and region.to_dict()["area_m2"] is None


def test_wrench_only_stance_has_no_region() -> None:
    stance = Stance.from_arrays(np.eye(3), [[0, 0, 1]] * 3, 0.5, [0, 0, 10.0, 1.0, -1.0, 0])
    with pytest.raises(NoBodyError, match="no body") as info:
        forcedist.support_region(stance)
    assert isinstance(info.value, InputError)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"tol": 0.0}, OptionError, "tol must be"),
        ({"tol": "big"}, OptionError, "tol must be"),
        ({"max_solves": 2}, OptionError, "max_solves"),
        ({"plane": "vertical"}, OptionError, "plane must be"),
        ({"plane": [0.0, 0.0, 0.0]}, OptionError, "non-zero normal"),
        ({"plane": [1.0, 0.0, 0.0]}, GeometryError, "lies in the region's plane"),
        ({"height": float("nan")}, OptionError, "height must be finite"),
        ({"friction": "triangle"}, UnknownFrictionError, "unknown friction model"),
        ({"friction": "cone", "solver": "highs"}, CapabilityError, "cannot solve SOCP"),
    ],
)
def test_bad_options_raise_input_errors(kwargs: dict, error: type, message: str) -> None:
    with pytest.raises(error, match=message):
        forcedist.support_region(square(), **kwargs)


def test_free_fall_has_no_region() -> None:
    with pytest.raises(GeometryError, match="no force part"):
        forcedist.support_region(square(acceleration=(0.0, 0.0, -G)))


def test_counts_times_routes_and_columns() -> None:
    forcedist.regions.clear_cache()
    first = forcedist.support_region(square(), friction="cone")
    again = forcedist.support_region(square(), friction="cone")
    assert first.build_time_s > 0 and again.build_time_s == 0.0
    assert again.solver == "native:clarabel" and again.solves >= 4
    assert again.time_s >= again.solve_time_s
    assert forcedist.support_region(square()).solver == route_for("LP", 4) == "native:simplex"
    assert route_for("LP", 17) == "native:clarabel" == route_for("SOCP", 64)
    for route in ("highs", "clarabel", "native:highs", "scipy:highs"):  # cvxpy and native routes
        other = forcedist.support_region(square(), solver=route)
        assert other.solver == route and other.area == pytest.approx(4.0, rel=1e-8)
    row = region_columns(square(), "pyramid")
    assert row["region_area_m2"] == pytest.approx(4.0) and row["com_margin_m"] == pytest.approx(0.8)
    assert set(row) == {"region_status", "region_area_m2", "region_outer_area_m2",
                        "com_margin_m", "region_solves", "region_time_s", "region_converged"}
    data = first.to_dict()
    assert data["status"] == "ok" and len(data["vertices"]) == len(first.vertices)


def test_max_solves_stops_unconverged(caplog: pytest.LogCaptureFixture) -> None:
    from regions.rcases import hexapod

    region = forcedist.support_region(hexapod(), friction="cone", max_solves=5)
    assert region.solves == 5 and not region.converged
    assert "stopped after 5 solves" in caplog.text


def test_a_default_route_s_inaccurate_directions_are_solved_again(monkeypatch) -> None:
    """A default route that answers every direction ``inaccurate`` (its points kept only
    as a lie's bait): the reliable route solves each again, and the region is exact."""
    from forcedist.regions import problem
    from forcedist.solvers import RawOutcome, Route, registered
    from forcedist.solvers.cvxpy_ import cvxpy_backend

    real = cvxpy_backend("CLARABEL")

    def shaky(prob, settings):  # the right answer, called inaccurate
        raw = real(prob, settings)
        return RawOutcome("inaccurate", "fake inaccurate", raw.gap, "fake")

    fake = Route("fake:shaky", frozenset({"LP"}), shaky, "cvxpy:clarabel", modules=("cvxpy",))
    with registered(fake):
        monkeypatch.setitem(problem.ROUTES, "LP", ((np.inf, "fake:shaky"),))
        region = forcedist.support_region(square())
        assert region.solver == "fake:shaky" and region.fallbacks == region.solves // 2
        assert region.inaccurate == 0 and region.area == pytest.approx(4.0, rel=1e-9)
        asked = forcedist.support_region(square(), solver="fake:shaky")  # asked: kept as is
        assert asked.fallbacks == 0 and asked.inaccurate == asked.solves


@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_a_region_does_not_depend_on_the_regions_before_it(friction: str) -> None:
    """A stance's polygon, computed again after another stance's of the same structure
    (the native sessions warm from it), is the same to the last bit: each region's
    solves start cold (a report rendered twice draws the same figures)."""
    from regions.rcases import hexapod

    first, second = hexapod(11), hexapod(12)
    alone = forcedist.support_region(second, friction=friction)
    forcedist.support_region(first, friction=friction)
    again = forcedist.support_region(second, friction=friction)
    np.testing.assert_array_equal(again.vertices, alone.vertices)
    np.testing.assert_array_equal(again.outer, alone.outer)
    np.testing.assert_array_equal(again.offsets, alone.offsets)
    assert again.area == alone.area and again.solves == alone.solves
