"""``forcedist.solve_many``: the same answers as ``forcedist.solve``, as arrays over a batch."""

from __future__ import annotations

import numpy as np
import pytest
from stances import hexapod

import forcedist
from forcedist.errors import InputError, StanceError, UnknownMethodError

BATCH = [hexapod(seed=s, n=n) for s, n in ((0, 6), (1, 5), (2, 4), (3, 6), (4, 5))]


@pytest.mark.parametrize("method", ["equilibrating", "pseudo-inverse", "min-max-force",
                                    "feasibility", "min-norm-friction"])
@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_solve_many_equals_solve(method: str, friction: str) -> None:
    # LP optima are not unique: the tie-break makes the forces a function of the stance
    options = {"tie_break": True} if method in ("min-max-force", "feasibility") else {}
    many = forcedist.solve_many(BATCH, method, friction=friction, **options)
    assert len(many) == len(BATCH)
    assert many.forces.shape == (len(BATCH), 6, 3)
    for i, stance in enumerate(BATCH):
        one = forcedist.solve(stance, method, friction=friction, **options)
        got = many[i]
        assert got.status == one.status == many.status[i]
        assert many.n_contacts[i] == stance.n
        assert got.verified == one.verified
        if one.forces is None:
            assert got.forces is None
            continue
        assert got.forces is not None
        # the same problem solved by the same route: agreement to 1e-6 of the load
        np.testing.assert_allclose(got.forces, one.forces, atol=1e-6 * stance.load)
        assert np.isnan(many.forces[i, stance.n:]).all()
        for name in ("max_force", "sum_force", "min_normal_force"):
            assert many.metrics[name][i] == pytest.approx(one.metrics[name],
                                                          abs=1e-6 * stance.load)


def test_solve_many_frame() -> None:
    many = forcedist.solve_many(BATCH, "equilibrating")
    frame = many.to_frame()
    assert list(frame["stance"]) == list(range(len(BATCH)))
    assert list(frame["n_contacts"]) == [s.n for s in BATCH]
    assert (frame["status"] == "optimal").all()
    assert frame["max_force"].to_numpy() == pytest.approx(many.metrics["max_force"])
    assert len(many[1:3]) == 2 and many[-1].status == "optimal"


def test_solve_many_bad_input() -> None:
    with pytest.raises(UnknownMethodError):
        forcedist.solve_many(BATCH, "no-such-method")
    with pytest.raises(InputError, match=r"stances\[1\]"):
        forcedist.solve_many([BATCH[0], "x"], "equilibrating")  # type: ignore[list-item]
    assert len(forcedist.solve_many([], "equilibrating")) == 0


@pytest.mark.parametrize("method", ["equilibrating", "pseudo-inverse", "variable-compliance"])
@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_batched_closed_forms_equal_solve(method: str, friction: str) -> None:
    """The vectorised closed forms against the one-stance formulas (to 1e-9 of the load)."""
    stances = [hexapod(seed=s, n=n) for s in range(12) for n in (4, 5, 6)]
    many = forcedist.solve_many(stances, method, friction=friction)
    for i, stance in enumerate(stances):
        one = forcedist.solve(stance, method, friction=friction)
        assert many.status[i] == one.status and many.verified[i] == one.verified
        assert one.forces is not None
        np.testing.assert_allclose(many.forces[i, : stance.n], one.forces,
                                   atol=1e-9 * stance.load)
        for name, value in one.metrics.items():
            got = many.metrics[name][i]
            if value is None:
                assert np.isnan(got)
            else:
                assert got == pytest.approx(value, rel=1e-9, abs=1e-9 * stance.load)
        for name, value in one.violations.items():
            assert many.violations[name][i] == pytest.approx(value, abs=1e-9 * stance.load)
        assert many[i].extras.keys() == one.extras.keys()


def test_stance_batch_from_arrays_and_bad_rows() -> None:
    """A StanceBatch of arrays; a degenerate stance is an error row, the others solve."""
    base = hexapod(seed=3, n=4)
    positions = np.stack([base.positions] * 3)
    positions[1, :, 1:] = 0.0  # collinear feet (all on the x axis)
    batch = forcedist.StanceBatch.from_arrays(positions, np.stack([base.normals] * 3), 0.4,
                                              np.stack([base.wrench] * 3))
    many = forcedist.solve_many(batch, "equilibrating")
    assert list(many.status) == ["optimal", "error", "optimal"]
    assert "collinear" in (many.messages[1] or "")
    np.testing.assert_allclose(many.forces[0], forcedist.solve(base, "equilibrating").forces,
                               atol=1e-9 * base.load)
    assert batch.stance(2).n == 4
    with pytest.raises(forcedist.errors.StanceError, match="coincide"):
        bad = positions.copy()
        bad[0, 1] = bad[0, 0]
        forcedist.StanceBatch.from_arrays(bad, np.stack([base.normals] * 3), 0.4,
                                          np.stack([base.wrench] * 3))


@pytest.mark.usefixtures("every_group_batched")
def test_a_batch_of_one_shape_solves_on_the_default_route_as_alone() -> None:
    # 12 six-contact stances: one batch on the default route's kept session, certified
    # together; each answer is the one forcedist.solve gives (the same back-end, cold)
    stances = [hexapod(seed=10 + s) for s in range(12)]
    many = forcedist.solve_many(stances, "min-max-force", norm="inf", tie_break=False)
    for i, stance in enumerate(stances):
        one = forcedist.solve(stance, "min-max-force", norm="inf", tie_break=False)
        assert many.status[i] == one.status == "optimal"
        assert many.solver[i] == one.solver
        assert "certified with its batch" in many.extras[i]["certified_by"]
        assert many.objective[i] == pytest.approx(one.objective, rel=1e-9)
        np.testing.assert_allclose(many.forces[i], one.forces, atol=1e-9 * stance.load)


@pytest.mark.usefixtures("every_group_batched")
@pytest.mark.parametrize(("method", "options"), [
    ("min-max-force", {"norm": "inf"}),          # an LP and its tie-break QP (dense P)
    ("feasibility", {"tie_break": False}),
])
def test_batches_one_after_another_keep_no_stale_data(method: str,
                                                      options: dict[str, object]) -> None:
    """A compiled problem keeps its dense batch arrays for the next batch
    (forcedist.solvers.native.batch): batches of 7, 3 and 9 stances of one structure, one
    after the other (smaller, then larger than the kept arrays), answer as solve does."""
    stances = [hexapod(seed=40 + s) for s in range(19)]
    start = 0
    for size in (7, 3, 9):
        part = stances[start:start + size]
        start += size
        many = forcedist.solve_many(part, method, **options)
        for i, stance in enumerate(part):
            one = forcedist.solve(stance, method, **options)
            assert many.status[i] == one.status
            # the batch's own certificate held, on the kept arrays (no rescue)
            assert "(duals, certified with its batch)" in many.extras[i]["certified_by"]
            if one.forces is not None:
                np.testing.assert_allclose(many.forces[i], one.forces, atol=1e-9 * stance.load)


def _random_stances(count: int, seed: int) -> list[forcedist.Stance]:
    """Random stances of 3 to 6 contacts in one list: tilted normals (one along y now and
    then, the foot frame's special case), a friction coefficient per contact, loads with
    sideways force and moment; every fifth collinear (feet on a line) or with no force part
    (a pure moment), which the planar methods refuse."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        n = int(rng.integers(3, 7))
        angles = 2 * np.pi * np.arange(n) / n + rng.uniform(-0.4, 0.4, n)
        radius = rng.uniform(0.4, 2.0, n)
        pos = np.column_stack([radius * np.cos(angles), radius * np.sin(angles),
                               rng.normal(0, 0.2, n)])
        normals = np.column_stack([rng.normal(0, 0.15, (n, 2)), np.ones(n)])
        if i % 7 == 3:
            normals[0] = [0.0, 1.0, 0.0]
        mass = rng.uniform(1.0, 5000.0)
        force = mass * (rng.normal(0, 0.3, 3) + [0, 0, 9.81])
        com = np.array([*rng.normal(0, 0.3, 2), rng.uniform(0.3, 1.5)])
        moment = np.cross(com, force) + rng.normal(0, 0.05, 3) * mass
        if i % 5 == 1:
            pos[:, 1:] = 0.0
            pos[:, 0] = np.linspace(-1.0, 1.0, n)
        if i % 5 == 2:
            force = np.zeros(3)
        mus = rng.uniform(0.2, 1.0, n)
        out.append(forcedist.Stance.from_arrays(pos, normals, mus,
                                                np.concatenate([force, moment])))
    return out


@pytest.mark.parametrize("method", ["pseudo-inverse", "equilibrating", "variable-compliance"])
@pytest.mark.parametrize("friction", ["pyramid", "cone", "polyhedral-8"])
def test_solve_many_of_closed_forms_on_random_mixed_stances_equals_solve(
        method: str, friction: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """solve_many against solve on random stances of 3 to 6 contacts mixed in one call, the
    batch cut into slices of 2 to 6 stances.  Tolerances: forces and violations to 1e-9 of
    the load (absolute), metrics and extras to 1e-9 relative (or 1e-9 of the load); status,
    verified and the reason of a refused stance exactly."""
    import importlib

    monkeypatch.setattr(importlib.import_module("forcedist.solve"), "CLOSED_FORM_SLICE", 13)
    stances = _random_stances(70, seed=sum(map(ord, method + friction)))
    many = forcedist.solve_many(stances, method, friction=friction)
    assert many.forces.shape == (len(stances), 6, 3)
    for i, stance in enumerate(stances):
        got = many[i]
        assert many.n_contacts[i] == stance.n
        assert np.isnan(many.forces[i, stance.n:]).all()
        try:
            one = forcedist.solve(stance, method, friction=friction)
        except StanceError as exn:  # collinear, or no force part: the same reason, an error row
            assert got.status == "error" and got.forces is None
            assert got.message == str(exn)
            continue
        assert got.status == one.status == "optimal"
        assert got.verified == one.verified
        assert one.forces is not None and got.forces is not None
        load = stance.load_scale
        np.testing.assert_allclose(got.forces, one.forces, rtol=0, atol=1e-9 * load)
        for name, value in one.metrics.items():
            if value is None:
                assert got.metrics[name] is None
            else:
                assert got.metrics[name] == pytest.approx(value, rel=1e-9, abs=1e-9 * load)
        for name, value in one.violations.items():
            assert got.violations[name] == pytest.approx(value, abs=1e-9 * load)
        assert got.extras.keys() == one.extras.keys()
        for name, value in one.extras.items():
            np.testing.assert_allclose(got.extras[name], value, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("method", ["pseudo-inverse", "equilibrating", "variable-compliance"])
def test_closed_form_slices_change_no_answer(method: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """A StanceBatch solved in slices of 3 stances (the last of one) gives the answers of one
    slice: statuses, messages and extras the same, numbers to rounding (1e-12 relative, or
    1e-12 of the load; numpy may sum a slice of one stance in another order); the extras
    of the slices stay lazy columns."""
    import importlib

    from forcedist.model.batch import ExtrasColumns

    base = hexapod(seed=5)
    rng = np.random.default_rng(1)
    count = 40
    positions = base.positions[None] + rng.normal(0, 0.05, (count, 6, 3))
    normals = base.normals[None] + rng.normal(0, 0.1, (count, 6, 3))
    wrenches = np.asarray(base.wrench)[None] * (1 + rng.normal(0, 0.05, (count, 6)))
    positions[7, :, 1:] = 0.0  # collinear: an error row for the planar methods
    batch = forcedist.StanceBatch.from_arrays(positions, normals, rng.uniform(0.3, 0.8, 6),
                                              wrenches)
    whole = forcedist.solve_many(batch, method)
    module = importlib.import_module("forcedist.solve")
    monkeypatch.setattr(module, "CLOSED_FORM_SLICE", 3 * 6)
    sliced = forcedist.solve_many(batch, method)
    tol = {"rtol": 1e-12, "atol": 1e-12 * base.load}
    for name in ("status", "verified", "solver", "n_contacts"):
        np.testing.assert_array_equal(getattr(sliced, name), getattr(whole, name))
    for name in ("forces", "objective"):
        np.testing.assert_allclose(getattr(sliced, name), getattr(whole, name), **tol)
    for group in ("metrics", "violations"):
        for key, values in getattr(whole, group).items():
            np.testing.assert_allclose(getattr(sliced, group)[key], values, **tol)
    assert list(sliced.messages) == list(whole.messages)
    for i in range(count):
        a, b = sliced[i].extras, whole[i].extras
        assert a.keys() == b.keys()
        for key in a:
            np.testing.assert_allclose(a[key], b[key], rtol=1e-12)
    if method != "pseudo-inverse":
        assert isinstance(sliced.extras, ExtrasColumns)
        assert whole.status[7] == "error" and "collinear" in (whole.messages[7] or "")


def _verdict_stances(count: int, seed: int) -> list[forcedist.Stance]:
    """Stable and unstable stances of one shape (every third pushed sideways by 0.9 of
    its weight), with a few on a line (collinear feet: not decided in the batch)."""
    out = []
    for i, base in enumerate(_random_stances(count, seed)):
        w = np.array(base.wrench, dtype=float)
        if i % 3 == 0:
            w[0] += 0.9 * abs(w[2])
        out.append(base.with_wrench(w))
    return out


@pytest.mark.usefixtures("every_group_batched")
@pytest.mark.parametrize("friction", ["pyramid", "polyhedral-8", "cone"])
@pytest.mark.parametrize("options", [{"tie_break": False}, {}, {"margin": True}])
def test_batched_verdicts_equal_solve(friction: str, options: dict[str, bool]) -> None:
    """solve_many(feasibility) decides a batch's stances as solve decides each alone
    (stable with forces, unstable with its dual bound, marginal ones and collinear feet
    one by one): statuses and verdicts alike, margins and their bounds to 1e-9 of the
    load, forces to 1e-6 of the load where the tie-break's QP makes them unique (without
    it, any optimal vertex: a warm start may reach another), and every batch-decided
    stance says so."""
    stances = _verdict_stances(60, seed=5)
    many = forcedist.solve_many(stances, "feasibility", friction=friction, **options)
    decided = decidable = 0
    verdicts = set()
    for i, stance in enumerate(stances):
        one = forcedist.solve(stance, "feasibility", friction=friction, **options)
        got = many[i]
        assert got.status == one.status, i
        assert got.extras["verdict"] == one.extras["verdict"], i
        verdicts.add(one.extras["verdict"])
        load = stance.load_scale
        for key in ("margin_N", "margin"):
            a, b = one.extras[key], got.extras[key]
            assert (a is None) == (b is None)
            if a is not None:
                unit = load if key == "margin_N" else 1.0
                assert b == pytest.approx(a, abs=1e-9 * unit)
        for a, b in zip(one.extras["margin_bounds_N"], got.extras["margin_bounds_N"],
                        strict=True):
            assert (a is None) == (b is None)
            if a is not None:
                assert b == pytest.approx(a, abs=1e-9 * load)
        if one.forces is not None:
            assert got.forces is not None
            if options.get("tie_break") is not False:  # else any vertex of the margin LP
                np.testing.assert_allclose(got.forces, one.forces, atol=1e-6 * stance.load)
        if "certified with its batch" in str(got.extras.get("certified_by")):
            decided += 1
            if got.status == "infeasible":
                assert not options.get("margin")  # the Farkas ray is checked alone
        if options.get("margin") and one.status == "infeasible":
            mine, theirs = got.extras["certificate"], one.extras["certificate"]
            assert mine.keys() == theirs.keys()
            if "check" in theirs:
                assert mine["check"]["checked"] == theirs["check"]["checked"]
                assert mine["check"]["work"] == pytest.approx(theirs["check"]["work"],
                                                              rel=1e-9)
        collinear = np.linalg.matrix_rank(stance.positions - stance.centroid) < 2
        if not collinear and (one.extras["verdict"] == "stable" or (
                one.extras["verdict"] == "unstable" and not options.get("margin"))):
            decidable += 1
    assert verdicts >= {"stable", "unstable"}
    assert decided >= 0.9 * decidable  # nearly all that the batch can decide


def test_balanced_margins_of_a_batch_equal_the_primal_proof() -> None:
    """balanced_margins_batch against primal_proof stance by stance (1e-12 of the load),
    and collinear feet left undecided."""
    from forcedist.model.certificates import balanced_margins_batch, primal_proof
    from forcedist.model.stance_batch import StanceBatch

    rng = np.random.default_rng(3)
    for n in (3, 4, 6):
        stances = [s for s in _random_stances(80, seed=n) if s.n == n]
        batch = StanceBatch.from_stances(stances)
        forces = np.stack([s.normals * s.load_scale / s.n for s in stances])
        forces += rng.normal(0, 0.05, forces.shape) * batch.load_scale[:, None, None]
        for friction in ("pyramid", "cone", "polyhedral-6-outer"):
            model = forcedist.get_friction(friction)
            margins, ok, hard = balanced_margins_batch(batch, model, forces)
            assert (hard == 0.0).all()
            for i, stance in enumerate(stances):
                collinear = np.linalg.matrix_rank(stance.positions - stance.centroid) < 2
                if collinear:
                    assert not ok[i]
                    continue
                assert ok[i]
                proof = primal_proof(stance, model, forces[i])
                assert margins[i] == pytest.approx(proof.margin_N,
                                                   abs=1e-12 * stance.load_scale)


def _limited(stance: forcedist.Stance, fraction: float, which: tuple[int, ...]) -> forcedist.Stance:
    """The stance with a normal-force limit of ``fraction`` of its load on contacts ``which``."""
    from forcedist.model.stance import Contact

    limit = fraction * stance.load_scale
    return forcedist.Stance(tuple(
        Contact(c.name, c.position, c.normal, c.mu, limit if i in which else None)
        for i, c in enumerate(stance.contacts)), wrench=stance.wrench, mu=stance.mu)


@pytest.mark.usefixtures("every_group_batched")
@pytest.mark.parametrize(("method", "options"), [
    ("min-max-force", {"norm": "inf", "tie_break": False}), ("min-max-force", {}),
    ("feasibility", {"tie_break": False}), ("feasibility", {}), ("min-norm-friction", {}),
    ("equilibrating", {}), ("pseudo-inverse", {})])
def test_stances_with_normal_limits_are_batched_and_equal_solve(
        method: str, options: dict[str, object]) -> None:
    """Stances whose contacts have normal-force limits go through the batch paths (grouped
    by which contacts are limited) and answer as solve does: statuses, verdicts, the
    normal-limit violations, forces to 1e-6 of the load (an LP without its tie-break:
    the objective to 1e-9 relative, any optimal vertex); the optimisers keep the limits
    (0.17 of the load on a six-legged stance: some bind, some cannot hold the load), the
    closed forms report them."""
    stances = []
    for k in range(24):
        base = hexapod(seed=40 + k)
        which = (0, 1, 2, 3, 4, 5) if k % 3 else (1, 4)
        stances.append(_limited(base, 0.17 if k % 2 else 0.35, which))
    stances.append(hexapod(seed=99))  # no limits: a group of its own
    many = forcedist.solve_many(stances, method, **options)
    batched = binding = 0
    for i, stance in enumerate(stances):
        one = forcedist.solve(stance, method, **options)
        got = many[i]
        assert got.status == one.status, i
        assert got.verified == one.verified, i
        if "verdict" in one.extras:
            assert got.extras["verdict"] == one.extras["verdict"], i
        for key, value in one.violations.items():
            assert got.violations[key] == pytest.approx(value, abs=1e-6 * stance.load), key
        if one.forces is not None:
            assert got.forces is not None
            if options.get("tie_break") is not False:  # else any optimal vertex
                np.testing.assert_allclose(got.forces, one.forces, atol=1e-6 * stance.load)
            else:
                assert got.objective == pytest.approx(one.objective, rel=1e-9), i
            normal = np.einsum("ij,ij->i", one.forces, stance.normals)
            binding += bool(np.any(normal > stance.max_normal_forces - 1e-6 * stance.load))
        extras = got.extras or {}
        batched += "certified with its batch" in str(extras.get("certified_by", "")) or (
            not forcedist.get_formulation(method).optimiser)
    assert batched >= 20
    if forcedist.get_formulation(method).optimiser and method != "feasibility":
        assert binding >= 1  # the limits hold the answers somewhere


def test_a_stance_batch_keeps_normal_limits() -> None:
    """from_stances stacks the limits (inf where none), views and stances keep them, row
    slices slice them; bad limits are refused with the stance and contact named."""
    from forcedist.model.stance_batch import StanceBatch

    stances = [_limited(hexapod(seed=s), 0.3, (0, 2)) for s in range(3)]
    batch = StanceBatch.from_stances(stances)
    assert batch.has_limits and batch.max_normal_forces is not None
    assert batch.max_normal_forces.shape == (3, 6)
    for i, stance in enumerate(stances):
        np.testing.assert_array_equal(batch.max_normal_forces[i], stance.max_normal_forces)
        view = batch.view(i)
        assert view.has_limits
        np.testing.assert_array_equal(view.max_normal_forces, stance.max_normal_forces)
        assert [c.max_normal_force for c in view.contacts] == [
            c.max_normal_force for c in stance.contacts]
        full = batch.stance(i)
        assert [c.max_normal_force for c in full.contacts] == [
            c.max_normal_force for c in stance.contacts]
    part = batch._rows(1, 3)
    assert part.max_normal_forces is not None and part.max_normal_forces.shape == (2, 6)
    assert not StanceBatch.from_stances([hexapod(seed=1)]).has_limits
    bad = np.array(batch.max_normal_forces)
    bad[1, 3] = -1.0
    with pytest.raises(StanceError, match="stance 1: contact 3: max_normal_force"):
        StanceBatch(batch.positions, batch.normals, batch.mus, batch.wrenches,
                    max_normal_forces=bad)
    with pytest.raises(forcedist.errors.StanceFormatError, match=r"\(3, 6\)"):
        StanceBatch(batch.positions, batch.normals, batch.mus, batch.wrenches,
                    max_normal_forces=np.ones((3, 5)))


@pytest.mark.usefixtures("every_group_batched")
@pytest.mark.parametrize(("method", "options"), [
    ("min-norm-friction", {}),
    ("min-max-force", {"norm": "inf", "solver": "native:daqp"}),
    ("min-max-force", {"norm": "inf"})])
def test_daqp_takes_a_batch_in_one_call(monkeypatch: pytest.MonkeyPatch, method: str,
                                        options: dict[str, object]) -> None:
    """solve_many's DAQP solves (a QP, an LP and the tie-breaks after it, the tie-breaks
    of the simplex's LP) go through DAQP's C entry point in one kernel call per batch,
    never one solve at a time, and answer as forcedist.solve does (DAQP keeps no state:
    the forces bitwise where DAQP has the last word, else to 1e-9 of the load)."""
    from forcedist.solvers.native import daqp_

    if daqp_.c_path() is None:
        pytest.skip("no kernel (FORCEDIST_KERNEL=0) or no DAQP entry here "
                    "(see daqp_.C_API_VERSIONS): DAQP's batch call is the kernel's")
    stances = [hexapod(seed=70 + k) for k in range(12)]
    forcedist.solve_many(stances[:2], method, **options)  # the structure compiled
    calls: list[int] = []
    solve = daqp_.DaqpSession.solve

    def counted(self: object, data: object) -> object:
        calls.append(1)
        return solve(self, data)  # type: ignore[arg-type]

    monkeypatch.setattr(daqp_.DaqpSession, "solve", counted)
    many = forcedist.solve_many(stances, method, **options)
    assert calls == []
    monkeypatch.setattr(daqp_.DaqpSession, "solve", solve)
    for i, stance in enumerate(stances):
        one = forcedist.solve(stance, method, **options)
        assert many[i].status == one.status == "optimal", i
        assert "certified with its batch" in many[i].extras["certified_by"]
        np.testing.assert_allclose(many[i].forces, one.forces, rtol=0,
                                   atol=1e-9 * stance.load)


def test_a_small_group_goes_one_by_one() -> None:
    """Fewer than BATCH_FROM stances of a shape (its problem class's) as Stance objects,
    or BATCH_FROM_ARRAYS as a StanceBatch, are solved one by one by forcedist.solve (its
    answers, to 1e-9 of the load: the QP's optimum is unique, and a warm start from
    another stance may round it differently, and its records); with the rule at 2 the
    same stances are a batch, and a closed form is a batch at any size."""
    import sys

    from forcedist.model.stance_batch import StanceBatch

    rule = sys.modules["forcedist.solve"].BATCH_FROM["QP"]
    stances = [hexapod(seed=s, n=6) for s in range(3)]
    assert len(stances) < rule
    many = forcedist.solve_many(stances, "min-norm-friction")
    for i, stance in enumerate(stances):
        one = forcedist.solve(stance, "min-norm-friction")
        got = many[i]
        assert got.status == one.status == "optimal"
        assert got.forces is not None and one.forces is not None
        np.testing.assert_allclose(got.forces, one.forces, rtol=0, atol=1e-9 * stance.load)
        assert got.objective == pytest.approx(one.objective, rel=1e-9)
        assert got.solver == one.solver
        assert "batch" not in got.extras["certified_by"]
    as_batch = forcedist.solve_many(StanceBatch.from_stances(stances), "min-norm-friction")
    np.testing.assert_allclose(as_batch.forces, many.forces, rtol=0,
                               atol=1e-9 * stances[0].load)
    assert not any("batch" in as_batch[i].extras["certified_by"] for i in range(len(stances)))
    module = sys.modules["forcedist.solve"]
    assert len(stances) < module.BATCH_FROM_ARRAYS
    saved, module.BATCH_FROM_ARRAYS = module.BATCH_FROM_ARRAYS, 2
    try:
        batched = forcedist.solve_many(StanceBatch.from_stances(stances), "min-norm-friction")
    finally:
        module.BATCH_FROM_ARRAYS = saved
    assert all("certified with its batch" in batched[i].extras["certified_by"]
               for i in range(len(stances)))
    np.testing.assert_allclose(batched.forces, many.forces, atol=1e-6 * stances[0].load)
    closed = forcedist.solve_many(stances, "equilibrating")
    assert closed.status.tolist() == ["optimal"] * len(stances)


@pytest.mark.usefixtures("every_group_batched")
@pytest.mark.parametrize(("method", "options"), [
    ("min-max-force", {"norm": "inf", "tie_break": False}),
    ("min-max-force", {"norm": "inf", "tie_break": True}),
    ("feasibility", {"tie_break": False}),
])
def test_the_gathered_simplex_batch_is_the_dense_batch(method: str, options: dict) -> None:
    """A batch on forcedist's simplex made, solved and certified instance by instance
    (SimplexSession.solve_gathered, one kernel call) gives what the dense batch's path
    gives (batch_data, lp_solve, certify_many): the same data and warm starts, so the
    same answers bitwise, the same statuses and records."""
    import sys

    from forcedist.bench.stances import asv_six, perturbed
    from forcedist.model.stance_batch import StanceBatch
    from forcedist.solvers.native import simplex_

    stances = perturbed(asv_six(), 40, seed=11)
    if method == "feasibility":
        from forcedist.bench.solve import gravity_only

        stances = [gravity_only(s) for s in stances]
    batch = StanceBatch.from_stances(stances)
    formulation = sys.modules["forcedist.formulations.base"].get_formulation(method)
    formulation.cold_start()
    gathered = forcedist.solve_many(batch, method, threads=1, **options)
    assert any("certified with its batch" in str(e.get("certified_by"))
               for e in gathered.extras if e)
    original = simplex_.SimplexSession.solve_gathered
    simplex_.SimplexSession.solve_gathered = lambda self, native, sources: None  # type: ignore
    try:
        formulation.cold_start()
        dense = forcedist.solve_many(batch, method, **options)
    finally:
        simplex_.SimplexSession.solve_gathered = original  # type: ignore[method-assign]
    assert gathered.status.tolist() == dense.status.tolist()
    np.testing.assert_array_equal(gathered.forces, dense.forces)
    np.testing.assert_array_equal(gathered.objective, dense.objective)
    assert [e.get("certified_by") if e else None for e in gathered.extras] == [
        e.get("certified_by") if e else None for e in dense.extras]


@pytest.mark.parametrize(("method", "options"), [
    ("min-max-force", {"norm": "inf", "tie_break": False}),
    ("min-max-force", {"norm": "inf", "tie_break": True}),
    ("feasibility", {"tie_break": False}),
])
def test_a_simplex_batch_on_threads_is_the_batch_on_one(method: str, options: dict) -> None:
    """The gathered simplex batch split over threads (runs of consecutive stances, each
    warm-started on its own) gives the one-thread batch's statuses and certificates, its
    objectives to 1e-9 of the load and, where the optimum is unique (the tie-break's
    forces, the verdict's margin), its answers to 1e-7 of the load; after either, solve
    on the last stance (the kept sessions' warm starts as the threads left them) gets
    the batch's last objective."""
    import sys

    from forcedist.bench.stances import asv_six, perturbed
    from forcedist.model.stance_batch import StanceBatch

    stances = perturbed(asv_six(), 120, seed=5)
    if method == "feasibility":
        from forcedist.bench.solve import gravity_only

        stances = [gravity_only(s) for s in stances]
    batch = StanceBatch.from_stances(stances)
    formulation = sys.modules["forcedist.formulations.base"].get_formulation(method)
    scale = float(np.abs(stances[0].wrench).max())
    answers = {}
    for threads in (1, 2, 3):
        formulation.cold_start()
        got = forcedist.solve_many(batch, method, threads=threads, **options)
        assert any("certified with its batch" in str(e.get("certified_by"))
                   for e in got.extras if e)
        answers[threads] = got
        last = forcedist.solve(stances[-1], method, **options)
        assert last.status == got.status[-1]
        np.testing.assert_allclose(last.objective, got.objective[-1], rtol=0,
                                   atol=1e-9 * scale)
    one = answers[1]
    assert (one.status == "optimal").sum() > 100
    for threads in (2, 3):
        other = answers[threads]
        assert other.status.tolist() == one.status.tolist()
        assert other.verified.tolist() == one.verified.tolist()
        np.testing.assert_allclose(other.objective, one.objective, rtol=0,
                                   atol=1e-9 * scale)
        if options.get("tie_break") or method == "feasibility":
            np.testing.assert_allclose(other.forces, one.forces, rtol=0, atol=1e-7 * scale)


def test_threads_must_be_a_positive_count() -> None:
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(InputError, match="threads"):
            forcedist.solve_many([hexapod()], "min-max-force", threads=bad)


def test_lazy_extras_rows() -> None:
    """LazyExtras: rows None until set, a put's rows made by its maker from their place,
    a later set overriding; slices, negative indices, and pickling as the list."""
    import pickle

    from forcedist.model.batch import LazyExtras

    extras = LazyExtras(5)
    assert list(extras) == [None] * 5
    extras.put(np.array([1, 3, 4]), lambda k: {"k": k})
    extras[0] = {"given": True}
    assert list(extras) == [{"given": True}, {"k": 0}, None, {"k": 1}, {"k": 2}]
    extras[3] = None
    assert extras[-1] == {"k": 2} and extras[1:4] == [{"k": 0}, None, None]
    assert extras[1] is not extras[1]  # a fresh dict at each read
    with pytest.raises(IndexError):
        extras[5]
    extras.put(np.array([2]), _Maker())
    assert pickle.loads(pickle.dumps(extras)) == list(extras)


class _Maker:
    def __call__(self, k: int) -> dict:
        return {"made": k}


@pytest.mark.parametrize(("method", "options"), [
    ("min-max-force", {"norm": "inf", "tie_break": True}),
    ("feasibility", {"tie_break": False}),
])
def test_a_batchs_extras_are_the_one_by_one_extras(method: str, options: dict) -> None:
    """The extras of an optimiser's batch (made when read) hold what solve's hold for the
    same stance: the certificate's source (a batch's), the scale (1e-12 relative), the
    cache flag, the tie-break's route, the verdict's words and margins (1e-6 of the load);
    the Solutions pickle with them."""
    import pickle

    from forcedist.bench.stances import asv_six, perturbed

    stances = perturbed(asv_six(), 100, seed=2)
    if method == "feasibility":
        from forcedist.bench.solve import gravity_only

        stances = [gravity_only(s) for s in stances]
    many = forcedist.solve_many(stances, method, **options)
    batch_rows = [i for i, e in enumerate(many.extras)
                  if e and "certified with its batch" in e["certified_by"]]
    assert len(batch_rows) > 80
    scale = stances[0].load_scale
    for i in batch_rows[::7]:
        ours, theirs = many[i].extras, forcedist.solve(stances[i], method, **options).extras
        assert ours["cached"] is True
        assert ours["certified_by"].startswith(many.solver[i] + " (")
        for key in ("force_N", "length_m", "origin_m"):
            np.testing.assert_allclose(ours["scale"][key], theirs["scale"][key], rtol=1e-12)
        if options.get("tie_break"):
            assert ours["tie_break"]["status"] == "optimal"
            assert ours["tie_break"]["solver"] == theirs["tie_break"]["solver"]
        if method == "feasibility":
            for key in ("verdict", "force_closure", "verdict_proof"):
                assert ours[key] == theirs[key]
            np.testing.assert_allclose(ours["margin_N"], theirs["margin_N"], rtol=0,
                                       atol=1e-6 * scale)
            np.testing.assert_allclose(ours["margin"] * ours["scale"]["force_N"],
                                       ours["margin_N"], rtol=1e-12)
    again = pickle.loads(pickle.dumps(many))
    assert list(again.extras) == list(many.extras)


def test_the_batch_rule_by_method_and_class() -> None:
    """A method's own crossover (BATCH_FROM_METHOD: the LP verdict's) before its problem
    class's (BATCH_FROM): the verdict under the pyramid, LP (c), the verdict under the
    cone (an SOCP: the class's)."""
    import sys

    from forcedist.formulations.base import get_formulation
    from forcedist.model.friction import get_friction

    module = sys.modules["forcedist.solve"]
    rule = module._batch_from
    pyramid, cone = get_friction("pyramid"), get_friction("cone")
    assert rule(get_formulation("feasibility"), pyramid, {}) == module.BATCH_FROM_METHOD[
        ("feasibility", "LP")]
    assert rule(get_formulation("min-max-force"), pyramid, {"norm": "inf"}) == \
        module.BATCH_FROM["LP"]
    assert rule(get_formulation("feasibility"), cone, {}) == module.BATCH_FROM["SOCP"]
