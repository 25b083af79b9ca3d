"""Native routes answer as the cvxpy route of the same back-end does (issue 10).

On seeded stances of 3 to 64 contacts, each ``native:X`` route is compared with the
cvxpy route of the same back-end on the same declared problem (a formulation's
cached problem, parameters set by the stance):

- the QP (``min-norm-friction``, pyramid) has a unique optimum: primal, objective and
  the duals of every constraint agree (stated tolerances below);
- the LP (``min-max-force``, pyramid, norm inf) has many optima: the objectives agree,
  and the native route's dual certifies the cvxpy route's primal (their duality gap
  is within the certificate tolerance), which is what "the same answer" can mean;
- the SOCP (``min-norm-friction`` under the cone) through native:clarabel: primal,
  objective and duals against cvxpy's clarabel.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
import pytest

import forcedist.kernel as kernel
from forcedist import Stance, get_formulation
from forcedist.formulations.convex import Scaling
from forcedist.formulations.parametrised import ConvexFormulation
from forcedist.model.friction import get_friction
from forcedist.solvers import get_route, solve_cvxpy
from forcedist.solvers.native import compiled_for
from forcedist.solvers.native.certify import certify_optimal
from forcedist.solvers.native.compiler import ConicData

#: native route -> the cvxpy route of the same back-end
PAIRS = {"native:clarabel": "clarabel", "native:daqp": "daqp", "native:highs": "highs",
         "native:piqp": "piqp", "native:proxqp": "proxqp", "native:osqp": "osqp",
         "native:quadprog": "qpsolvers:quadprog", "native:simplex": "highs"}
SIZES = (3, 6, 16, 64)
#: Relative agreement (to 1 + |value|) of objectives, primals and duals, per problem class.
TOL = {"LP": 1e-6, "QP": 1e-6, "SOCP": 1e-6}


def ring(n: int, seed: int) -> Stance:
    """n feet on a rough ring under a 3 t body: stable, uneven, not symmetric."""
    rng = np.random.default_rng(seed)
    angles = 2 * np.pi * np.arange(n) / n + rng.uniform(-0.2, 0.2, n)
    radius = rng.uniform(1.0, 1.6, n)
    pos = np.column_stack([radius * np.cos(angles), radius * np.sin(angles),
                           rng.normal(0, 0.08, n)])
    normals = np.column_stack([rng.normal(0, 0.15, (n, 2)), np.ones(n)])
    mass = 3000.0
    force = mass * np.array([0.3, -0.2, 9.81])
    com = np.array([*rng.normal(0, 0.1, 2), 1.2])
    return Stance.from_arrays(pos, normals, 0.6, np.concatenate([force, np.cross(com, force)]))


def _problem(method: str, friction: str, stance: Stance, **options: object):
    formulation = get_formulation(method)
    assert isinstance(formulation, ConvexFormulation)
    model = get_friction(friction)
    opts = formulation.resolve(model, dict(options))
    built, _ = formulation.built_for(stance, model, opts)
    built.sp.set_stance(stance, Scaling.of(stance))
    program = built.program()
    program.write_parameters()
    return built, program.problem


def _flat(value: object) -> np.ndarray:
    parts = value if isinstance(value, list) else [value]  # an SOC's dual is [t, u]
    return np.concatenate([np.ravel(np.asarray(p, dtype=float)) for p in parts])


def _snapshot(problem):
    return ([np.array(v.value, dtype=float) for v in problem.variables()],
            [_flat(c.dual_value) for c in problem.constraints], float(problem.value))


def _close(a: np.ndarray, b: np.ndarray, tol: float) -> None:
    np.testing.assert_allclose(a, b, atol=tol * (1.0 + float(np.abs(b).max(initial=0.0))))


def _routes(problem_class: str) -> list[str]:
    return [n for n in PAIRS if problem_class in get_route(n).classes
            and get_route(n).installed and problem_class in get_route(PAIRS[n]).classes]


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("native", _routes("QP"))
def test_qp_primal_objective_and_duals(native: str, n: int) -> None:
    if native == "native:osqp" and n == 64:
        pytest.skip("OSQP at 64 contacts needs more iterations than its default to "
                    "converge to 1e-6 (a first-order method); checked up to 16")
    _, problem = _problem("min-norm-friction", "pyramid", ring(n, seed=n))
    reference = solve_cvxpy(problem, PAIRS[native], "QP", "high_accuracy")
    assert reference.status == "optimal", reference
    want = _snapshot(problem)
    outcome = solve_cvxpy(problem, native, "QP", "high_accuracy")
    assert outcome.status == "optimal", outcome
    assert outcome.certificate is not None and outcome.certificate.certified
    got = _snapshot(problem)
    tol = TOL["QP"]
    assert got[2] == pytest.approx(want[2], abs=tol * (1 + abs(want[2])))
    for a, b in zip(got[0], want[0], strict=True):
        _close(a, b, tol)
    for a, b in zip(got[1], want[1], strict=True):
        _close(a, b, tol)


@pytest.mark.parametrize("n", SIZES)
@pytest.mark.parametrize("native", [r for r in _routes("LP") if r != "native:osqp"])
def test_lp_objective_and_cross_certificate(native: str, n: int) -> None:
    """(OSQP is left out: a first-order method, its LP answers are not certified through
    either route; its ``inaccurate`` is tested in test_routes and test_lies.)"""
    built, problem = _problem("min-max-force", "pyramid", ring(n, seed=100 + n), norm="inf")
    reference = solve_cvxpy(problem, PAIRS[native], "LP", "high_accuracy")
    assert reference.status == "optimal", reference
    want_value = float(problem.value)
    cvxpy_q = np.array(built.sp.q.value, dtype=float)
    cvxpy_t = float(built.objective.value)
    outcome = solve_cvxpy(problem, native, "LP", "high_accuracy")
    assert outcome.status == "optimal", outcome
    assert float(problem.value) == pytest.approx(want_value, abs=TOL["LP"] * (1 + want_value))
    # the cvxpy route's primal (its q is feasible: checked by cvxpy's own residual gate)
    # reaches the native route's certified dual bound: both are optima of one LP
    assert np.isfinite(cvxpy_q).all()
    cert = outcome.certificate
    assert cert is not None and cert.certified and cert.dual_objective is not None
    gap = abs(cvxpy_t - cert.dual_objective) / (1.0 + abs(cvxpy_t))
    assert gap <= TOL["LP"], (native, n, gap)


@pytest.mark.parametrize("n", SIZES)
def test_socp_through_native_clarabel(n: int) -> None:
    _, problem = _problem("min-norm-friction", "cone", ring(n, seed=200 + n))
    reference = solve_cvxpy(problem, "clarabel", "SOCP", "high_accuracy")
    assert reference.status == "optimal", reference
    want = _snapshot(problem)
    outcome = solve_cvxpy(problem, "native:clarabel", "SOCP", "high_accuracy")
    assert outcome.status == "optimal", outcome
    got = _snapshot(problem)
    tol = TOL["SOCP"]
    assert got[2] == pytest.approx(want[2], abs=tol * (1 + abs(want[2])))
    for a, b in zip(got[0], want[0], strict=True):
        _close(a, b, tol)
    for a, b in zip(got[1], want[1], strict=True):
        _close(a, b, tol)


def _solved_data(method: str, seed: int, route: str, problem_class: str) -> tuple[Any, Any]:
    """The compiled data of ``method`` on a six-contact ring, and ``route``'s answer on it."""
    _, problem = _problem(method, "pyramid", ring(6, seed=seed))
    assert solve_cvxpy(problem, route, problem_class).status == "optimal"
    entry = compiled_for(problem)
    assert entry is not None
    data = entry.native.data(entry.native.parameter_vector(entry.vector))
    answer = entry.sessions[route.split(":", 1)[1]].solve(data)
    assert answer.x is not None and answer.y is not None
    return data, answer


def test_certificate_catches_a_wrong_dual() -> None:
    """The certificate is forcedist's own: flip one multiplier and it fails."""
    data, answer = _solved_data("min-norm-friction", 1, "native:clarabel", "QP")
    assert certify_optimal(data, answer.x, answer.y).certified
    wrong = answer.y.copy()
    wrong[np.argmax(np.abs(wrong))] *= -1.0
    assert not certify_optimal(data, answer.x, wrong).certified
    nudged = answer.x + 1e-3
    assert not certify_optimal(data, nudged, answer.y).certified
    # a diverged back-end's pair: refused, and nothing computed in overflow (no warning)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for x, y in ((answer.x * 1e200, answer.y), (answer.x, answer.y * 1e200),
                     (answer.x * np.nan, answer.y)):
            assert not certify_optimal(data, x, y).certified
        assert math.isnan(data.objective(answer.x * 1e200))


def test_a_diverged_answer_is_inaccurate_with_its_reason() -> None:
    # a back-end that claims optimal with a pair past 1e100 (diverged): solve_data says
    # inaccurate and why, computes nothing in overflow and raises nothing
    from forcedist.solvers.native import solve_data
    from forcedist.solvers.native.session import Answer

    data, good = _solved_data("min-max-force", 2, "native:daqp", "LP")

    class Diverged:
        def __init__(self, x: np.ndarray, y: np.ndarray) -> None:
            self.x, self.y = x, y

        def solve(self, data: object) -> Answer:
            return Answer("optimal", "optimal", self.x.copy(), self.y.copy())

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # a diverged x with no working set in its dual: nothing to certify it with
        outcome = solve_data(Diverged(good.x * 1e200, good.y * 0.0), data)  # type: ignore[arg-type]
        assert outcome.status == "inaccurate"
        assert outcome.message is not None and "certif" in outcome.message
        # a diverged x with a right dual: the pair is made again on the dual's working
        # set, and that pair certified (not the back-end's)
        outcome = solve_data(Diverged(good.x * 1e200, good.y), data)  # type: ignore[arg-type]
        assert outcome.status == "optimal" and outcome.certificate is not None
        assert outcome.certificate.by == "working set"
        assert np.abs(outcome.answer.x - good.x).max() <= 1e-6 * (1 + np.abs(good.x).max())
        # a right x with a diverged dual: forcedist recomputes the dual from x and certifies
        outcome = solve_data(Diverged(good.x, good.y * 1e200), data)  # type: ignore[arg-type]
        assert outcome.status == "optimal" and outcome.certificate is not None
        assert outcome.certificate.by == "polish"


def test_daqp_takes_proximal_iterations_on_a_semidefinite_qp() -> None:
    """A tie-break QP with epigraph variables (min-sum-force's: P = 2 I on the forces, 0
    on each contact's norm) gets DAQP's proximal-point iterations (SEMIDEFINITE_PROX)
    unless the options set eps_prox; a positive-definite QP does not (min-norm-friction,
    and min-max-force's tie-break, declared over the forces alone).  With them DAQP's
    answers on 20 perturbed six-contact stances are all certified (on LP (c)'s tie-break
    with t kept, without them 5-6 of 60 cycled or fell short of the gap)."""
    from forcedist.bench.stances import asv_six, perturbed
    from forcedist.formulations.parametrised import Ask, tie_bound
    from forcedist.solvers.native import solve_data
    from forcedist.solvers.native.daqp_ import SEMIDEFINITE_PROX, DaqpSession

    formulation = get_formulation("min-sum-force")
    assert isinstance(formulation, ConvexFormulation)
    model = get_friction("pyramid")
    opts, _ = formulation.resolved(model, {"norm": "inf", "tie_break": True})
    certified = 0
    stances = perturbed(asv_six(), 20, seed=4)
    for stance in stances:
        built, _ = formulation.built_for(stance, model, opts)
        built.sp.set_stance(stance, Scaling.of(stance))
        run = formulation._solve(built.program(), Ask(None, stance.n), "LP", opts, {})
        assert run.status == "optimal" and run.objective is not None
        tie = formulation.tie_program(built)
        built.sp.assign(built.extra["objective_bound"],
                        np.array(tie_bound(built, run.objective)))
        entry = tie.compiled
        assert entry is not None
        data = tie.native_data()
        session = DaqpSession(data, {"primal_tol": 1e-9})
        assert session.semidefinite and session.settings["eps_prox"] == SEMIDEFINITE_PROX
        assert DaqpSession(data, {"eps_prox": 0.5}).settings["eps_prox"] == 0.5
        certified += solve_data(session, data).status == "optimal"
    assert certified == len(stances)
    qp = get_formulation("min-norm-friction")
    assert isinstance(qp, ConvexFormulation)
    stance = stances[0]
    qopts, _ = qp.resolved(model, {})
    built, _ = qp.built_for(stance, model, qopts)
    built.sp.set_stance(stance, Scaling.of(stance))
    program = built.program()
    assert program.compiled is not None
    session = DaqpSession(program.native_data(), {})
    assert not session.semidefinite and "eps_prox" not in session.settings
    lp = get_formulation("min-max-force")
    assert isinstance(lp, ConvexFormulation)
    lopts, _ = lp.resolved(model, {"norm": "inf", "tie_break": True})
    built, _ = lp.built_for(stance, model, lopts)
    built.sp.set_stance(stance, Scaling.of(stance))
    run = lp._solve(built.program(), Ask(None, stance.n), "LP", lopts, {})
    assert run.objective is not None
    tie = lp.tie_program(built)
    built.sp.assign(built.extra["objective_bound"], np.array(tie_bound(built, run.objective)))
    assert tie.compiled is not None
    session = DaqpSession(tie.native_data(), {})
    assert not session.semidefinite and "eps_prox" not in session.settings


@pytest.mark.parametrize("n", [4, 6, 16, 20])
def test_daqp_solves_small_strictly_convex_qps_without_equality_elimination(n: int) -> None:
    """A positive-definite QP of up to NO_ELIMINATION_VARIABLES variables runs with DAQP's
    eq_reduction off (unless the options set it); a larger one, an LP and the
    semidefinite tie-break keep DAQP's default.  The answers with and without agree
    (the forces to 1e-9 of the load, the objective to 1e-12), both certified."""
    from forcedist.solvers.native import solve_data
    from forcedist.solvers.native.daqp_ import NO_ELIMINATION_VARIABLES, DaqpSession

    qp = get_formulation("min-norm-friction")
    assert isinstance(qp, ConvexFormulation)
    model = get_friction("pyramid")
    qopts, _ = qp.resolved(model, {})
    for seed in range(5):
        stance = ring(n, seed)
        built, _ = qp.built_for(stance, model, qopts)
        built.sp.set_stance(stance, Scaling.of(stance))
        program = built.program()
        assert program.compiled is not None
        data = program.native_data()
        session = DaqpSession(data, {"primal_tol": 1e-9})
        small = data.n <= NO_ELIMINATION_VARIABLES
        assert small == (3 * n <= NO_ELIMINATION_VARIABLES)
        assert session.settings.get("eq_reduction") == (-1 if small else None)
        assert DaqpSession(data, {"eq_reduction": 0}).settings["eq_reduction"] == 0
        with_default = DaqpSession(data, {"primal_tol": 1e-9, "eq_reduction": 0})
        a, b = solve_data(session, data), solve_data(with_default, data)
        assert a.status == b.status == "optimal"
        assert a.answer.x is not None and b.answer.x is not None
        assert a.certificate is not None and b.certificate is not None
        # (solver units: the forces in units of the load)
        np.testing.assert_allclose(a.answer.x, b.answer.x, rtol=0, atol=1e-9)
        assert a.certificate.primal_objective == pytest.approx(
            b.certificate.primal_objective, rel=1e-12)
    lp = get_formulation("min-max-force")
    assert isinstance(lp, ConvexFormulation)
    lopts, _ = lp.resolved(model, {"norm": "inf", "tie_break": False})
    built, _ = lp.built_for(ring(4, 0), model, lopts)
    built.sp.set_stance(ring(4, 0), Scaling.of(ring(4, 0)))
    program = built.program()
    assert program.compiled is not None
    assert "eq_reduction" not in DaqpSession(program.native_data(), {}).settings


@pytest.mark.skipif(kernel.compiled is None, reason="the kernel is not built or switched off")
@pytest.mark.parametrize(("method", "friction", "options", "limits"), [
    ("min-max-force", "pyramid", {"norm": "inf"}, False),
    ("min-norm-friction", "pyramid", {}, True),      # a QP: P's values and its dense copy
    ("min-max-force", "cone", {}, False),            # second-order cones
    ("min-sum-force", "polyhedral-8", {}, True),
])
def test_gather_from_the_values_equals_the_map_of_their_vector(
        method: str, friction: str, options: dict[str, object], limits: bool,
        monkeypatch: pytest.MonkeyPatch) -> None:
    """data_of (the compiled gather, straight from the parameters' arrays) and data() of the
    parameter vector (the compiled gather from the vector) write the data that numpy's map
    of the vector writes: bitwise, entry by entry, on three stances solved one after the
    other (so no entry is left over from the stance before)."""
    import forcedist.kernel as kernel

    def snapshot(d: ConicData) -> list[object]:
        return [np.array(d.A.data), np.array(d.b), np.array(d.c), d.offset,
                None if d.dense is None else np.array(d.dense),
                None if d.P is None else np.array(d.P.data),
                None if d.dense_P is None else np.array(d.dense_P)]

    if kernel.compiled is None:
        pytest.fail("the compiled kernel is not built (pip install -e . builds it)")
    for seed in range(3):
        stance = ring(6, seed)
        if limits:
            stance = Stance.from_dict({**stance.to_dict(), "contacts": [
                {**c, "max_normal_force": 12_000.0} if i % 2 else c
                for i, c in enumerate(stance.to_dict()["contacts"])]})
        built, problem = _problem(method, friction, stance, **options)
        entry = compiled_for(problem)
        assert entry is not None
        native = entry.native
        gathered = native.data_of(built.sp.values)
        assert gathered is not None
        got = snapshot(gathered)
        vector = native.parameter_vector()
        from_vector = snapshot(native.data(vector))
        with monkeypatch.context() as patch:
            patch.setattr(kernel, "compiled", None)
            want = snapshot(native.data(vector))
        for found in (got, from_vector):
            for a, b in zip(found, want, strict=True):
                if b is None:
                    assert a is None
                else:
                    np.testing.assert_array_equal(a, b)
    # a value the gather cannot read (not a float64 array of its size): the vector path
    values = dict(built.sp.values)
    values[built.sp.w.id] = 1.0
    assert native.data_of(values) is None


@pytest.mark.skipif(kernel.compiled is None, reason="the kernel is not built or switched off")
def test_gather_refuses_a_bad_plan() -> None:
    import forcedist.kernel as kernel

    compiled = kernel.compiled
    if compiled is None:
        pytest.fail("the compiled kernel is not built (pip install -e . builds it)")
    src, out = np.arange(3.0), np.zeros(2)
    sizes = np.array([3], dtype=np.int64)
    plan = np.array([[0, 2, 0, 1]], dtype=np.int64)
    compiled.gather((src,), sizes, plan, np.array([2.0]), (out,))
    assert out.tolist() == [0.0, 4.0]
    for bad in ([[0, 3, 0, 0]], [[1, 0, 0, 0]], [[0, 0, 0, 2]], [[0, 0, 1, 0]], [[-1, 0, 0, 0]]):
        with pytest.raises(ValueError, match="out of range"):
            compiled.gather((src,), sizes, np.array(bad, dtype=np.int64), np.array([1.0]),
                            (out,))
    assert out.tolist() == [0.0, 4.0]  # nothing written
    with pytest.raises(ValueError, match="expected 4"):
        compiled.gather((src,), np.array([4], dtype=np.int64), plan, np.array([1.0]), (out,))
    with pytest.raises(TypeError):
        compiled.gather((src,), sizes, plan.astype(np.int32), np.array([1.0]), (out,))
    with pytest.raises(ValueError, match="plan must be"):
        compiled.gather((src,), sizes, plan, np.array([1.0, 2.0]), (out,))
    # an array of the wrong type is refused and not kept (its buffer released)
    import sys

    single = np.arange(3, dtype=np.float32)
    for sources, targets in (((src, single), (out,)), ((src,), (out, single))):
        counts = np.array([3, 3], dtype=np.int64)[: len(sources)]
        before = sys.getrefcount(single)
        with pytest.raises(TypeError, match="float64"):
            compiled.gather(sources, counts, plan, np.array([1.0]), targets)
        assert sys.getrefcount(single) == before


@pytest.mark.skipif(kernel.compiled is None, reason="the kernel is not built or switched off")
def test_daqp_lane_answers_as_daqp_solve(monkeypatch: pytest.MonkeyPatch) -> None:
    """forcedist.solve on native:daqp through the DAQP lane (the kernel's call of DAQP's C
    entry point) gives the forces, objective and certificate of the same solves through
    daqp.solve, bitwise: a QP, an LP and the LP's tie-break QP (semidefinite, with
    DAQP's proximal iterations), on seeded six- and four-contact stances.  DAQP keeps no
    state between solves, so the two passes see the same instances."""
    import forcedist
    from forcedist.bench.stances import asv_six, perturbed, quadruped
    from forcedist.solvers.native import daqp_

    if daqp_.c_entry() is None:
        pytest.skip("no DAQP lane here (see daqp_.C_API_VERSIONS)")
    stances = perturbed(asv_six(), 12, seed=5) + perturbed(quadruped(), 12, seed=6)
    cases = [("min-norm-friction", {}),
             ("min-max-force", {"norm": "inf", "solver": "native:daqp", "tie_break": True})]
    calls = []
    solve = daqp_.DaqpSession.solve

    def counted(self: Any, data: Any) -> Any:
        calls.append(1)
        return solve(self, data)

    monkeypatch.setattr(daqp_.DaqpSession, "solve", counted)

    def run() -> list[Any]:
        return [forcedist.solve(s, m, **o) for m, o in cases for s in stances]

    with_lane = run()
    # the lane answered all but the first solves of each structure and program
    assert len(calls) <= 12, len(calls)
    monkeypatch.setattr(daqp_.DaqpSession, "lane", lambda self, native: None)
    calls.clear()
    without = run()
    assert len(calls) >= len(without)
    for a, b in zip(with_lane, without, strict=True):
        assert a.status == b.status == "optimal" and a.solver == b.solver == "native:daqp"
        np.testing.assert_array_equal(a.forces, b.forces)
        assert a.objective == b.objective
        assert a.extras["kkt"] == b.extras["kkt"]
        assert a.extras.get("tie_break", {}).get("solver") == b.extras.get(
            "tie_break", {}).get("solver")
