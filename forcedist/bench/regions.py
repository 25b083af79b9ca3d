"""The support-region benchmark (issue 12's targets), for ``forcedist bench``.

For a six-contact ASV stance, a four-contact quadruped and a four-contact ASV
walk stance with its joint-torque rows, and each friction model and route: the
median wall time of :func:`forcedist.support_region` over repeats (the
problem's declaration and first compile excluded: they are timed apart, as
``first_ms``), its solves (one per direction) and area.  Repeats are
interleaved (case after case, then again), so a slow spell of a shared
machine spreads over every row.  Beside them, on the same stances and in the
same rounds, pypoman's projection of the same pyramid problem when pypoman is
installed: it runs in a worker process (pypoman is GPL-3.0 and forcedist never
imports it), timed there around its ``project_polytope`` call alone.

The targets of issue 12: a pyramid region of a 4- or 6-contact stance in at
most 5 ms, the cone region in at most 20 ms (:data:`TARGETS_MS`, :func:`target`),
judged on the median CPU time of the process (``time.process_time``, as
``forcedist bench`` does: robust to other jobs sharing the machine); the wall
times are reported beside it.
"""

from __future__ import annotations

import importlib.util
import json
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from forcedist.bench.stances import asv_six, asv_walk_four, quadruped
from forcedist.errors import OptionError
from forcedist.model.frames import foot_frames
from forcedist.model.friction import PYRAMID, get_friction
from forcedist.model.grasp import skew
from forcedist.model.stance import Stance
from forcedist.regions import clear_cache, support_region
from forcedist.regions.polygon import area, convex_hull
from forcedist.solvers import capable_solvers

#: Issue 12's targets (ms) by problem class: pyramid (LP) and cone (SOCP) regions.
TARGETS_MS = {"LP": 5.0, "SOCP": 20.0}


def standard_stances() -> dict[str, Stance]:
    return {"asv-six": asv_six(), "quadruped": quadruped(), "asv-walk-four": asv_walk_four()}


@dataclass
class Row:
    """One line of the region benchmark (times in milliseconds: wall clock, and CPU).

    ``solve_ms`` is the last region's time inside :func:`forcedist.solvers.solve_cvxpy`.
    """

    stance: str
    contacts: int
    linear_rows: int
    friction: str
    solver: str
    problem_class: str
    first_ms: float
    median_ms: float
    min_ms: float
    median_cpu_ms: float
    solve_ms: float
    solves: int
    area_m2: float
    repeats: int
    target_ms: float | None
    met: bool | None


HEADER = (f"{'stance':<14}{'n':>3}{'friction':>20}{'solver':>10}{'solves':>8}{'area m2':>10}"
          f"{'first':>9}{'median':>9}{'min':>8}{'cpu':>8}{'solver':>8}{'target':>8}")


def format_row(row: Row) -> str:
    target = "-" if row.target_ms is None else f"{row.target_ms:g}"
    return (f"{row.stance:<14}{row.contacts:>3}{row.friction:>20}{row.solver:>10}"
            f"{row.solves:>8}{row.area_m2:>10.4f}{row.first_ms:>9.2f}{row.median_ms:>9.2f}"
            f"{row.min_ms:>8.2f}{row.median_cpu_ms:>8.2f}{row.solve_ms:>8.2f}{target:>8}")


def pyramid_polytope(stance: Stance) -> dict[str, list[Any]]:
    """The region's pyramid problem as matrices for pypoman: A x <= b, C x = d, y = E x.

    x = (F_1, ..., F_n) / |R| and the CoM's (x, y) in metres on the plane
    z = com_z; the same rows as :mod:`forcedist.regions.problem` (equation (3)
    with the load's moment M_c + c × R; the pyramid of equation (10); the
    normal-force limits and linear constraints), written out with numpy.
    """
    assert stance.body is not None
    n, com = stance.n, np.asarray(stance.body.com, dtype=float)
    R = np.asarray(stance.force)
    W = float(np.linalg.norm(R))
    Mc = np.asarray(stance.moment) - np.cross(com, R)
    C = np.zeros((6, 3 * n + 2))
    for i, r in enumerate(stance.positions):
        C[:3, 3 * i:3 * i + 3] = np.eye(3)
        C[3:, 3 * i:3 * i + 3] = skew(r)
    C[3:, -2:] = skew(R / W)[:, :2]
    d = np.concatenate([R / W, (Mc - np.cross(R, [0.0, 0.0, com[2]])) / W])
    frames = foot_frames(stance.normals)
    rows = []
    for i in range(n):
        block = PYRAMID.rows(float(stance.mus[i])) @ frames[i].T  # C_i R_i^T, world axes
        full = np.zeros((4, 3 * n + 2))
        full[:, 3 * i:3 * i + 3] = block
        rows.append(full)
    bounds = [np.zeros(4 * n)]
    limited = np.flatnonzero(np.isfinite(stance.max_normal_forces))
    if len(limited):
        lim = np.zeros((len(limited), 3 * n + 2))
        for k, j in enumerate(limited):
            lim[k, 3 * j:3 * j + 3] = stance.normals[j]
        rows.append(lim)
        bounds.append(stance.max_normal_forces[limited] / W)
    lc = stance.linear_constraints
    if lc is not None:
        rows.append(np.hstack([lc.A, np.zeros((len(lc.b), 2))]))
        bounds.append(np.asarray(lc.b) / W)
    E = np.zeros((2, 3 * n + 2))
    E[0, -2] = E[1, -1] = 1.0
    return {"E": E.tolist(), "A": np.vstack(rows).tolist(),
            "b": np.concatenate(bounds).tolist(), "C": C.tolist(), "d": d.tolist()}


#: The pypoman worker: loads problems, then times one projection per request.
_PYPOMAN_WORKER = """
import json, sys, time
import numpy as np
import pypoman
problems = {}
for line in sys.stdin:
    msg = json.loads(line)
    if "problem" in msg:
        p = {k: np.array(v, dtype=float) for k, v in msg["problem"].items()}
        problems[msg["key"]] = p
        out = {"ok": True}
    else:
        p = problems[msg["key"]]
        start = time.perf_counter()
        v = pypoman.project_polytope((p["E"], np.zeros(2)), (p["A"], p["b"]),
                                     (p["C"], p["d"]), method="bretl")
        out = {"time_s": time.perf_counter() - start, "vertices": np.array(v).tolist()}
    sys.stdout.write(json.dumps(out) + "\\n")
    sys.stdout.flush()
"""


class _Pypoman:
    """pypoman in a worker process (never imported here): load problems, time projections."""

    def __init__(self) -> None:
        self.proc = subprocess.Popen([sys.executable, "-c", _PYPOMAN_WORKER],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def ask(self, message: dict[str, Any]) -> dict[str, Any]:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(json.dumps(message) + "\n")
        self.proc.stdin.flush()
        answer: dict[str, Any] = json.loads(self.proc.stdout.readline())
        return answer

    def close(self) -> None:
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        self.proc.wait(timeout=60)


def pypoman_installed() -> bool:
    """True when pypoman can be found (it is not imported)."""
    return importlib.util.find_spec("pypoman") is not None


def _variants(frictions: Iterable[str], solvers: Sequence[str] | None
              ) -> list[tuple[str, str | None, str]]:
    """(friction, route, class) to time; route ``None``: the regions' default per stance."""
    out: list[tuple[str, str | None, str]] = []
    routes: Sequence[str | None] = solvers or [None]
    for name in frictions:
        model = get_friction(name)
        problem_class = "LP" if model.linear else "SOCP"
        capable = capable_solvers(problem_class)
        for route in routes:
            if route is None or route in capable:
                out.append((model.name, route, problem_class))
    if not out:
        raise OptionError("no friction model x installed route to benchmark")
    return out


def run(repeats: int = 20, frictions: Iterable[str] = ("pyramid", "cone"),
        solvers: Sequence[str] | None = None, stances: dict[str, Stance] | None = None,
        pypoman: bool = True, progress: Callable[[Row], None] | None = None
        ) -> tuple[list[Row], list[dict[str, Any]]]:
    """Time the regions (interleaved repeats) and, when installed, pypoman beside them.

    Parameters
    ----------
    repeats
        Timed regions per row (after a first, untimed-in-the-median one).
    frictions
        Friction model names.
    solvers
        Routes to try for every model (those that cannot take its class are
        skipped); default the regions' own route per class and contact count
        (:func:`forcedist.regions.route_for`).
    stances
        Name -> stance (with a body); default :func:`standard_stances`.
    pypoman
        Also time pypoman's projection of each stance's pyramid problem.
    progress
        Called with each row when it is done.

    Returns
    -------
    (rows, pypoman_rows)
        The forcedist rows, and per stance pypoman's median time (ms), area and
        area relative to forcedist's pyramid region (empty when not installed).
    """
    if repeats < 1:
        raise OptionError(f"repeats must be >= 1, got {repeats}")
    cases = stances or standard_stances()
    variants = _variants(frictions, solvers)
    times: dict[tuple[str, str, str | None], list[tuple[float, float]]] = {}
    first: dict[tuple[str, str, str | None], Any] = {}
    clear_cache()
    for name, stance in cases.items():
        for friction, route, _ in variants:
            start = time.perf_counter()
            region = support_region(stance, friction=friction, solver=route)
            first[(name, friction, route)] = (1e3 * (time.perf_counter() - start), region)
            times[(name, friction, route)] = []
    worker = _Pypoman() if pypoman and pypoman_installed() else None
    peer: dict[str, list[float]] = {name: [] for name in cases}
    peer_area: dict[str, float] = {}
    try:
        if worker is not None:
            for name, stance in cases.items():
                worker.ask({"key": name, "problem": pyramid_polytope(stance)})
        for _ in range(repeats):
            for name, stance in cases.items():
                for friction, route, _ in variants:
                    cpu, wall = time.process_time(), time.perf_counter()
                    region = support_region(stance, friction=friction, solver=route)
                    times[(name, friction, route)].append(
                        (1e3 * (time.perf_counter() - wall), 1e3 * (time.process_time() - cpu)))
                    first[(name, friction, route)] = (first[(name, friction, route)][0], region)
                if worker is not None:
                    answer = worker.ask({"key": name})
                    peer[name].append(1e3 * answer["time_s"])
                    hull = convex_hull(np.array(answer["vertices"]))
                    peer_area[name] = max(area(hull), 0.0)
    finally:
        if worker is not None:
            worker.close()
    rows = []
    for name, stance in cases.items():
        for friction, route, problem_class in variants:
            walls = [w for w, _ in times[(name, friction, route)]]
            cpus = [c for _, c in times[(name, friction, route)]]
            first_ms, region = first[(name, friction, route)]
            target = TARGETS_MS[problem_class] if friction in ("pyramid", "cone") else None
            cpu = statistics.median(cpus)
            row = Row(name, stance.n, 0 if stance.linear_constraints is None
                      else len(stance.linear_constraints.b), friction, region.solver,
                      problem_class,
                      first_ms, statistics.median(walls), min(walls), cpu,
                      1e3 * region.solve_time_s, region.solves, region.area, repeats, target,
                      None if target is None else cpu <= target)
            rows.append(row)
            if progress is not None:
                progress(row)
    peer_rows = []
    if worker is not None:
        for name in cases:
            ours = next((r for r in rows if r.stance == name and r.friction == "pyramid"), None)
            peer_rows.append({"stance": name, "solver": "pypoman", "friction": "pyramid",
                              "median_ms": statistics.median(peer[name]),
                              "min_ms": min(peer[name]), "area_m2": peer_area[name],
                              "area_vs_forcedist": None if ours is None
                              else peer_area[name] / ours.area_m2 - 1.0})
    return rows, peer_rows


def target(rows: Sequence[Row]) -> dict[str, Any]:
    """Issue 12's targets on the rows that have one: met, and the failing rows."""
    judged = [r for r in rows if r.target_ms is not None]
    failing = [f"{r.stance} {r.friction} {r.solver}: {r.median_cpu_ms:.2f} ms CPU > "
               f"{r.target_ms:g} ms" for r in judged if not r.met]
    return {"targets_ms": TARGETS_MS, "rows": len(judged), "met": not failing and bool(judged),
            "failing": failing}


def to_json(rows: Sequence[Row], peer_rows: Sequence[dict[str, Any]],
            meta: dict[str, Any] | None = None) -> str:
    return json.dumps({"meta": meta or {}, "rows": [asdict(r) for r in rows],
                       "pypoman": list(peer_rows), "target": target(rows)}, indent=2)

