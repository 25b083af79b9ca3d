"""An independent projection of the support region: support functions in many directions.

Written from the definition with numpy alone, sharing no code with
``forcedist.regions`` (nor cvxpy): the variables are the forces over |R| and
the CoM's (x, y) in metres on the horizontal plane z = h; the rows are

    sum_i F_i = R,   sum_i r_i × F_i + [R]× (x, y, h) = M_c      (M = M_c + c × R)

plus friction (k-facet pyramids from their own foot frames, or the cone),
normal-force limits and linear constraints.  The support function h(d) in
each of ``count`` evenly spaced directions is an LP (HiGHS through highspy,
re-solved with a new cost) or an SOCP (Clarabel's own API).  The inner
polygon is the hull of the optimal points, the outer one the intersection of
the supporting half-planes: the true region's area lies between their areas.
"""

from __future__ import annotations

from dataclasses import dataclass

import clarabel
import highspy
import numpy as np
import scipy.sparse as sps
from numpy.typing import NDArray
from scipy.spatial import ConvexHull

from forcedist import Stance


def frames(normals: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                   NDArray[np.float64]]:
    """Foot frame axes per contact: t1 = unit(ŷ × n) (n × x̂ if n ∥ ŷ), t2 = n × t1, n."""
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    t1 = np.cross([0.0, 1.0, 0.0], n)
    small = np.linalg.norm(t1, axis=1) < 1e-9
    t1[small] = np.cross(n[small], [1.0, 0.0, 0.0])
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(n, t1), n


def skew(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


@dataclass
class RegionLP:
    """Rows over x = (F_1/|R|, ..., F_n/|R|, cx, cy)."""

    A_eq: NDArray[np.float64]
    b_eq: NDArray[np.float64]
    A_ub: NDArray[np.float64]
    b_ub: NDArray[np.float64]
    cones: list[NDArray[np.float64]]  # per contact (3, 3n+2): rows mu n, t1, t2 (cone model)


def region_rows(stance: Stance, friction: str, height: float | None = None) -> RegionLP:
    """The rows of the support problem for ``friction`` (pyramid, polyhedral-K[-outer], cone)."""
    assert stance.body is not None
    n, com = stance.n, np.asarray(stance.body.com)
    R = np.asarray(stance.wrench[:3])
    Mc = np.asarray(stance.wrench[3:]) - np.cross(com, R)
    W = float(np.linalg.norm(R))
    h = com[2] if height is None else height
    ncol = 3 * n + 2
    A_eq = np.zeros((6, ncol))
    for i, r in enumerate(stance.positions):
        A_eq[:3, 3 * i:3 * i + 3] = np.eye(3)
        A_eq[3:, 3 * i:3 * i + 3] = skew(r)
    A_eq[3:, -2:] = skew(R / W)[:, :2]
    b_eq = np.concatenate([R / W, (Mc - skew(R) @ np.array([0.0, 0.0, h])) / W])
    t1, t2, nn = frames(stance.normals)
    mus = stance.mus
    rows, rhs, cones = [], [], []
    if friction == "cone":
        for i in range(n):
            block = np.zeros((3, ncol))
            block[:, 3 * i:3 * i + 3] = np.vstack([mus[i] * nn[i], t1[i], t2[i]])
            cones.append(block)
    else:
        k = 4 if friction == "pyramid" else int(friction.split("-")[1])
        factor = 1.0 if friction.endswith("-outer") else np.cos(np.pi / k)
        for i in range(n):
            for j in range(k):
                theta = 2 * np.pi * j / k
                row = np.zeros(ncol)
                row[3 * i:3 * i + 3] = (np.cos(theta) * t1[i] + np.sin(theta) * t2[i]
                                        - factor * mus[i] * nn[i])
                rows.append(row)
                rhs.append(0.0)
    for i, fmax in enumerate(stance.max_normal_forces):
        if np.isfinite(fmax):
            row = np.zeros(ncol)
            row[3 * i:3 * i + 3] = nn[i]
            rows.append(row)
            rhs.append(fmax / W)
    lc = stance.linear_constraints
    if lc is not None:
        for a, b in zip(lc.A, lc.b, strict=True):
            rows.append(np.concatenate([a, [0.0, 0.0]]))
            rhs.append(b / W)
    A_ub = np.array(rows).reshape(-1, ncol)
    return RegionLP(A_eq, b_eq, A_ub, np.array(rhs), cones)


def directions(count: int) -> NDArray[np.float64]:
    theta = 2 * np.pi * np.arange(count) / count
    return np.column_stack([np.cos(theta), np.sin(theta)])


def _lp_support(data: RegionLP, dirs: NDArray[np.float64]) -> NDArray[np.float64] | None:
    ncol = data.A_eq.shape[1]
    A = sps.csc_matrix(np.vstack([data.A_eq, data.A_ub]))
    inf = highspy.kHighsInf
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = ncol, A.shape[0]
    lp.col_cost_ = np.zeros(ncol)
    lp.col_lower_, lp.col_upper_ = np.full(ncol, -inf), np.full(ncol, inf)
    lp.row_lower_ = np.concatenate([data.b_eq, np.full(len(data.b_ub), -inf)])
    lp.row_upper_ = np.concatenate([data.b_eq, data.b_ub])
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = A.indptr, A.indices, A.data
    solver = highspy.Highs()
    solver.setOptionValue("output_flag", False)
    solver.passModel(lp)
    solver.changeObjectiveSense(highspy.ObjSense.kMaximize)
    points = np.zeros((len(dirs), 2))
    for k, d in enumerate(dirs):
        solver.changeColsCost(2, np.array([ncol - 2, ncol - 1], dtype=np.int32), d)
        solver.run()
        status = solver.getModelStatus()
        if status == highspy.HighsModelStatus.kInfeasible:
            return None
        assert status == highspy.HighsModelStatus.kOptimal, solver.modelStatusToString(status)
        points[k] = np.asarray(solver.getSolution().col_value)[-2:]
    return points


def _cone_support(data: RegionLP, dirs: NDArray[np.float64]) -> NDArray[np.float64] | None:
    ncol = data.A_eq.shape[1]
    blocks = [data.A_eq, data.A_ub] + [-c for c in data.cones]
    A = sps.csc_matrix(np.vstack(blocks))
    b = np.concatenate([data.b_eq, data.b_ub, np.zeros(3 * len(data.cones))])
    cones = [clarabel.ZeroConeT(len(data.b_eq))]
    if len(data.b_ub):
        cones.append(clarabel.NonnegativeConeT(len(data.b_ub)))
    cones += [clarabel.SecondOrderConeT(3) for _ in data.cones]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-10
    P = sps.csc_matrix((ncol, ncol))
    points = np.zeros((len(dirs), 2))
    for k, d in enumerate(dirs):
        q = np.zeros(ncol)
        q[-2:] = -d
        solution = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
        status = str(solution.status)
        if "Infeasible" in status:
            return None
        assert "Solved" in status, status
        points[k] = np.asarray(solution.x)[-2:]
    return points


@dataclass
class IndependentRegion:
    """The independent projection: points, support values and the two areas (m^2)."""

    points: NDArray[np.float64]
    offsets: NDArray[np.float64]
    inner_area: float
    outer_area: float


def independent_region(stance: Stance, friction: str, count: int = 720) -> IndependentRegion | None:
    """Support functions in ``count`` directions; ``None`` when the region is empty."""
    data = region_rows(stance, friction)
    dirs = directions(count)
    points = (_cone_support if friction == "cone" else _lp_support)(data, dirs)
    if points is None:
        return None
    offsets = np.einsum("ij,ij->i", dirs, points)
    inner = ConvexHull(points).volume
    nxt = np.roll(np.arange(count), -1)
    outer = []
    for a, b in zip(range(count), nxt, strict=True):
        outer.append(np.linalg.solve(np.vstack([dirs[a], dirs[b]]),
                                     [offsets[a], offsets[b]]))
    o = np.array(outer)
    outer_area = 0.5 * abs(np.dot(o[:, 0], np.roll(o[:, 1], -1))
                           - np.dot(o[:, 1], np.roll(o[:, 0], -1)))
    return IndependentRegion(points, offsets, float(inner), float(outer_area))
