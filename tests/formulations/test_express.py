"""The express lane (:class:`forcedist.formulations.express.Express`): the short path with
its lookups done once answers as the short path does, field by field.

Its answer for a stance is compared with the short path's answer for the same stance
(:meth:`ConvexFormulation.short_path`, run right after it on the same session: the
simplex's memo then gives it the same x and y, so every field must be equal, bitwise),
and with a fresh solve (every cache cleared: the forces within rounding of the
simplex's other working-set history).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from stances import WEIGHT, hexapod, stances

import forcedist
import forcedist.kernel as kernel
from forcedist import Stance, get_formulation
from forcedist.formulations.express import Express
from forcedist.formulations.feasibility import VerdictExpress
from forcedist.formulations.parametrised import ConvexFormulation, hot_key
from forcedist.model.friction import get_friction
from forcedist.model.solution import DEFAULT_TOLERANCES

#: the express lane is the compiled kernel's (forcedist.kernel): none where it is off
pytestmark = pytest.mark.skipif(kernel.compiled is None,
                                reason="the kernel is not built or switched off")

#: (method, friction, options) the express lane takes: LPs on the simplex (with the
#: tie-break's QP on DAQP), a QP on DAQP, the cone's SOCP on Clarabel
TAKEN = [
    ("min-max-force", "pyramid", {"norm": "inf", "tie_break": False}),
    ("min-max-force", "polyhedral-8", {"tie_break": False}),
    ("min-sum-force", "pyramid", {"tie_break": False}),
    ("min-max-force", "pyramid", {"norm": "1", "tie_break": False}),
    ("min-max-force", "pyramid", {}),
    ("min-sum-force", "polyhedral-8", {}),
    ("min-norm-friction", "pyramid", {}),
    ("min-max-force", "cone", {"tie_break": False}),
    ("min-max-force", "cone", {}),
]
#: ... and those it leaves to the short path: method (d) (a short path of its own; the
#: verdict's has a lane of its own, below), a formulation with parameters of its own,
#: one with its own run
LEFT = [
    ("max-margin", "pyramid", {}),
    ("interaction-lp", "pyramid", {"tie_break": False}),
    ("min-friction-angle", "pyramid", {}),
]


def _hot(stance: Stance, method: str, friction: str, options: dict[str, object]) -> object:
    formulation = get_formulation(method)
    assert isinstance(formulation, ConvexFormulation)
    return formulation._hot[hot_key(stance, get_friction(friction), None, options)]


def _warm(method: str, friction: str, options: dict[str, object], n: int = 6) -> None:
    """Three stances of a structure: the general path, the short path, then the lane."""
    formulation = get_formulation(method)
    assert isinstance(formulation, ConvexFormulation)
    formulation.clear_cache()
    for seed in range(3):
        forcedist.solve(hexapod(seed, n=n), method, friction=friction, **options)


def _fields(solution: forcedist.Solution) -> dict[str, object]:
    """Every field but the times."""
    d = solution.to_dict()
    d.pop("solve_time_s")
    d["extras"].get("tie_break", {}).pop("solve_time_s", None)
    return d


@pytest.mark.parametrize(("method", "friction", "options"), TAKEN)
def test_the_lane_answers_as_the_short_path(method: str, friction: str,
                                            options: dict[str, object]) -> None:
    _warm(method, friction, options)
    formulation = get_formulation(method)
    assert isinstance(formulation, ConvexFormulation)
    model = get_friction(friction)
    for seed in range(10, 16):
        stance = hexapod(seed)
        hot = _hot(stance, method, friction, options)
        assert isinstance(hot.express, Express)  # type: ignore[attr-defined]
        got = hot.express(stance, DEFAULT_TOLERANCES)  # type: ignore[attr-defined]
        assert got is not None and got.ok
        short = formulation.short_path(hot, stance, model,  # type: ignore[arg-type]
                                       DEFAULT_TOLERANCES)
        assert short is not None
        assert _fields(got) == _fields(short)
        np.testing.assert_array_equal(got.forces, short.forces)


@pytest.mark.parametrize(("method", "friction", "options"), TAKEN[:2])
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stance=stances(min_contacts=4, max_contacts=4), seed=st.integers(0, 99))
def test_the_lane_agrees_with_a_fresh_solve(method: str, friction: str,
                                            options: dict[str, object], stance: Stance,
                                            seed: int) -> None:
    """Random four-contact stances after three of their structure: the lane's answer (when
    it gives one) is the fresh solve's, the forces to 1e-7 of the largest (the simplex
    may reach the optimum through another working set history) and the objective to 1e-9."""
    _warm(method, friction, options, n=4)
    forcedist.solve(hexapod(seed, n=4), method, friction=friction, **options)
    hot = _hot(stance, method, friction, options)
    express = hot.express  # type: ignore[attr-defined]
    assert isinstance(express, Express)
    got = express(stance, DEFAULT_TOLERANCES)
    formulation = get_formulation(method)
    assert isinstance(formulation, ConvexFormulation)
    formulation.clear_cache()
    want = forcedist.solve(stance, method, friction=friction, **options)
    if got is None:  # not certified or not verified here: the short path decides
        return
    assert want.status == "optimal" and want.forces is not None and got.forces is not None
    assert want.objective is not None and got.objective is not None
    assert abs(got.objective - want.objective) <= 1e-9 * max(1.0, abs(want.objective))
    scale = float(np.abs(want.forces).max())
    # the optimum may be a face, not a vertex: compare what every optimum shares
    assert got.metrics["max_force"] == pytest.approx(want.metrics["max_force"], rel=1e-7)
    if method == "min-max-force" and friction == "pyramid":
        # the largest foot-frame component (the objective; the world frame's largest is
        # not the same on every optimum)
        def largest(forces: np.ndarray) -> float:
            return float(np.abs(np.einsum("nij,nj->ni", stance.axes, forces)).max())

        np.testing.assert_allclose(largest(got.forces), largest(want.forces),
                                   rtol=1e-7, atol=1e-7 * scale)


@pytest.mark.parametrize(("method", "friction", "options"), LEFT)
def test_the_lane_is_made_only_where_it_is_the_whole_short_path(
        method: str, friction: str, options: dict[str, object]) -> None:
    _warm(method, friction, options)
    hot = _hot(hexapod(0), method, friction, options)
    assert hot.express is None  # type: ignore[attr-defined]
    assert hot.express_possible is not True  # type: ignore[attr-defined]


def test_a_limited_stance_takes_no_lane() -> None:
    six = hexapod(0)
    limited = [Stance.from_dict({**hexapod(s).to_dict(), "contacts": [
        {**c, "max_normal_force": 1e6} if i == 2 else c
        for i, c in enumerate(hexapod(s).to_dict()["contacts"])]}) for s in range(3)]
    options = {"norm": "inf", "tie_break": False}
    for stance in limited:
        forcedist.solve(stance, "min-max-force", **options)
    assert _hot(limited[0], "min-max-force", "pyramid", options).express is None  # type: ignore[attr-defined]
    assert hot_key(six, get_friction("pyramid"), None, options) != hot_key(
        limited[0], get_friction("pyramid"), None, options)


def test_a_cold_start_retires_the_lane() -> None:
    """cold_start forgets the sessions: the lane made on the old one is not used again, a
    new one is made on the new session, and the answers stay the short path's."""
    options = {"norm": "inf", "tie_break": False}
    _warm("min-max-force", "pyramid", options)
    hot = _hot(hexapod(0), "min-max-force", "pyramid", options)
    old = hot.express  # type: ignore[attr-defined]
    assert isinstance(old, Express) and old.current
    formulation = get_formulation("min-max-force")
    assert isinstance(formulation, ConvexFormulation)
    formulation.cold_start()
    assert not old.current
    for seed in range(5, 9):
        got = forcedist.solve(hexapod(seed), "min-max-force", **options)
        assert got.ok and got.extras["cached"] is True
    new = hot.express  # type: ignore[attr-defined]
    assert isinstance(new, Express) and new is not old and new.current


def _pushed(seed: int, push: float) -> Stance:
    """hexapod(seed) pushed sideways by ``push`` times its weight (1.0: unstable)."""
    stance = hexapod(seed)
    wrench = np.asarray(stance.wrench, dtype=float).copy()
    wrench[0] = push * WEIGHT
    return stance.with_wrench(wrench)


@pytest.mark.parametrize("options", [{"tie_break": False}, {}, {"margin": True,
                                                                 "tie_break": False}])
def test_the_verdict_lane_decides_as_the_short_path(options: dict[str, object]) -> None:
    """Method (e)'s lane (VerdictExpress) on stable and unstable stances: every answer
    it gives equals the short path's on the same stance, field by field; an unstable
    stance with margin=True (the Farkas ray) it leaves to the short path."""
    formulation = get_formulation("feasibility")
    assert isinstance(formulation, ConvexFormulation)
    formulation.clear_cache()
    for seed in range(3):
        forcedist.solve(_pushed(seed, 0.1), "feasibility", **options)
    model = get_friction("pyramid")
    decided = set()
    for seed, push in [(5, 0.1), (6, 1.0), (7, 0.3), (8, 1.2), (9, 0.0), (10, 0.2)]:
        stance = _pushed(seed, push)
        hot = _hot(stance, "feasibility", "pyramid", options)
        express = hot.express  # type: ignore[attr-defined]
        assert isinstance(express, VerdictExpress)
        got = express(stance, DEFAULT_TOLERANCES)
        short = formulation.short_path(hot, stance, model,  # type: ignore[arg-type]
                                       DEFAULT_TOLERANCES)
        fresh = _fresh_solve(stance, options)
        for s in range(3):  # the memo again (the fresh solve cleared it)
            forcedist.solve(_pushed(s, 0.1), "feasibility", **options)
        if options.get("margin") and fresh.status == "infeasible":
            assert got is None and short is None  # the Farkas ray: the general path's
            continue
        assert got is not None and short is not None
        assert _fields(got) == _fields(short)
        assert got.status == fresh.status and got.extras["verdict"] == fresh.extras["verdict"]
        assert got.extras["margin_N"] == pytest.approx(fresh.extras["margin_N"], rel=1e-9,
                                                       abs=1e-9 * stance.load_scale)
        decided.add(got.extras["verdict"])
    assert decided == ({"stable"} if options.get("margin") else {"stable", "unstable"})


def _fresh_solve(stance: Stance, options: dict[str, object]) -> forcedist.Solution:
    """A solve with every cache cleared (then the memo rebuilt by the caller)."""
    formulation = get_formulation("feasibility")
    assert isinstance(formulation, ConvexFormulation)
    formulation.clear_cache()
    return forcedist.solve(stance, "feasibility", **options)


@pytest.mark.parametrize(("method", "friction", "options"), [
    *TAKEN[:3], TAKEN[4], TAKEN[6], ("feasibility", "pyramid", {"tie_break": False}),
    ("feasibility", "pyramid", {})])
def test_the_fused_call_answers_as_the_calls_it_fuses(method: str, friction: str,
                                                      options: dict[str, object]) -> None:
    """An express lane's first step in one kernel call (``_kernel.Express``: the stance's
    values, the main step's lane, the check) answers as the three calls it fuses, field
    by field and bitwise, stance after stance (the simplex's memo and warm start see the
    same data in both: the pair runs on one stance before the next)."""
    _warm(method, friction, options)
    for seed in range(20, 26):
        stance = hexapod(seed)
        express = _hot(stance, method, friction, options).express  # type: ignore[attr-defined]
        assert isinstance(express, Express) and express.fused is not None
        got = express(stance, DEFAULT_TOLERANCES)
        fused, express.fused = express.fused, None
        try:
            want = express(stance, DEFAULT_TOLERANCES)
        finally:
            express.fused = fused
        assert got is not None and want is not None
        assert _fields(got) == _fields(want)
        np.testing.assert_array_equal(got.forces, want.forces)


def test_the_fused_call_gives_way_where_its_parts_do() -> None:
    """No certified optimum (a certificate tolerance no pair meets) gives None, as do a
    stance of another size and arrays the kernel cannot read; the kernel type checks
    what it is made with."""
    from forcedist.kernel import compiled

    options = {"norm": "inf", "tie_break": False}
    _warm("min-max-force", "pyramid", options)
    stance = hexapod(30)
    express = _hot(stance, "min-max-force", "pyramid", options).express  # type: ignore[attr-defined]
    assert isinstance(express, Express) and express.fused is not None and compiled is not None
    main = express.main
    args = [(express.G, express.w, express.a, express.b), express.directions,
            float(express.mu_scale), main.lane, tuple(main.sources), tuple(main.frame_slots),
            main.info, main.native._offset, -1.0, main.session.x, main.start,
            express.form[0], float(express.form[1]), express.form[2], 0.05]
    strict = compiled.Express(*args)
    call = (stance.moment_rows, stance.size, stance.centroid_wrench, stance.load_scale,
            stance.axes, stance.normals, stance.mus, stance.verification_matrix,
            np.empty((6, 3)), 1e-6, 1e-6)
    assert strict(*call) is None  # tol -1: nothing is certified
    assert express.first(hexapod(1, n=4), DEFAULT_TOLERANCES, True) is None  # 4 contacts
    assert express.answers and express(hexapod(1, n=4), DEFAULT_TOLERANCES) is None
    with pytest.raises(TypeError):
        strict(*call[:5], call[5].astype(np.float32), *call[6:])
    for k, bad, error in [(0, (express.G,), ValueError), (3, None, ValueError),
                          (5, (99,), ValueError), (6, np.zeros(6), ValueError)]:
        wrong = list(args)
        wrong[k] = bad
        with pytest.raises(error):
            compiled.Express(*wrong)


@pytest.mark.parametrize(("method", "friction", "options"), [
    TAKEN[0], TAKEN[2], TAKEN[6], ("feasibility", "pyramid", {"tie_break": False}),
    ("feasibility", "pyramid", {"margin": True, "tie_break": False})])
def test_the_kernel_builds_the_answer_the_lane_builds(method: str, friction: str,
                                                       options: dict[str, object]) -> None:
    """Without a tie-break the fused call builds the Solution itself (``answer=``; the
    verdict's for a stable stance): the
    same fields, records and forces as the lane's Python steps on the fused call's tuple,
    a Solution like any other (frozen, pickled, its properties); and where the forces are
    not verified it builds none and the lane decides as before (no answer)."""
    import dataclasses
    import pickle

    from forcedist.model.solution import Tolerances

    _warm(method, friction, options)
    for seed in range(40, 44):
        stance = hexapod(seed)
        express = _hot(stance, method, friction, options).express  # type: ignore[attr-defined]
        assert isinstance(express, Express) and express.answers and express.fused is not None
        got = express(stance, DEFAULT_TOLERANCES)
        express.answers = False
        try:
            want = express(stance, DEFAULT_TOLERANCES)
            strict = Tolerances(residual=1e-300, force=1e-300)
            assert express(stance, strict) is None
        finally:
            express.answers = True
        assert express(stance, strict) is None  # not verified: none built, the lane decides
        assert got is not None and want is not None and type(got) is forcedist.Solution
        assert _fields(got) == _fields(want)
        np.testing.assert_array_equal(got.forces, want.forces)
        assert got.ok and got.solve_time_s > 0.0 and got.build_time_s == 0.0
        assert [f.name for f in dataclasses.fields(got)] == list(vars(got))
        with pytest.raises(dataclasses.FrozenInstanceError):
            got.status = "error"  # type: ignore[misc]
        again = pickle.loads(pickle.dumps(got))
        assert _fields(again) == _fields(got)


def test_the_kernels_answer_checks_what_it_is_made_with() -> None:
    from forcedist.kernel import compiled

    options = {"norm": "inf", "tie_break": False}
    _warm("min-max-force", "pyramid", options)
    stance = hexapod(30)
    express = _hot(stance, "min-max-force", "pyramid", options).express  # type: ignore[attr-defined]
    assert isinstance(express, Express) and compiled is not None
    main = express.main
    args = [(express.G, express.w, express.a, express.b), express.directions,
            float(express.mu_scale), main.lane, tuple(main.sources), tuple(main.frame_slots),
            main.info, main.native._offset, float(main.tol), main.session.x, main.start,
            express.form[0], float(express.form[1]), express.form[2], 0.05]
    good = (forcedist.Solution, "m", "f", "r", "c", 1, True)
    compiled.Express(*args, answer=good)
    for bad, error in [(good[:6], TypeError), (("not a type", *good[1:]), TypeError),
                       ((*good[:5], 3, True), ValueError), ((*good[:1], 1, *good[2:]), TypeError)]:
        with pytest.raises(error):
            compiled.Express(*args, answer=bad)


def test_a_session_configured_again_retires_the_lane() -> None:
    """A session configured again (a change of settings: its lane is made anew) retires
    the lane made on it, though the session is kept: current checks the steps again
    after any session changed (Changes), and finds the lane gone."""
    from forcedist.solvers.native.session import Changes

    options = {"norm": "inf", "tie_break": False}
    _warm("min-max-force", "pyramid", options)
    hot = _hot(hexapod(0), "min-max-force", "pyramid", options)
    old = hot.express  # type: ignore[attr-defined]
    assert isinstance(old, Express) and old.current
    before = Changes.count
    session = old.main.session
    session.configure(session.options)
    assert Changes.count > before
    assert not old.current
    got = forcedist.solve(hexapod(11), "min-max-force", **options)
    assert got.ok and got.extras["cached"] is True
    new = hot.express  # type: ignore[attr-defined]
    assert isinstance(new, Express) and new is not old and new.current
