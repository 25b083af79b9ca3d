"""Independent checks: scipy linprog models written here, analytic support polygons, nesting.

The linprog models are built from scratch in this file (their own grasp matrix and the
foot frame of READING.md's corrected R_Ci^E), in newtons, without forcedist's scaling.
"""

from __future__ import annotations

import numpy as np
import pytest
from formulations.fcases import hexapod, quadruped, unstable_quadruped
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

import forcedist
from forcedist import Stance


def _frame(e: np.ndarray) -> np.ndarray:
    """R_Ci^E of section 5 as corrected in READING.md (columns x, y, z)."""
    e = e / np.linalg.norm(e)
    s = np.hypot(e[0], e[2])
    x = np.array([e[2], 0.0, -e[0]]) / s
    y = np.array([-e[0] * e[1], s**2, -e[1] * e[2]]) / s
    return np.column_stack([x, y, e])


def _equilibrium(stance: Stance) -> tuple[np.ndarray, np.ndarray]:
    n = stance.n
    A = np.zeros((6, 3 * n))
    for i, r in enumerate(stance.positions):
        A[:3, 3 * i : 3 * i + 3] = np.eye(3)
        A[3:, 3 * i : 3 * i + 3] = [[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]]
    return A, np.asarray(stance.wrench)


def _pyramid_rows(stance: Stance) -> np.ndarray:
    """Rows of equation (10) on q: ±ζ_x - mu/√2 ζ_z <= 0, ±ζ_y - mu/√2 ζ_z <= 0."""
    n = stance.n
    rows = []
    for i, (e, mu) in enumerate(zip(stance.normals, stance.mus, strict=True)):
        RT = _frame(e).T
        m = mu / np.sqrt(2)
        for sign in (1.0, -1.0):
            for axis in (0, 1):
                row = np.zeros(3 * n)
                row[3 * i : 3 * i + 3] = sign * RT[axis] - m * RT[2]
                rows.append(row)
    return np.array(rows)


def linprog_min_max_force(stance: Stance) -> float | None:
    """min t s.t. G q = w, eq. (10), |ζ_ij| <= t: method (c) as a plain linprog."""
    n = stance.n
    A_eq, b_eq = _equilibrium(stance)
    A_eq = np.hstack([A_eq, np.zeros((6, 1))])
    fric = np.hstack([_pyramid_rows(stance), np.zeros((4 * n, 1))])
    comp = []
    for i, e in enumerate(stance.normals):
        RT = _frame(e).T
        for sign in (1.0, -1.0):
            for axis in range(3):
                row = np.zeros(3 * n + 1)
                row[3 * i : 3 * i + 3] = sign * RT[axis]
                row[-1] = -1.0
                comp.append(row)
    A_ub = np.vstack([fric, comp])
    c = np.zeros(3 * n + 1)
    c[-1] = 1.0
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(len(A_ub)), A_eq=A_eq, b_eq=b_eq,
                  bounds=[(None, None)] * (3 * n + 1), method="highs")
    return float(res.fun) if res.status == 0 else None


def linprog_feasible(stance: Stance) -> bool:
    n = stance.n
    A_eq, b_eq = _equilibrium(stance)
    A_ub = _pyramid_rows(stance)
    res = linprog(np.zeros(3 * n), A_ub=A_ub, b_ub=np.zeros(len(A_ub)), A_eq=A_eq, b_eq=b_eq,
                  bounds=[(None, None)] * (3 * n), method="highs")
    assert res.status in (0, 2), res.message
    return res.status == 0


STANCES = [quadruped(0), quadruped(1, lateral=0.3), unstable_quadruped(2), hexapod(0),
           hexapod(1, n=5), hexapod(2, com_x=2.2)]


@pytest.mark.parametrize("stance", STANCES, ids=lambda s: f"n{s.n}-{s.load:.0f}N")
def test_min_max_force_pyramid_against_linprog(stance: Stance) -> None:
    expected = linprog_min_max_force(stance)
    for solver in ("clarabel", None):  # cvxpy's route, and the default (forcedist's simplex)
        sol = forcedist.solve(stance, "min-max-force", friction="pyramid", solver=solver)
        if expected is None:
            assert sol.status == "infeasible"
        else:
            assert sol.status == "optimal"
            assert sol.objective == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("stance", STANCES, ids=lambda s: f"n{s.n}-{s.load:.0f}N")
def test_feasibility_pyramid_against_linprog(stance: Stance) -> None:
    feasible = linprog_feasible(stance)
    for route in ("highs", "clarabel"):
        sol = forcedist.solve(stance, "feasibility", friction="pyramid", solver=route)
        assert sol.status == ("optimal" if feasible else "infeasible")
        assert sol.verified == feasible


def _inside(hull: ConvexHull, p: np.ndarray) -> float:
    """Signed distance of p inside the hull (positive inside)."""
    return float(-np.max(hull.equations[:, :2] @ p + hull.equations[:, 2]))


@pytest.mark.parametrize("n", [3, 4, 6])
def test_flat_ground_support_polygon(n: int) -> None:
    """Flat ground, static load: stable iff the centre of mass projects inside the polygon."""
    rng = np.random.default_rng(n)
    angles = np.sort(rng.uniform(0, 2 * np.pi, n))
    pos = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(n)]) * rng.uniform(0.5, 1.5)
    hull = ConvexHull(pos[:, :2])
    weight = 100.0 * 9.81
    checked = 0
    for com_xy in rng.uniform(-1.6, 1.6, (16, 2)):
        d = _inside(hull, com_xy)
        if abs(d) < 1e-3:
            continue
        com = np.array([*com_xy, 0.8])
        force = np.array([0.0, 0.0, weight])
        stance = Stance.from_arrays(pos, np.tile([0.0, 0.0, 1.0], (n, 1)), 0.5,
                                    np.concatenate([force, np.cross(com, force)]))
        for friction in ("pyramid", "cone"):
            sol = forcedist.solve(stance, "feasibility", friction=friction, margin=True)
            assert sol.status == ("optimal" if d > 0 else "infeasible")
            assert (sol.extras["margin"] > 0) == (d > 0)
        checked += 1
    assert checked >= 10


@pytest.mark.parametrize("seed", range(6))
def test_pyramid_feasible_implies_cone_feasible(seed: int) -> None:
    stance = hexapod(seed, n=4 + seed % 3, tilt=0.3, lateral=0.25, com_x=0.6 * (seed % 4))
    pyramid = forcedist.solve(stance, "feasibility", friction="pyramid", margin=True)
    cone = forcedist.solve(stance, "feasibility", friction="cone", margin=True)
    if pyramid.status == "optimal":
        assert cone.status == "optimal"
    if cone.status == "infeasible":
        assert pyramid.status == "infeasible"
    # inside the pyramid, the distance to the cone is at least the distance to the pyramid's
    # planes, and the cone's margin mu F_n - ||F_t|| is sqrt(1 + mu^2) times that distance
    if pyramid.extras["margin"] > 0:
        assert cone.extras["margin"] >= pyramid.extras["margin"] - 1e-7


def test_polyhedral_inner_cone_converges_to_cone() -> None:
    """min-max-force (norm 2): inner k-facet >= cone >= outer k-facet, gap shrinking with k."""
    stance = quadruped(5, lateral=0.35, tilt=0.3)
    cone = forcedist.solve(stance, "min-max-force", friction="cone", norm=2).objective
    gaps = []
    for k in (4, 8, 16, 64):
        inner = forcedist.solve(stance, "min-max-force", friction=f"polyhedral-{k}", norm=2)
        outer = forcedist.solve(stance, "min-max-force", friction=f"polyhedral-{k}-outer", norm=2)
        assert inner.status == outer.status == "optimal"
        assert inner.objective >= cone - 1e-6 * stance.load
        assert outer.objective <= cone + 1e-6 * stance.load
        gaps.append(inner.objective - outer.objective)
    assert gaps[0] > 0
    assert gaps[-1] < gaps[1] < gaps[0]
    assert gaps[-1] < 5e-3 * cone
