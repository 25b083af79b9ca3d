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
