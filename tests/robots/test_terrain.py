"""Terrain heights, gradients and normals."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from forcedist.errors import InputError, UnknownNameError
from forcedist.robots import make_terrain

TERRAINS = [("flat", {}), ("slope", {"angle_deg": 15, "direction_deg": 30}),
            ("steps", {}), ("rough", {}), ("rough", {"rms": 0.2, "correlation_length": 0.5})]


@pytest.mark.parametrize(("name", "params"), TERRAINS)
@settings(derandomize=True, deadline=None, max_examples=25)
@given(x=st.floats(-20, 20), y=st.floats(-20, 20))
def test_normals_are_unit_and_match_finite_differences(name, params, x, y) -> None:
    terrain = make_terrain(name, seed=3, **params)
    n = terrain.normal(x, y)
    np.testing.assert_allclose(np.linalg.norm(n), 1.0, rtol=1e-12)
    assert n[2] > 0
    h = 1e-5
    if name == "steps":  # piecewise constant: differences across a riser are not a slope
        np.testing.assert_allclose(n, [0, 0, 1])
        return
    hx = (terrain.height(x + h, y) - terrain.height(x - h, y)) / (2 * h)
    hy = (terrain.height(x, y + h) - terrain.height(x, y - h)) / (2 * h)
    expected = np.array([-hx, -hy, 1.0]) / np.linalg.norm([-hx, -hy, 1.0])
    np.testing.assert_allclose(n, expected, atol=1e-7)


def test_rough_terrain_is_seeded_with_the_documented_statistics() -> None:
    a, b, c = (make_terrain("rough", seed=s) for s in (0, 0, 1))
    x, y = np.meshgrid(np.linspace(-30, 30, 121), np.linspace(-30, 30, 121))
    ha, hb, hc = a.height(x, y), b.height(x, y), c.height(x, y)
    np.testing.assert_array_equal(ha, hb)
    assert not np.allclose(ha, hc)
    # RMS height 0.10 m (sampled over 60 x 60 m: within 15 %)
    assert abs(np.sqrt(np.mean(ha**2)) - 0.10) < 0.015
    # covariance sigma^2 exp(-r^2 / l^2) with l = 1 m: correlation exp(-1) at 1 m lag
    lag = 2  # grid step 0.5 m
    rho = np.mean(ha[:, :-lag] * ha[:, lag:]) / np.mean(ha**2)
    assert abs(rho - np.exp(-1.0)) < 0.1
    # RMS slope per axis sqrt(2) sigma / l
    g = a.gradient(x, y)
    assert abs(np.sqrt(np.mean(g[..., 0] ** 2)) - np.sqrt(2) * 0.10) < 0.03


def test_slope_and_steps_geometry() -> None:
    slope = make_terrain("slope", angle_deg=20)
    np.testing.assert_allclose(slope.height(2.0, 5.0), 2.0 * np.tan(np.radians(20)))
    np.testing.assert_allclose(slope.normal(0, 0), [-np.sin(np.radians(20)), 0,
                                                   np.cos(np.radians(20))])
    steps = make_terrain("steps", rise=0.3, run=1.5, start=1.0)
    np.testing.assert_allclose(steps.height([0.0, 0.99, 1.0, 2.4, 2.5, 4.1], 0.0),
                               [0, 0, 0.3, 0.3, 0.6, 0.9])
    assert make_terrain("flat", level=0.5).height(3.0, 4.0) == 0.5


def test_bad_terrain_requests() -> None:
    with pytest.raises(UnknownNameError, match="rough"):
        make_terrain("lunar")
    with pytest.raises(InputError):
        make_terrain("rough", rms=-1.0)
    with pytest.raises(InputError):
        make_terrain("flat", bumpiness=3)


@pytest.mark.parametrize(("name", "params"), TERRAINS)
def test_scaled_terrain_is_geometrically_similar(name, params) -> None:
    terrain = make_terrain(name, seed=2, **params)
    small = terrain.scaled(0.2)
    x, y = np.meshgrid(np.linspace(-3.03, 3.03, 13), np.linspace(-2, 2, 9))  # off the risers
    np.testing.assert_allclose(small.height(0.2 * x, 0.2 * y), 0.2 * terrain.height(x, y),
                               atol=1e-12)
    np.testing.assert_allclose(small.normal(0.2 * x, 0.2 * y), terrain.normal(x, y), atol=1e-12)
    with pytest.raises(InputError):
        terrain.scaled(0.0)


def test_steps_footholds_keep_off_the_risers() -> None:
    steps = make_terrain("steps", rise=0.3, run=1.6, start=1.0)
    assert steps.foothold(0.5, 2.0) == (0.5, 2.0)  # before the stairs, far from the riser
    assert steps.foothold(1.8, 0.0) == (1.8, 0.0)  # mid-tread
    np.testing.assert_allclose(steps.foothold(0.95, 0.0), (0.8, 0.0))  # just before a riser
    np.testing.assert_allclose(steps.foothold(2.65, 0.0), (2.8, 0.0))  # just after one
    for x in np.linspace(0.0, 8.0, 161):
        fx, _ = steps.foothold(float(x), 0.0)
        k = (fx - 1.0) / 1.6
        assert abs(k - round(k)) * 1.6 >= 0.2 - 1e-12 or fx < 1.0 - 0.2
    rough = make_terrain("rough")
    assert rough.foothold(1.234, -5.0) == (1.234, -5.0)


def test_terrain_parameters_are_checked_and_documented() -> None:
    """Every parameter: the README's table gives its range; a bad name, type or value is an
    InputError naming it (issue 13: `roughness=1` and `rms=abc` gave TypeErrors)."""
    from pathlib import Path

    from forcedist import arguments
    from forcedist.robots.terrain import MAX_SEED, PARAMETERS, TERRAINS, check_terrain_params

    assert set(PARAMETERS) == set(TERRAINS) and arguments.MAX_SEED == MAX_SEED
    readme = (Path(__file__).parents[2] / "forcedist" / "robots" / "README.md").read_text()
    for name, table in PARAMETERS.items():
        defaults = TERRAINS[name]()
        for key, (kind, lo, hi, _unit) in table.items():
            assert f"| `{name}` | `{key}` | " in readme, key
            assert lo <= getattr(defaults, key) <= hi
            check_terrain_params(name, {key: kind(lo)})
            check_terrain_params(name, {key: kind(hi)})
            for bad in ("abc", True, None, [1], float("nan"), hi + 1, lo - 1):
                with pytest.raises(InputError, match=key):
                    check_terrain_params(name, {key: bad})
        with pytest.raises(InputError, match="valid parameters"):
            check_terrain_params(name, {"roughness": 1})
    with pytest.raises(InputError, match="modes must be an integer"):
        make_terrain("rough", modes=2.5)
    for seed in (-1, 2**32, 1.5, True):
        with pytest.raises(InputError, match="seed"):
            make_terrain("rough", seed=seed)
