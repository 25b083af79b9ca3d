"""Knife-edge stances: gravity-only stances a relative distance 1e-3, 1e-5, 1e-7 either side
of their stability limit, with the true verdict (issue 11).

Each *line* is a random stance (3 to 6 contacts, tilted normals, mu 0.4-0.8) whose centre
of mass moves horizontally from the contacts' centroid along a random direction:
c(s) = c0 + s L d (L the stance size).  The signed margin t(s) (the largest common
distance of the contact forces inside their friction sets, over the force sets that
balance the weight) is concave in s: the load's moment is affine in s, and the largest
t of a family of convex constraints affine in (q, t, s) is concave.  With t(0) > 0 and
t(s*) = 0, concavity makes t > 0 on [0, s*) and t < 0 beyond s*: the truth at
s = s* (1 -+ delta) is known once s* is.

s* is found by bisection on the sign of an *independent* margin, written here from the
stance format's definitions (foot frames, unit facet rows, the cone's Euclidean
distance) and solved to 1e-10 by scipy's HiGHS (pyramid) or cvxpy's Clarabel (cone),
then refined by the secant on the last bracket (t is linear there for the pyramid) to a
bracket far below 1e-7 of s*.  pycddlib's exact arithmetic is not used: its standalone
wheel has no gmp, and the high-accuracy check is what the issue allows beside it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import cvxpy as cp
import numpy as np
from scipy.optimize import linprog

from forcedist import Stance

G = 9.81
DISTANCES = (1e-3, 1e-5, 1e-7)


def frames(normals: np.ndarray) -> np.ndarray:
    """Foot frames (n, 3, 3), rows x, y, z: x = normalize(y_hat x n), y = n x x."""
    out = []
    for n in normals:
        n = n / np.linalg.norm(n)
        x = np.cross([0.0, 1.0, 0.0], n)
        if np.linalg.norm(x) < 1e-9:
            x = np.cross(n, [1.0, 0.0, 0.0])
        x /= np.linalg.norm(x)
        out.append([x, np.cross(n, x), n])
    return np.array(out)


def independent_margin(stance: Stance, friction: str) -> float:
    """The signed margin (N) from an LP/SOCP written here, to about 1e-10 of the load."""
    n = stance.n
    F = stance.load
    pos = stance.positions - stance.centroid
    w = stance.wrench.copy()
    w[3:] = w[3:] - np.cross(stance.centroid, w[:3])
    R = frames(stance.normals)
    mus = stance.mus
    G_eq = np.zeros((6, 3 * n))
    for i, r in enumerate(pos):
        G_eq[:3, 3 * i:3 * i + 3] = np.eye(3)
        G_eq[3:, 3 * i:3 * i + 3] = [[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]]
    if friction == "pyramid":
        rows, rhs = [], []
        for i in range(n):
            m = mus[i] / np.sqrt(2.0)
            for u in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                c = (u[0] * R[i, 0] + u[1] * R[i, 1] - m * R[i, 2]) / np.sqrt(1 + m * m)
                row = np.zeros(3 * n + 1)
                row[3 * i:3 * i + 3] = c / F
                row[-1] = 1.0
                rows.append(row)
                rhs.append(0.0)
        A_eq = np.hstack([G_eq / F, np.zeros((6, 1))])
        res = linprog(np.r_[np.zeros(3 * n), -1.0], A_ub=np.array(rows), b_ub=rhs, A_eq=A_eq,
                      b_eq=w / F, bounds=[(None, None)] * (3 * n + 1), method="highs",
                      options={"primal_feasibility_tolerance": 1e-10,
                               "dual_feasibility_tolerance": 1e-10})
        assert res.status == 0, res.message
        return float(-res.fun) * F
    q = cp.Variable(3 * n)
    t = cp.Variable()
    cons = [G_eq @ q / F == w / F]
    for i in range(n):
        z = R[i] @ q[3 * i:3 * i + 3] / F
        cons.append(cp.SOC(mus[i] * z[2] - np.sqrt(1 + mus[i] ** 2) * t, z[:2]))
    problem = cp.Problem(cp.Maximize(t), cons)
    problem.solve(solver="CLARABEL", tol_gap_abs=1e-11, tol_gap_rel=1e-11, tol_feas=1e-11)
    assert problem.status == "optimal", problem.status
    return float(t.value) * F


@dataclass(frozen=True)
class Line:
    """A stance whose CoM moves along c0 + s L d, and its stability limit s*."""

    seed: int
    friction: str
    positions: np.ndarray
    normals: np.ndarray
    mu: float
    mass: float
    com0: np.ndarray
    direction: np.ndarray
    length: float
    limit: float

    def at(self, s: float) -> Stance:
        return stance_at(self.positions, self.normals, self.mu, self.mass,
                         self.com0 + s * self.length * self.direction)


def stance_at(positions: np.ndarray, normals: np.ndarray, mu: float, mass: float,
              com: np.ndarray) -> Stance:
    f = np.array([0.0, 0.0, mass * G])
    return Stance.from_arrays(positions, normals, mu, np.concatenate([f, np.cross(com, f)]))


def make_line(seed: int, friction: str) -> Line:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 7))
    angles = 2 * np.pi * np.arange(n) / n + rng.uniform(-0.4, 0.4, n)
    radius = rng.uniform(0.4, 1.2, n)
    pos = np.column_stack([radius * np.cos(angles), radius * np.sin(angles),
                           rng.normal(0, 0.05, n)])
    normals = np.column_stack([rng.normal(0, 0.2, (n, 2)), np.ones(n)])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    mu = float(rng.uniform(0.4, 0.8))
    mass = float(rng.uniform(5.0, 500.0))
    com0 = np.array([*pos[:, :2].mean(axis=0), rng.uniform(0.3, 1.0)])
    phi = rng.uniform(0, 2 * np.pi)
    direction = np.array([np.cos(phi), np.sin(phi), 0.0])
    length = float(np.linalg.norm(pos - pos.mean(axis=0), axis=1).max())

    def margin(s: float) -> float:
        return independent_margin(stance_at(pos, normals, mu, mass,
                                            com0 + s * length * direction), friction)

    if margin(0.0) <= 1e-6 * mass * G:  # not stable at the centroid: try another seed
        return make_line(seed + 100_000, friction)
    lo, hi = 0.0, 0.25
    while margin(hi) > 0:
        lo, hi = hi, 2 * hi
    for _ in range(60):  # bisection on the sign
        mid = 0.5 * (lo + hi)
        if margin(mid) > 0:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-13 * hi:
            break
    t_lo, t_hi = margin(lo), margin(hi)
    limit = lo + (hi - lo) * t_lo / (t_lo - t_hi) if t_lo != t_hi else 0.5 * (lo + hi)
    return Line(seed, friction, pos, normals, mu, mass, com0, direction, length, limit)


@dataclass(frozen=True)
class Knife:
    """One knife-edge stance and its true verdict."""

    line: Line
    delta: float
    stable: bool
    stance: Stance

    @property
    def label(self) -> str:
        side = "in" if self.stable else "out"
        return f"{self.line.friction}-{self.line.seed}-{side}-{self.delta:g}"


@cache
def knife_edges(friction: str, lines: int, first_seed: int = 0) -> tuple[Knife, ...]:
    """Stances at s* (1 -+ delta) for each delta of :data:`DISTANCES`, on ``lines`` lines."""
    out = []
    for seed in range(first_seed, first_seed + lines):
        line = make_line(seed, friction)
        for delta in DISTANCES:
            for stable, s in ((True, line.limit * (1 - delta)), (False, line.limit * (1 + delta))):
                out.append(Knife(line, delta, stable, line.at(s)))
    return tuple(out)
