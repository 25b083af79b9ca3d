"""Friction models: the paper's pyramid, polyhedral cones, the exact cone."""

import numpy as np
import pytest

from forcedist.errors import UnknownFrictionError
from forcedist.model.friction import CONE, PYRAMID, FrictionModel, Polyhedral, get_friction


def test_names_and_the_pyramid_is_the_inscribed_four_facet_cone() -> None:
    assert get_friction("pyramid") is PYRAMID and get_friction(None) is PYRAMID
    assert get_friction("polyhedral-4") == Polyhedral(4)
    assert get_friction("polyhedral-8-outer") == Polyhedral(8, outer=True)
    assert get_friction("polyhedral-8-outer").name == "polyhedral-8-outer"
    assert get_friction("cone").name == "cone"
    mu = 0.4
    # equation (10): |ζx| <= mu/sqrt2 ζz and |ζy| <= mu/sqrt2 ζz
    np.testing.assert_allclose(
        PYRAMID.rows(mu),
        [[1, 0, -mu / np.sqrt(2)], [0, 1, -mu / np.sqrt(2)],
         [-1, 0, -mu / np.sqrt(2)], [0, -1, -mu / np.sqrt(2)]], atol=1e-15,
    )
    # its edges at 45 degrees touch the exact cone
    edge = np.array([[mu / 2, mu / 2, 1.0]])
    assert PYRAMID.violation(edge, mu)[0] == pytest.approx(0, abs=1e-15)
    assert CONE.violation(edge, mu)[0] == pytest.approx(0, abs=1e-15)


@pytest.mark.parametrize("name", ["polyhedral-2", "pyramid-8", "polyhedral-x",
                                  "polyhedral-\u0664", "polyhedral-8-inner"])
def test_unknown_names(name: str) -> None:
    """Names that are no model's (the facet count in ASCII digits)."""
    with pytest.raises(UnknownFrictionError, match="polyhedral-K"):
        get_friction(name)


def test_violations_in_newtons() -> None:
    mu = 0.5
    # 10 N tangential, 10 N normal: outside the cone mu = 0.5 by (10 - 5)/sqrt(1.25)
    f = np.array([[10.0, 0, 10.0]])
    assert CONE.violation(f, mu)[0] == pytest.approx(5 / np.sqrt(1.25))
    # pulling on the ground: distance to the cone is the force itself
    assert CONE.violation(np.array([[0, 0, -3.0]]), mu)[0] == pytest.approx(3.0)
    # pyramid facet x: (10 - 0.5/sqrt2 * 10) / |(1, 0, -0.354)|
    m = mu / np.sqrt(2)
    assert PYRAMID.violation(f, mu)[0] == pytest.approx((10 - 10 * m) / np.hypot(1, m))
    assert not CONE.satisfied(f, mu)[0]
    assert PYRAMID.satisfied(np.array([[0.1, 0.1, 1.0]]), mu)[0]


def test_inner_cones_grow_to_the_cone_and_outer_cones_shrink_to_it() -> None:
    rng = np.random.default_rng(0)
    zeta = np.column_stack([rng.normal(0, 1, (2000, 2)), np.ones(2000)])
    mu = 1.0
    in_cone = CONE.satisfied(zeta, mu)
    previous_inner, previous_outer = 0, len(zeta) + 1
    for k in (4, 8, 16, 64, 256):
        inner = Polyhedral(k).satisfied(zeta, mu)
        outer = Polyhedral(k, outer=True).satisfied(zeta, mu)
        assert not np.any(inner & ~in_cone) and not np.any(in_cone & ~outer)
        assert previous_inner <= inner.sum() <= in_cone.sum() <= outer.sum() <= previous_outer
        previous_inner, previous_outer = inner.sum(), outer.sum()
    assert in_cone.sum() - previous_inner <= 5 and previous_outer - in_cone.sum() <= 5


def test_ratio_measures() -> None:
    zeta = np.array([[3.0, 4.0, 10.0], [1.0, 0.0, 0.0]])
    np.testing.assert_allclose(CONE.ratio(zeta), [0.5, np.inf])
    np.testing.assert_allclose(PYRAMID.ratio(zeta)[0], 0.4)


@pytest.mark.parametrize("model", [PYRAMID, CONE])
def test_largest_violation_is_the_largest_of_violation(model: FrictionModel) -> None:
    """The Python-float loops of the pyramid and the cone (verify's, for a few contacts)
    against the array code: equal to the bit for the pyramid, to 1e-14 N for the cone
    (math.hypot against numpy's norm); three components per coefficient or an error."""
    rng = np.random.default_rng(5)
    for _ in range(200):
        n = int(rng.integers(1, 12))
        zeta = rng.normal(0, 100.0, (n, 3)) + [0.0, 0.0, rng.uniform(-50, 200)]
        mus = rng.uniform(0.1, 1.5, n)
        expected = float(model.violation(zeta, mus).max())
        got = model.largest_violation(zeta.reshape(-1).tolist(), mus.tolist())
        if model is PYRAMID:
            assert got == expected
        else:
            assert got == pytest.approx(expected, rel=1e-14, abs=1e-14)
    with pytest.raises(ValueError, match="three per contact"):
        model.largest_violation([1.0, 2.0, 3.0, 4.0], [0.5])
