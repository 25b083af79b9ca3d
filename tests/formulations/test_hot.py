"""The memoised path: a structure solved again gives what a fresh solve gives.

:meth:`ConvexFormulation.solve_with` keeps what it resolved and built per hot key
(:class:`forcedist.formulations.parametrised.Hot`) and every program keeps its native
routes' checks and settings (:meth:`forcedist.formulations.program.Program.hot`).  The
answers must not depend on it: here every answer of a stance solved after others of
its structure equals, bitwise, the answer of the same stance solved with every cache
cleared first (a new build, a new compile, a new session).  A session's warm state
(the simplex's working set, a kept interior-point session's scaling) is the one
history an answer may show: within a back-end's tolerance, and, for an LP without its
tie-break, as another optimal vertex of the same objective.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from stances import WEIGHT, hexapod, stances

import forcedist
from forcedist import Stance, get_formulation
from forcedist.formulations.parametrised import ConvexFormulation, hot_key
from forcedist.model.friction import get_friction

#: (method, friction, options): LPs, a QP, the cone, the verdict, with and without tie-breaks
CASES = [
    ("min-max-force", "pyramid", {"norm": "inf", "tie_break": False}),
    ("min-max-force", "pyramid", {}),
    ("min-norm-friction", "pyramid", {}),
    ("min-sum-force", "polyhedral-8", {}),
    ("min-max-force", "cone", {}),
    ("feasibility", "pyramid", {}),
    ("feasibility", "cone", {"tie_break": False}),
    ("max-margin", "pyramid", {}),
    ("min-friction-angle", "pyramid", {}),
    ("interaction-lp", "pyramid", {}),  # parameters of its own (set_parameters)
]


def _fresh(stance: Stance, method: str, friction: str, options: dict[str, object]
           ) -> forcedist.Solution:
    formulation = get_formulation(method)
    assert isinstance(formulation, ConvexFormulation)
    formulation.clear_cache()
    return forcedist.solve(stance, method, friction=friction, **options)


#: Agreement (of the largest force) of a kept Clarabel session's answers with a fresh
#: one's: its in-place data updates are scaled by the equilibration of the session's
#: first data (Clarabel's own update path), so an interior-point answer moves within its
#: tolerance with the solves before it (1.3e-8 of the load on the hexapods below; 3e-6 of
#: the largest force on a random four-contact cone stance that hypothesis found, which the
#: memo test now compares after cold_start, bitwise). DAQP's answers are bitwise the same,
#: each solve starts cold.
KEPT_SESSION_RTOL = 1e-5


def _same(a: forcedist.Solution, b: forcedist.Solution, exact: bool = False,
          unique: bool = True) -> None:
    """a is b, field by field: bitwise where ``exact`` or on DAQP alone, else (a kept
    Clarabel session's history) the forces within KEPT_SESSION_RTOL.  Not ``unique``
    (an LP without its tie-break, whose optimal forces need not be unique: a warm
    started simplex may reach another optimal vertex than a cold one): the verdict and
    the objective to 1e-9 relative, both answers verified, the forces not compared."""
    assert (a.status, a.solver, a.verified) == (b.status, b.solver, b.verified)
    if not unique and not exact:
        assert (a.objective is None) == (b.objective is None)
        if a.objective is not None and b.objective is not None:
            assert a.objective == pytest.approx(b.objective, rel=1e-9, abs=1e-12)
        assert a.extras.get("verdict") == b.extras.get("verdict")
        return
    tie = a.extras.get("tie_break", {}).get("solver")
    exact = exact or (a.solver in (None, "native:daqp") and tie in (None, "native:daqp"))
    if exact:
        assert a.message == b.message
    if a.forces is None:
        assert b.forces is None
    else:
        assert b.forces is not None
        scale = float(np.abs(b.forces).max())
        np.testing.assert_allclose(a.forces, b.forces, rtol=0,
                                   atol=0 if exact else KEPT_SESSION_RTOL * scale)
    if not exact:
        return
    assert a.objective == b.objective
    assert a.metrics == b.metrics and a.violations == b.violations
    keep = {k: v for k, v in a.extras.items() if k not in ("cached", "tie_break")}
    assert keep == {k: v for k, v in b.extras.items() if k not in ("cached", "tie_break")}
    if "tie_break" in a.extras:  # its time differs; what it did does not
        strip = {k: v for k, v in a.extras["tie_break"].items() if k != "solve_time_s"}
        assert strip == {k: v for k, v in b.extras["tie_break"].items()
                         if k != "solve_time_s"}


@pytest.mark.parametrize(("method", "friction", "options"), CASES)
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stance=stances(min_contacts=4, max_contacts=5), order=st.integers(0, 3))
def test_a_memoised_solve_equals_a_fresh_one(method: str, friction: str,
                                             options: dict[str, object], stance: Stance,
                                             order: int) -> None:
    """Solve the stance after ``order`` others of its structure (and itself), with the
    memo kept and the back-ends' sessions forgotten (cold_start: a kept Clarabel session
    scales new data by its first data's equilibration): bitwise the answer of a solve that
    starts from nothing, on every route."""
    fresh = _fresh(stance, method, friction, options)
    for seed in range(order):
        forcedist.solve(hexapod(seed, n=stance.n), method, friction=friction, **options)
    forcedist.solve(stance, method, friction=friction, **options)
    formulation = get_formulation(method)
    assert isinstance(formulation, ConvexFormulation)
    formulation.cold_start()
    assert formulation._hot  # the memo is kept
    again = forcedist.solve(stance, method, friction=friction, **options)
    assert again.extras.get("cached") is True
    _same(again, fresh, exact=True)


def test_the_key_tells_structures_and_options_apart() -> None:
    """What changes the problem or its route changes the key: the options, the route asked,
    the friction model, the contact count, which contacts are limited, linear constraints."""
    pyramid, cone = get_friction("pyramid"), get_friction("cone")
    six = hexapod(0)
    limited = Stance.from_dict({**six.to_dict(), "contacts": [
        {**c, "max_normal_force": 9000.0} if i == 2 else c
        for i, c in enumerate(six.to_dict()["contacts"])]})
    constrained = Stance.from_dict({**six.to_dict(), "linear_constraints": {
        "A": np.eye(18)[:1].tolist(), "b": [5000.0]}})
    keys = [
        hot_key(six, pyramid, None, {}),
        hot_key(six, pyramid, None, {"tie_break": False}),
        hot_key(six, pyramid, None, {"norm": "1"}),
        hot_key(six, pyramid, "native:highs", {}),
        hot_key(six, cone, None, {}),
        hot_key(hexapod(0, n=5), pyramid, None, {}),
        hot_key(limited, pyramid, None, {}),
        hot_key(constrained, pyramid, None, {}),
    ]
    assert len(set(keys)) == len(keys)
    assert hot_key(hexapod(1), pyramid, None, {}) == keys[0]  # another stance, same structure
    assert hot_key(six, pyramid, None, {"norm": ["inf"]}) is None  # unhashable: no memo


def test_a_limited_stance_after_an_unlimited_one() -> None:
    """Limits change the structure: a limited stance is not solved on the unlimited one's
    problem (its limit binds)."""
    six = hexapod(0)
    free = forcedist.solve(six, "min-norm-friction")
    assert free.forces is not None
    normals = six.normals / np.linalg.norm(six.normals, axis=1, keepdims=True)
    loaded = int(np.argmax(np.einsum("ij,ij->i", free.forces, normals)))
    cap = 0.8 * float(free.forces[loaded] @ normals[loaded])
    limited = Stance.from_dict({**six.to_dict(), "contacts": [
        {**c, "max_normal_force": cap} if i == loaded else c
        for i, c in enumerate(six.to_dict()["contacts"])]})
    capped = forcedist.solve(limited, "min-norm-friction")
    _same(capped, _fresh(limited, "min-norm-friction", "pyramid", {}))
    assert capped.ok and capped.forces is not None
    assert float(capped.forces[loaded] @ normals[loaded]) <= cap * (1 + 1e-6)


def test_cold_start_reaches_memoised_problems() -> None:
    """cold_start forgets the warm state of every kept problem, the memoised ones too."""
    formulation = get_formulation("min-max-force")
    assert isinstance(formulation, ConvexFormulation)
    formulation.clear_cache()
    forcedist.solve(hexapod(0), "min-max-force", solver="native:clarabel")
    formulation._cache.clear()  # only the memo keeps the built problem now
    (hot,) = formulation._hot.values()
    entry = hot.built.program().compiled
    assert entry is not None and entry.sessions
    formulation.cold_start()
    assert not entry.sessions


def _pushed(seed: int, push: float) -> Stance:
    """hexapod(seed) pushed sideways by ``push`` times the weight (1.0: unstable)."""
    stance = hexapod(seed)
    wrench = np.asarray(stance.wrench, dtype=float).copy()
    wrench[0] = push * WEIGHT
    return stance.with_wrench(wrench)


@pytest.mark.parametrize(("method", "friction", "options"), [
    *CASES[:8], ("interaction-lp", "pyramid", {"tie_break": False}),
    ("feasibility", "pyramid", {"tie_break": False}),
    ("max-margin", "cone", {"tie_break": False})])
def test_the_short_path_answers_a_memoised_structure(
        method: str, friction: str, options: dict[str, object],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The one-solve formulations' second stance of a structure is answered by
    fast_solve, without the general path (which would raise here), with the general
    path's answer for it; a formulation with its own run (the verdict) takes none."""
    first, second = hexapod(3), hexapod(4)
    want = _fresh(second, method, friction, options)
    forcedist.solve(first, method, friction=friction, **options)
    formulation = get_formulation(method)

    def general(*args: object, **kwargs: object) -> None:
        raise AssertionError("the general path ran")

    with monkeypatch.context() as patch:
        patch.setattr(formulation, "solve", general)
        got = forcedist.solve(second, method, friction=friction, **options)
    _same(got, want, unique=options.get("tie_break") is not False)
    assert got.ok


@pytest.mark.parametrize("method", ["max-margin", "feasibility"])
def test_the_margin_methods_short_path_decides_unstable_stances(
        method: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """method (d) and (e) on an unstable stance after a stable one: the short path's
    answer (infeasible, with the verdict's records) equals a fresh solve's."""
    unstable = _pushed(4, 1.0)
    want = _fresh(unstable, method, "pyramid", {})
    assert want.status == "infeasible"
    forcedist.solve(_pushed(3, 0.2), method)
    formulation = get_formulation(method)

    def general(*args: object, **kwargs: object) -> None:
        raise AssertionError("the general path ran")

    with monkeypatch.context() as patch:
        patch.setattr(formulation, "solve", general)
        got = forcedist.solve(unstable, method)
    _same(got, want)


@pytest.mark.parametrize("options", [{}, {"tie_break": False}])
def test_the_short_path_decides_unstable_stances(options: dict[str, object],
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """An unstable stance's verdict by the short path (infeasible, the certified dual
    bound its proof), without the general path, equal to a fresh solve's; with
    margin=True (the Farkas ray) the general path answers, equal too."""
    unstable = _pushed(4, 1.0)
    want = _fresh(unstable, "feasibility", "pyramid", options)
    assert want.status == "infeasible" and want.extras["verdict_proof"] == "dual"
    forcedist.solve(_pushed(3, 0.2), "feasibility", **options)  # a stable one first
    formulation = get_formulation("feasibility")

    def general(*args: object, **kwargs: object) -> None:
        raise AssertionError("the general path ran")

    with monkeypatch.context() as patch:
        patch.setattr(formulation, "solve", general)
        got = forcedist.solve(unstable, "feasibility", **options)
    _same(got, want, unique=options.get("tie_break") is not False)
    ray = {**options, "margin": True}
    forcedist.solve(_pushed(3, 0.2), "feasibility", **ray)
    with_ray = forcedist.solve(unstable, "feasibility", **ray)
    assert with_ray.status == "infeasible" and "certificate" in with_ray.extras
    _same(with_ray, _fresh(unstable, "feasibility", "pyramid", ray),
          unique=options.get("tie_break") is not False)


def test_an_uncertified_short_path_gives_way(monkeypatch: pytest.MonkeyPatch) -> None:
    """Where the short path's answer is not certified, the general path answers (here it
    rescues the back-end's answer, or another route does): the same answer as a fresh
    solve whose first answer fails the same way."""
    from forcedist.formulations import program

    forcedist.solve(hexapod(3), "min-max-force", norm="inf", tie_break=False)
    real = program.solve_data

    def loose(session, data, tol, polish=True):  # the short path's certificate never holds
        outcome = real(session, data, tol, polish)
        return outcome if polish else dataclasses.replace(outcome, status="inaccurate")

    with monkeypatch.context() as patch:
        patch.setattr(program, "solve_data", loose)
        got = forcedist.solve(hexapod(4), "min-max-force", norm="inf", tie_break=False)
    assert got.ok  # the general path's own certificate
    _same(got, _fresh(hexapod(4), "min-max-force", "pyramid",
                      {"norm": "inf", "tie_break": False}), unique=False)


def test_the_short_path_stops_where_it_keeps_giving_way(monkeypatch: pytest.MonkeyPatch) -> None:
    """Where the short path gives way every time (here its tie-break's answer is never
    certified), after SHORT_PATH_MISSES + 1 give-ways it is no longer tried, and the
    answers stay the general path's."""
    from forcedist.formulations import parametrised, program
    from forcedist.formulations.parametrised import SHORT_PATH_MISSES

    formulation = get_formulation("min-max-force")
    assert isinstance(formulation, ConvexFormulation)
    formulation.clear_cache()
    forcedist.solve(hexapod(3), "min-max-force")
    tried = []
    short, certified = parametrised.ConvexFormulation.short_path, program.HotRoute.certified

    def counted(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        tried.append(1)
        return short(self, *args, **kwargs)

    def no_tie(self):  # type: ignore[no-untyped-def]
        return None if self.problem_class == "QP" else certified(self)

    with monkeypatch.context() as patch:
        patch.setattr(parametrised.ConvexFormulation, "short_path", counted)
        patch.setattr(program.HotRoute, "certified", no_tie)
        for seed in range(4, 4 + SHORT_PATH_MISSES + 4):
            got = forcedist.solve(hexapod(seed), "min-max-force")
            assert got.ok
    assert len(tried) == SHORT_PATH_MISSES + 1
    (hot,) = formulation._hot.values()
    assert (hot.hits, hot.misses) == (0, SHORT_PATH_MISSES + 1)
    _same(got, _fresh(hexapod(4 + SHORT_PATH_MISSES + 3), "min-max-force", "pyramid", {}))
