"""The report's arithmetic: the relative difference, grouping by category codes."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from forcedist.reports.data import Groups
from forcedist.reports.numbers import objective_scale, objective_unit, relative_difference


def test_relative_difference_has_a_floor() -> None:
    load = np.array([30000.0, 30000.0, 30000.0])
    a, b = np.array([1e-9, 9000.0, -5.0]), np.array([2e-9, 9000.3, 5.0])
    rel = relative_difference(a, b, load)
    # near zero the load is the scale (no 0.5 for two round-offs), elsewhere the larger value
    np.testing.assert_allclose(rel, [1e-9 / 30000, 0.3 / 30000, 10 / 30000], rtol=1e-9)
    np.testing.assert_allclose(relative_difference(np.array([6e4]), np.array([3e4]),
                                                   np.array([1.0])), [0.5])
    assert objective_unit("min-norm-friction") == "N^2"
    assert objective_unit("min-friction-angle") == "1" and objective_unit("min-max-force") == "N"
    np.testing.assert_allclose(objective_scale("N^2", np.array([3.0])), [9.0])
    np.testing.assert_allclose(objective_scale("1", np.array([3.0])), [1.0])


@pytest.mark.parametrize("seed", [0, 1])
def test_groups_agree_with_pandas(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 5000
    frame = pd.DataFrame({
        "a": pd.Categorical(rng.choice(["x", "y", "z"], n)),
        "b": pd.Categorical(rng.choice(["p", "q", "r", "s"], n), categories=["s", "r", "q",
                                                                              "p", "unused"]),
        "v": np.where(rng.random(n) < 0.1, np.nan, rng.normal(size=n)),
    })
    groups = Groups.of(frame, ("a", "b"))
    expect = frame.groupby(["a", "b"], observed=True)["v"]
    for how, reference in (("median", expect.median()), ("max", expect.max())):
        found = groups.reduce(frame["v"].to_numpy(), how)
        for key, value in reference.items():
            code = next(c for c in groups.present() if groups.names(c) == tuple(key))
            assert np.isclose(found[code], value), (how, key)
    counts = groups.count()
    for key, size in frame.groupby(["a", "b"], observed=True).size().items():
        assert counts[next(c for c in groups.present() if groups.names(c) == tuple(key))] == size
    assert all(groups.names(c)[1] != "unused" for c in groups.present())
    total = groups.sum(np.ones(n))
    assert total.sum() == n
