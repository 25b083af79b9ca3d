"""``forcedist bench``: forcedist's solve against the floor, the cvxpy route and the peers.

For each case (a stance, a formulation, a friction model, options), on perturbed
copies of the stance, in interleaved rounds (:mod:`forcedist.bench.timing`):

- ``native``: :func:`forcedist.solve` on the default route, verification and
  certification included;
- ``cvxpy``: the same through cvxpy's interface to the same back-end;
- the *floor*: each back-end called directly on prebuilt matrices
  (:mod:`forcedist.bench.floor`); the fastest is the floor.  forcedist's own
  simplex is one of them; where it is the floor, the fastest third-party
  back-end is timed with ``native`` too and the LP targets are also given
  against it (marked ``third-party``);
- ``many``: :func:`forcedist.solve_many` on all the copies, per stance; for LP (c)
  also over :data:`SCALE` fresh copies (:func:`many_at_scale`), on the kernel's
  threads and on one, which the solve_many target reads;
- ``hpp``: hpp-centroidal-dynamics' ``setNewContacts`` plus
  ``computeEquilibriumRobustness`` on the same (gravity-only) stances, for the
  stability verdict, when the optional peer is installed.  It runs in a subprocess
  (its wheel needs its own library path), and :func:`forcedist.solve` runs there
  too, interleaved with it stance by stance: the verdict target compares those two.

What is compared is interleaved, pair by pair (:func:`bench_case`): first the
back-ends' direct calls among themselves, which names the floor; then
``native`` with the floor's call (and with the same back-end's, where the
target asks for it); then ``native`` with the cvxpy route.  An earlier version
interleaved all of them in one loop: the cvxpy route and the other back-ends
(HiGHS, Clarabel, PIQP) between two native solves left ``native`` with cold
caches and not the floor's small C call (LP (c): native 314 us against 78 us
for DAQP; in a loop with DAQP's call alone 138 against 47 us, and 214 against
80 us with the cvxpy route between them; all three measured).

The issue's targets are judged on ratios measured in the same run
(:func:`targets`); absolute figures depend on the machine and its load.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

import forcedist
from forcedist.bench.floor import daqp_tuned, direct_calls, instances
from forcedist.bench.stances import asv_six, perturbed, quadruped
from forcedist.bench.timing import interleave, median_of_passes
from forcedist.formulations.base import get_formulation
from forcedist.model.friction import get_friction
from forcedist.model.stance import Stance

#: cvxpy's route to the back-end behind each native route.
CVXPY_OF = {"native:daqp": "daqp", "native:highs": "highs", "native:clarabel": "clarabel",
            "native:piqp": "piqp", "native:proxqp": "proxqp", "native:osqp": "osqp",
            "native:quadprog": "qpsolvers:quadprog"}


@dataclass(frozen=True)
class Case:
    """One benchmark case."""

    label: str
    stance: str
    method: str
    friction: str
    options: tuple[tuple[str, Any], ...] = ()
    peer: bool = False

    @property
    def opts(self) -> dict[str, Any]:
        return dict(self.options)


CASES: tuple[Case, ...] = (
    Case("LP (c)", "asv-six", "min-max-force", "pyramid",
         (("norm", "inf"), ("tie_break", False))),
    Case("LP (c) + tie-break", "asv-six", "min-max-force", "pyramid",
         (("norm", "inf"), ("tie_break", True))),
    Case("verdict (e), 6 feet", "asv-six", "feasibility", "pyramid", (("tie_break", False),),
         peer=True),
    Case("verdict (e), 4 feet", "quadruped", "feasibility", "pyramid", (("tie_break", False),),
         peer=True),
    Case("verdict (e), cone", "asv-six", "feasibility", "cone", (("tie_break", False),)),
    Case("QP min-norm-friction", "asv-six", "min-norm-friction", "pyramid"),
    Case("SOCP min-max-force, cone", "asv-six", "min-max-force", "cone",
         (("tie_break", False),)),
)


def gravity_only(stance: Stance) -> Stance:
    """The stance's contacts under gravity alone at its CoM (what hpp's robustness takes)."""
    f = np.array([0.0, 0.0, stance.load])
    com = stance.centroid + np.array([0.05, 0.03, 1.0])
    return Stance.from_arrays(stance.positions, stance.normals, stance.mus, np.concatenate(
        [f, np.cross(com, f)]))


def base_stance(name: str) -> Stance:
    return {"asv-six": asv_six, "quadruped": quadruped}[name]()


#: Stances in the batch of the solve_many target (:func:`many_at_scale`): a planner's
#: foothold check or a study chunk, where a batch's fixed cost (some 0.6 ms: the stances
#: stacked, the parameters, verification and records, one numpy call each) is spread thin.
SCALE = 2000


#: forcedist's own back-ends among the direct calls (:data:`forcedist.bench.floor.DIRECT`).
OWN = frozenset({"simplex"})


@dataclass
class Row:
    """One case's medians (microseconds) and ratios."""

    label: str
    stance: str
    contacts: int
    method: str
    friction: str
    problem_class: str
    route: str
    native_us: float
    cvxpy_us: float | None
    floor_us: float
    floor_backend: str
    same_backend_us: float | None
    many_us: float
    hpp_us: float | None
    direct_us: dict[str, float] = field(default_factory=dict)
    statuses: dict[str, int] = field(default_factory=dict)
    stances: int = 0
    #: The fastest third-party back-end's direct call, timed in the same rounds as
    #: native, where the floor is forcedist's own simplex (``None`` otherwise).
    third_us: float | None = None
    third_backend: str | None = None
    #: forcedist.solve's median timed with hpp, stance by stance in hpp's process.
    native_hpp_us: float | None = None
    #: forcedist.solve_many's per stance and hpp's loop's, pass by pass in hpp's process.
    many_hpp_us: float | None = None
    hpp_pass_us: float | None = None
    #: DAQP's direct call with the settings forcedist's session passes for the structure
    #: (:func:`forcedist.solvers.native.daqp_.structure_settings`), where the route is DAQP.
    tuned_us: float | None = None
    #: solve_many over :data:`SCALE` stances (:func:`many_at_scale`), where measured.
    scale: dict[str, float] | None = None

    @property
    def third_ratio(self) -> float | None:
        return None if not self.third_us else self.native_us / self.third_us

    @property
    def many_third_ratio(self) -> float | None:
        return None if not self.third_us else self.many_us / self.third_us

    @property
    def native_ratio(self) -> float:
        return self.native_us / self.floor_us

    @property
    def same_ratio(self) -> float | None:
        return None if not self.same_backend_us else self.native_us / self.same_backend_us

    @property
    def many_ratio(self) -> float:
        return self.many_us / self.floor_us


def bench_case(case: Case, count: int, rounds: int, use_hpp: bool = True,
               scale: int = SCALE) -> Row:
    """Time one case on ``count`` perturbed copies of its stance (see the module docstring);
    LP (c)'s solve_many also over ``scale`` fresh copies (:func:`many_at_scale`)."""
    base = base_stance(case.stance)
    stances = perturbed(base, count, seed=base.n)
    if case.peer:
        stances = [gravity_only(s) for s in stances]
    opts = case.opts
    formulation = get_formulation(case.method)
    problem_class = formulation.problem_class_for(get_friction(case.friction), **opts)
    first = forcedist.solve(stances[0], case.method, friction=case.friction, **opts)
    route = first.solver or ""
    items = instances(stances, case.method, case.friction, **opts)
    direct = direct_calls(items, problem_class)
    index = {id(s): i for i, s in enumerate(stances)}

    def native(s: Stance) -> Any:
        return forcedist.solve(s, case.method, friction=case.friction, **opts)

    calls = {name: _indexed(call, index) for name, call in direct.items()}
    # the back-ends among themselves: which is the floor
    direct_us = {k: 1e6 * v for k, v in interleave(calls, stances, rounds=rounds).items()}
    floor_backend = min(direct_us, key=direct_us.__getitem__)
    backend = route.split(":", 1)[1] if route.startswith("native:") else ""
    # native against the floor's call (and the same back-end's, where it differs)
    pair: dict[str, Callable[[Any], Any]] = {"native": native, "floor": calls[floor_backend]}
    if backend in calls and backend != floor_backend:
        pair["same"] = calls[backend]
    third = min((k for k in direct_us if k not in OWN), key=direct_us.__getitem__,
                default=None)
    if floor_backend in OWN and third is not None:
        pair["third"] = calls[third]
    if backend == "daqp" and "daqp" in calls:  # DAQP with the session's settings too
        pair["tuned"] = _indexed(daqp_tuned(items), index)
    medians = interleave(pair, stances, rounds=rounds)
    floor_us = 1e6 * medians["floor"]
    same_us = (1e6 * medians["same"] if "same" in medians
               else floor_us if backend == floor_backend else None)
    cvxpy_us = None
    cvxpy_route = CVXPY_OF.get(route)
    if cvxpy_route:
        def via_cvxpy(s: Stance) -> Any:
            return forcedist.solve(s, case.method, friction=case.friction, solver=cvxpy_route,
                                   **opts)

        cvxpy_us = 1e6 * interleave({"native": native, "cvxpy": via_cvxpy}, stances,
                                    rounds=rounds)["cvxpy"]
    many = median_of_passes(lambda: forcedist.solve_many(stances, case.method,
                                                         friction=case.friction, **opts),
                            passes=rounds) / count
    hpp_us = native_hpp_us = many_hpp_us = hpp_pass_us = None
    if case.peer and use_hpp:
        hpp = hpp_times(stances, rounds, case.method, case.friction, opts)
        if hpp is not None:
            hpp_us = 1e6 * hpp[0]
            native_hpp_us, many_hpp_us, hpp_pass_us = (None if v is None else 1e6 * v
                                                       for v in hpp[1:])
    at_scale = (many_at_scale(case, floor_backend, scale, rounds)
                if case.label == "LP (c)" and scale > 0 else None)
    statuses: dict[str, int] = {}
    for s in stances:
        status = native(s).status
        statuses[status] = statuses.get(status, 0) + 1
    return Row(case.label, case.stance, base.n, case.method, case.friction, problem_class,
               route, 1e6 * medians["native"], cvxpy_us, floor_us, floor_backend, same_us,
               1e6 * many, hpp_us, direct_us, statuses, count,
               1e6 * medians["third"] if "third" in medians else None,
               third if "third" in medians else None, native_hpp_us, many_hpp_us,
               hpp_pass_us, 1e6 * medians["tuned"] if "tuned" in medians else None,
               at_scale)


def _indexed(call: Callable[[int], Any], index: dict[int, int]) -> Callable[[Any], Any]:
    """A direct call on item i, as a call on the stance whose item it is."""
    return lambda s: call(index[id(s)])


# ----- the peer ----------------------------------------------------------------
_HPP_TIMER = r"""
import json, sys, time, statistics
import numpy as np
import hpp_centroidal_dynamics as hpp
cases, rounds, method, friction, options = json.load(sys.stdin)
try:  # forcedist in the same process, timed in the same rounds
    import forcedist
    stances = [forcedist.Stance.from_dict(c["stance"]) for c in cases]
    for s in stances[:3]:
        forcedist.solve(s, method, friction=friction, **options)
except Exception:  # noqa: BLE001 - then hpp alone, and the caller says so
    stances = None
eq = hpp.Equilibrium("bench", cases[0]["mass"], 4, hpp.SolverLP.SOLVER_LP_QPOASES)
prepared = [(np.array(c["positions"]), np.array(c["normals"]), c["mu"], np.array(c["com"]))
            for c in cases]
algorithm = hpp.EquilibriumAlgorithm.EQUILIBRIUM_ALGORITHM_DLP
times, ours = [], []
for _ in range(rounds):
    for k, (P, N, mu, com) in enumerate(prepared):
        start = time.perf_counter()
        eq.setNewContacts(P, N, mu, algorithm)
        eq.computeEquilibriumRobustness(com)
        times.append(time.perf_counter() - start)
        if stances is not None:
            start = time.perf_counter()
            forcedist.solve(stances[k], method, friction=friction, **options)
            ours.append(time.perf_counter() - start)
many = []  # solve_many on the whole list, pass by pass with hpp's loop over it
for _ in range(rounds if stances is not None else 0):
    start = time.perf_counter()
    for P, N, mu, com in prepared:
        eq.setNewContacts(P, N, mu, algorithm)
        eq.computeEquilibriumRobustness(com)
    theirs = time.perf_counter() - start
    start = time.perf_counter()
    forcedist.solve_many(stances, method, friction=friction, **options)
    many.append((time.perf_counter() - start, theirs))
json.dump([statistics.median(times), statistics.median(ours) if ours else None,
           statistics.median(m for m, _ in many) / len(cases) if many else None,
           statistics.median(t for _, t in many) / len(cases) if many else None], sys.stdout)
"""


def hpp_available() -> bool:
    return _hpp_lib() is not None


def _hpp_lib() -> str | None:
    from pathlib import Path

    if importlib.util.find_spec("hpp_centroidal_dynamics") is None:
        return None
    for root in map(Path, sys.path):
        lib = root / "cmeel.prefix" / "lib"
        if lib.is_dir() and any(lib.glob("libhpp-centroidal-dynamics*")):
            return str(lib)
    return None


def hpp_times(stances: Sequence[Stance], rounds: int, method: str = "feasibility",
              friction: str = "pyramid", options: dict[str, Any] | None = None
              ) -> tuple[float, float | None, float | None, float | None] | None:
    """Seconds per stance, in one process (hpp needs its own library path, so a
    subprocess): hpp's median for setNewContacts + computeEquilibriumRobustness and
    forcedist.solve's (``method``, ``friction``, ``options``) on the same stances,
    interleaved stance by stance; then forcedist.solve_many's on the whole list and hpp's
    loop over it, pass by pass (medians of the passes).  ``None`` for forcedist's where
    it could not run there, ``None`` altogether where hpp cannot."""
    import os

    lib = _hpp_lib()
    if lib is None:
        return None
    cases = []
    for s in stances:
        f = s.force
        com = np.cross(f, s.moment) / float(f @ f)
        com[2] = 0.0
        cases.append({"positions": s.positions.tolist(), "normals": s.normals.tolist(),
                      "mu": float(s.mus[0]), "mass": float(f[2] / 9.81), "com": com.tolist(),
                      "stance": s.to_dict()})
    env = dict(os.environ, LD_LIBRARY_PATH=f"{lib}:{os.environ.get('LD_LIBRARY_PATH', '')}")
    payload = json.dumps([cases, rounds, method, friction, options or {}])
    done = subprocess.run([sys.executable, "-c", _HPP_TIMER], input=payload,
                          capture_output=True, text=True, env=env, timeout=600, check=False)
    if done.returncode != 0:
        return None
    theirs, ours, many, passes = json.loads(done.stdout)
    return (float(theirs), None if ours is None else float(ours),
            None if many is None else float(many), None if passes is None else float(passes))


# ----- certificate cost and the closed forms ----------------------------------------
def certificate_share(count: int = 200) -> dict[str, float]:
    """The certificate check's time against a native solve of LP (c) (issue 11: <= 20 %),
    and the verification's (issue 10: at most 10 us on six contacts), interleaved.

    The share's check runs as a solve's does, on data the solve has just written in
    place (here: each stance's copied into one kept set of arrays just before it);
    ``certificate_cold_us`` is the same check on each stance's own arrays, 200 of them
    (10 KB of A each), read from beyond the core's caches."""
    from forcedist.bench.floor import instances as _instances
    from forcedist.solvers.native.certify import certify_optimal
    from forcedist.solvers.native.compiler import ConicData, Dims

    stances = perturbed(asv_six(), count, seed=11)
    opts: dict[str, Any] = {"norm": "inf", "tie_break": False}
    items = _instances(stances, "min-max-force", "pyramid", **opts)
    import daqp

    pairs = []
    for it in items:
        dims = Dims(it.zero, it.nonneg, it.soc)
        # C-ordered, as the native path keeps it (the floor's F-ordered copy is DAQP's)
        data = ConicData(it.P, it.c, 0.0, it.A, it.b, dims,
                         dense=np.ascontiguousarray(it.dense))
        lower = np.concatenate([it.b[: it.zero], np.full(it.nonneg, -1e20)])
        sense = np.zeros(it.zero + it.nonneg, dtype=np.int32)
        sense[: it.zero] = 5
        x, _, _, info = daqp.solve(None, it.c, it.dense, it.b, lower, sense, primal_tol=1e-9)
        pairs.append((data, np.asarray(x), np.asarray(info["lam"])))
    from forcedist.model.friction import PYRAMID
    from forcedist.model.solution import verify

    answers = [(s, forcedist.solve(s, "min-max-force", **opts).forces) for s in stances]
    timing_items: list[Any] = list(zip(pairs, stances, answers, strict=True))
    timed = interleave({"certify": lambda it: certify_optimal(*it[0]),
                        "solve": lambda it: forcedist.solve(it[1], "min-max-force", **opts),
                        "verify": lambda it: verify(it[2][0], it[2][1], PYRAMID)},
                       timing_items, rounds=3)
    # in place, as a solve certifies: each stance's data written into one kept set of
    # arrays (what the compiled gather does) just before the check reads it
    kept = pairs[0][0]
    kept = ConicData(kept.P, kept.c.copy(), 0.0, kept.A, kept.b.copy(), kept.dims,
                     dense=kept.dense.copy() if kept.dense is not None else None)
    in_place, solves = [], []
    clock = time.perf_counter
    for _ in range(3):
        for (data, x, y), stance, _ in timing_items:
            start = clock()
            forcedist.solve(stance, "min-max-force", **opts)
            solved = clock()
            assert kept.dense is not None and data.dense is not None
            np.copyto(kept.dense, data.dense)
            np.copyto(kept.b, data.b)
            np.copyto(kept.c, data.c)
            written = clock()
            certify_optimal(kept, x, y)
            in_place.append(clock() - written)
            solves.append(solved - start)
    cert, solve = float(np.median(in_place)), float(np.median(solves))
    return {"certificate_us": 1e6 * cert, "native_solve_us": 1e6 * solve,
            "share": cert / solve, "verification_us": 1e6 * timed["verify"],
            "certificate_cold_us": 1e6 * timed["certify"],
            "cold_share": timed["certify"] / timed["solve"]}


def closed_forms(count: int = 100_000) -> dict[str, dict[str, float]]:
    """solve_many of the closed forms per stance against one numpy pinv of the same G."""
    from forcedist.model.grasp import grasp_matrix

    base = asv_six()
    rng = np.random.default_rng(0)
    pos = base.positions[None] + rng.normal(0, 0.02, (count, base.n, 3))
    nor = base.normals[None] + rng.normal(0, 0.03, (count, base.n, 3))
    w = np.asarray(base.wrench)[None] * (1 + rng.normal(0, 0.02, (count, 6)))
    batch = forcedist.StanceBatch.from_arrays(pos, nor, base.mus, w)
    G = grasp_matrix(base.positions, origin=base.centroid)
    pinv = median_of_passes(lambda: [np.linalg.pinv(G) for _ in range(2000)], 3) / 2000
    out = {}
    for method in ("pseudo-inverse", "equilibrating", "variable-compliance"):
        fresh = forcedist.StanceBatch.from_arrays(pos, nor, base.mus, w)
        forcedist.solve_many(batch, method)  # warm-up
        start = time.perf_counter()
        sols = forcedist.solve_many(fresh, method)
        per = (time.perf_counter() - start) / count
        out[method] = {"per_stance_us": 1e6 * per, "pinv_us": 1e6 * pinv,
                       "ratio": per / pinv, "optimal": float(np.mean(sols.status == "optimal"))}
    return out


# ----- targets and output ------------------------------------------------------------
def many_at_scale(case: Case, floor_backend: str, count: int = SCALE, rounds: int = 3
                  ) -> dict[str, float]:
    """solve_many per stance over ``count`` fresh perturbed stances, on the kernel's threads
    (:func:`forcedist.kernel.threads`) and on one, pass by pass interleaved with a pass of
    the floor's direct call over 60 of the stances' prebuilt matrices (us a stance)."""
    import forcedist.kernel as kernel

    base = base_stance(case.stance)
    stances = perturbed(base, count, seed=base.n + 1)
    if case.peer:
        stances = [gravity_only(s) for s in stances]
    opts = case.opts
    problem_class = get_formulation(case.method).problem_class_for(
        get_friction(case.friction), **opts)
    items = instances(stances[:60], case.method, case.friction, **opts)
    floor = direct_calls(items, problem_class)[floor_backend]
    threads = kernel.threads()

    def many() -> None:
        forcedist.solve_many(stances, case.method, friction=case.friction, **opts)

    def many_one() -> None:
        forcedist.solve_many(stances, case.method, friction=case.friction, threads=1, **opts)

    def floor_pass() -> None:
        for i in range(len(items)):
            floor(i)

    passes = {"many": (many, count), "one_thread": (many_one, count),
              "floor": (floor_pass, len(items))}
    for call, _ in passes.values():
        call()
    times: dict[str, list[float]] = {name: [] for name in passes}
    for _ in range(rounds):
        for name, (call, size) in passes.items():
            start = time.perf_counter()
            call()
            times[name].append((time.perf_counter() - start) / size)
    out = {f"{name}_us": 1e6 * float(np.median(values)) for name, values in times.items()}
    out.update(stances=float(count), threads=float(threads))
    return out


def targets(rows: Sequence[Row], certificate: dict[str, float] | None,
            closed: dict[str, dict[str, float]] | None) -> list[dict[str, Any]]:
    """The issue's targets, each with the measured ratio and whether it holds."""
    by = {r.label: r for r in rows}
    out: list[dict[str, Any]] = []

    def add(name: str, value: float | None, bound: float, note: str) -> None:
        out.append({"target": name, "value": value, "bound": bound,
                    "met": value is not None and value <= bound, "note": note})

    def third_party(name: str, r: Row, value: float | None, bound: float) -> None:
        if value is not None:  # the same target against the fastest other back-end
            add(f"{name} (third-party: {r.third_backend})", value, bound,
                f"{r.third_backend} {r.third_us:.0f} us, timed with native")

    if "LP (c)" in by:
        r = by["LP (c)"]
        add("LP (c) solve / fastest direct call", r.native_ratio, 1.5,
            f"{r.native_us:.0f} us against {r.floor_backend} {r.floor_us:.0f} us")
        third_party("LP (c) solve / fastest direct call", r, r.third_ratio, 1.5)
        if r.scale is not None:
            sc = r.scale
            add(f"solve_many LP (c) per stance over {sc['stances']:.0f} stances / fastest "
                "direct call", sc["many_us"] / sc["floor_us"], 0.5,
                f"{sc['many_us']:.1f} us a stance on {sc['threads']:.0f} threads against "
                f"{r.floor_backend} {sc['floor_us']:.1f} us, pass by pass; on one thread "
                f"{sc['one_thread_us']:.1f} us ({sc['one_thread_us'] / sc['floor_us']:.2f}); "
                f"over the {r.stances} stances above {r.many_us:.0f} us "
                f"({r.many_ratio:.2f})")
        else:
            add("solve_many LP (c) per stance / fastest direct call", r.many_ratio, 0.5,
                f"{r.many_us:.0f} us per stance")
            third_party("solve_many LP (c) per stance / fastest direct call", r,
                        r.many_third_ratio, 0.5)
    if "LP (c) + tie-break" in by:
        r = by["LP (c) + tie-break"]
        add("LP (c) with tie-break / fastest direct call", r.native_ratio, 2.5,
            f"{r.native_us:.0f} us against {r.floor_backend} {r.floor_us:.0f} us")
        third_party("LP (c) with tie-break / fastest direct call", r, r.third_ratio, 2.5)
    for r in rows:
        if r.hpp_us and r.native_hpp_us:
            add(f"{r.label}: forcedist / hpp", r.native_hpp_us / r.hpp_us, 1.0,
                f"{r.native_hpp_us:.0f} us against hpp {r.hpp_us:.0f} us, interleaved in "
                "one process")
        elif r.hpp_us:  # forcedist could not run in hpp's process: timed apart
            add(f"{r.label}: forcedist / hpp", r.native_us / r.hpp_us, 1.0,
                f"{r.native_us:.0f} us against hpp {r.hpp_us:.0f} us, in two processes "
                "(not interleaved)")
        if r.problem_class in ("QP", "SOCP") and r.same_ratio is not None:
            add(f"{r.label}: native / same back-end direct", r.same_ratio, 1.5,
                f"{r.route} {r.native_us:.0f} us against {r.same_backend_us:.0f} us")
            if r.tuned_us:  # the stricter reading: the back-end with forcedist's settings
                add(f"{r.label}: native / same back-end direct with forcedist's settings",
                    r.native_us / r.tuned_us, 1.5,
                    f"{r.route} {r.native_us:.0f} us against {r.tuned_us:.0f} us")
    if certificate:
        add("certificate check / native solve", certificate["share"], 0.2,
            f"{certificate['certificate_us']:.1f} us of {certificate['native_solve_us']:.0f} us, "
            "on data written in place as a solve's is; on 200 stances' own (cold) arrays "
            f"{certificate['certificate_cold_us']:.1f} us ({certificate['cold_share']:.2f})")
        if "verification_us" in certificate:
            add("verification and metrics, six contacts (us)", certificate["verification_us"],
                10.0, "forcedist.model.solution.verify on a solved stance (an absolute "
                      "target, machine-dependent)")
    for method, c in (closed or {}).items():
        add(f"solve_many {method} per stance / pinv", c["ratio"], 0.05,
            f"{c['per_stance_us']:.2f} us against pinv {c['pinv_us']:.1f} us")
    return out


HEADER = (f"{'case':<27}{'route':<17}{'native':>8}{'cvxpy':>8}{'floor':>8} {'(back-end)':<11}"
          f"{'many':>8}{'hpp':>7}{'n/floor':>8}{'many/fl':>8}")


def format_row(r: Row) -> str:
    def us(x: float | None) -> str:
        return "-" if x is None else f"{x:.0f}"

    return (f"{r.label:<27}{r.route:<17}{us(r.native_us):>8}{us(r.cvxpy_us):>8}"
            f"{us(r.floor_us):>8} {('(' + r.floor_backend + ')'):<11}{us(r.many_us):>8}"
            f"{us(r.hpp_us):>7}{r.native_ratio:>8.2f}{r.many_ratio:>8.2f}")


def run(count: int = 100, rounds: int = 3, cases: Sequence[Case] = CASES,
        progress: Callable[[Row], None] | None = None, use_hpp: bool = True) -> list[Row]:
    rows = []
    for case in cases:
        row = bench_case(case, count, rounds, use_hpp)
        rows.append(row)
        if progress is not None:
            progress(row)
    return rows


def to_json(rows: Sequence[Row], extra: dict[str, Any]) -> str:
    payload = {"rows": [{**asdict(r), "native_ratio": r.native_ratio,
                         "many_ratio": r.many_ratio, "same_ratio": r.same_ratio,
                         "third_ratio": r.third_ratio} for r in rows],
               **extra}
    return json.dumps(payload, indent=2, default=float)
