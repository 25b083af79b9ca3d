"""Option values the closed forms and the LPs refuse, and the extreme ones they take."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import forcedist
from forcedist.bench.stances import asv_six
from forcedist.errors import OptionError


def test_stiffnesses_count_by_their_ratios_even_at_the_float_range_ends() -> None:
    """Variable compliance (eq. 13) depends on the stiffnesses' ratios: stiffnesses of one
    value, from 5e-324 to 1e308, give equal stiffnesses' forces, with no warning; a ratio
    near the range's ends answers as its scaled copy does."""
    stance = asv_six()
    n = stance.n
    equal = forcedist.solve(stance, "variable-compliance", stiffness=[1.0] * n)
    rng = np.random.default_rng(3)
    ratio = rng.uniform(1, 10, n)
    scaled = forcedist.solve(stance, "variable-compliance", stiffness=ratio)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for value in (5e-324, 1e-308, 1e-3, 1e5, 1e308):
            got = forcedist.solve(stance, "variable-compliance", stiffness=[value] * n)
            assert got.status == "optimal"
            np.testing.assert_allclose(got.forces, equal.forces, rtol=0, atol=1e-9)
        for factor in (1e-300, 1e300 / 10):
            got = forcedist.solve(stance, "variable-compliance", stiffness=ratio * factor)
            np.testing.assert_allclose(got.forces, scaled.forces, rtol=0, atol=1e-9)


@pytest.mark.parametrize("bad", [np.ones(6) * (1 + 1j), ["a"] * 6, [1.0] * 5, [1.0, -1.0] * 3,
                                 [1.0] * 5 + [np.nan]])
def test_bad_stiffnesses_are_option_errors(bad: object) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(OptionError, match="stiffness must"):
            forcedist.solve(asv_six(), "variable-compliance", stiffness=bad)


def test_a_reference_is_n_force_vectors_or_their_3n_stack_and_real() -> None:
    stance = asv_six()
    n = stance.n
    rng = np.random.default_rng(4)
    q_a = rng.normal(0, 100, (n, 3))
    as_rows = forcedist.solve(stance, "pseudo-inverse-reference", reference=q_a)
    stacked = forcedist.solve(stance, "pseudo-inverse-reference", reference=q_a.reshape(-1))
    np.testing.assert_array_equal(as_rows.forces, stacked.forces)
    for bad in (q_a.T, q_a[None], q_a.reshape(3, n, 1), q_a + 1j, "x"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with pytest.raises(OptionError, match="reference must be"):
                forcedist.solve(stance, "pseudo-inverse-reference", reference=bad)


@pytest.mark.parametrize("value", [float("-inf"), -1e400, "-inf", 0, -1, 3, True])
def test_norm_refuses_minus_infinity_and_other_numbers(value: object) -> None:
    with pytest.raises(OptionError, match="norm must be inf, 1 or 2"):
        forcedist.solve(asv_six(), "min-max-force", norm=value)


@pytest.mark.parametrize("value", [float("inf"), 1e400, "inf", "Infinity", 1, 2, "2"])
def test_norm_takes_infinity_one_and_two(value: object) -> None:
    assert forcedist.solve(asv_six(), "min-max-force", norm=value).status == "optimal"
