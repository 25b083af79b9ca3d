"""``forcedist.solve_many``: the same answers as ``forcedist.solve``, as arrays over a batch."""

from __future__ import annotations

import numpy as np
import pytest
from stances import hexapod

import forcedist
from forcedist.errors import InputError, UnknownMethodError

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
