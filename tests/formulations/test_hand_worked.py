"""Hand-worked cases, one or more per formulation: optima known on paper.

The common scene: four feet at the corners (±a, ±a, 0) of a square on flat ground,
mu = 0.5, a static load W at the centre (vertical), so that by symmetry and convexity the
optimum is worked out below each test's docstring.  m = mu/√2 is the pyramid's mu_eff.
"""

from __future__ import annotations

import numpy as np
import pytest

import forcedist
from forcedist import Stance

A, MU, W = 0.5, 0.5, 1000.0
M = MU / np.sqrt(2)
SQUARE = np.array([[A, A, 0.0], [A, -A, 0.0], [-A, A, 0.0], [-A, -A, 0.0]])
UP = np.tile([0.0, 0.0, 1.0], (4, 1))


def square(fx: float = 0.0, com_x: float = 0.0) -> Stance:
    force = np.array([fx, 0.0, W])
    com = np.array([com_x, 0.0, 0.0])
    return Stance.from_arrays(SQUARE, UP, MU, np.concatenate([force, np.cross(com, force)]))


@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_min_max_force_square(friction: str) -> None:
    """sum F_z = W over four feet: max >= W/4, reached by W/4 each."""
    sol = forcedist.solve(square(), "min-max-force", friction=friction)
    assert sol.objective == pytest.approx(W / 4, rel=1e-7)
    np.testing.assert_allclose(sol.forces[:, 2], W / 4, rtol=1e-6)


@pytest.mark.parametrize(("friction", "norm"), [("pyramid", 1), ("pyramid", "inf"), ("cone", 2)])
def test_min_sum_force_square(friction: str, norm: object) -> None:
    """Every norm is >= F_z, so the sum is >= W, reached by any vertical distribution."""
    sol = forcedist.solve(square(), "min-sum-force", friction=friction, norm=norm)
    assert sol.objective == pytest.approx(W, rel=1e-7)


def test_min_norm_friction_square() -> None:
    """Sum of squares with sum F_z = W: W/4 each, objective 4 (W/4)^2 = W^2/4."""
    sol = forcedist.solve(square(), "min-norm-friction", friction="pyramid")
    assert sol.objective == pytest.approx(W**2 / 4, rel=1e-7)


def test_min_norm_friction_is_the_pseudo_inverse_when_that_is_valid() -> None:
    stance = square(fx=0.1 * W, com_x=0.05)
    pinv = forcedist.solve(stance, "pseudo-inverse", friction="cone")
    assert pinv.verified
    sol = forcedist.solve(stance, "min-norm-friction", friction="cone")
    np.testing.assert_allclose(sol.forces, pinv.forces, atol=1e-6 * W)


@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_max_margin_square(friction: str) -> None:
    """Vertical forces f_i: slack m f_i/√(1+m²) (unit pyramid rows) or mu f_i/√(1+mu²)
    (the Euclidean distance to the cone's surface).

    Tangential forces only lower one of each pair of rows, so the optimum is f_i = W/4.
    """
    sol = forcedist.solve(square(), "max-margin", friction=friction)
    m = M if friction == "pyramid" else MU
    expected = m * W / 4 / np.sqrt(1 + m**2)
    assert sol.objective == pytest.approx(expected, rel=1e-7)


@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_feasibility_margin_square(friction: str) -> None:
    """The margin is max-margin's optimum divided by the load."""
    sol = forcedist.solve(square(), "feasibility", friction=friction, margin=True)
    assert sol.status == "optimal"
    m = M if friction == "pyramid" else MU
    expected = m / 4 / np.sqrt(1 + m**2)
    assert sol.extras["margin"] == pytest.approx(expected, rel=1e-7)
    assert sol.extras["margin_N"] == pytest.approx(expected * W, rel=1e-7)
    assert sol.extras["verdict"] == "stable"
    assert sol.extras["force_closure"] is False and "certificate" not in sol.extras


def test_feasibility_certificate_tips_about_the_edge() -> None:
    """The centre of mass beyond the edge x = a: the twist is a rotation about that edge."""
    stance = square(com_x=1.5 * A)
    sol = forcedist.solve(stance, "feasibility", friction="pyramid", margin=True)
    assert sol.status == "infeasible" and sol.extras["margin"] < 0
    twist = sol.extras["certificate"]["twist"]
    assert twist["kind"] == "tip"
    np.testing.assert_allclose(np.abs(twist["direction"]), [0.0, 1.0, 0.0], atol=1e-6)
    assert twist["point"][0] == pytest.approx(A, abs=1e-6)
    assert twist["point"][2] == pytest.approx(0.0, abs=1e-6)
    assert twist["pitch"] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("friction", ["pyramid", "cone"])
def test_min_friction_angle_square(friction: str) -> None:
    """Lateral load F_x at the centroid: sum |F_t| >= F_x and |F_t,i| <= r F_z,i give r >= F_x/W,
    reached by F_i = (F_x, 0, W)/4 (largest component = Euclidean here)."""
    sol = forcedist.solve(square(fx=0.15 * W), "min-friction-angle", friction=friction)
    assert sol.status == "optimal"
    lo, hi = sol.extras["bracket"]  # certified: the lower end by a dual bound
    assert sol.extras["bracket_certified"] and hi - lo <= 1e-5 * hi
    assert lo - 1e-9 <= 0.15 <= hi + 1e-9
    assert sol.objective == hi == pytest.approx(0.15, rel=1e-6)
    assert sol.extras["solves"] <= 20  # the secant, not 22 bisections


@pytest.mark.parametrize(("fx", "status"), [(0.2, "optimal"), (0.5, "infeasible")])
def test_interaction_lp_square(fx: float, status: str) -> None:
    """Load (F_x, 0, W) at the centroid: method (a) gives (F_x, 0, W)/4 per foot.

    F_x/W = 0.2 < m = 0.354: valid already, no interaction forces (objective 0).
    F_x/W = 0.5 > m: on flat ground, interaction forces (zero sum) cannot lower the total
    tangential load, so no valid set exists.
    """
    stance = square(fx=fx * W)
    sol = forcedist.solve(stance, "interaction-lp", friction="pyramid")
    assert sol.status == status
    if status == "optimal":
        assert sol.objective == pytest.approx(0.0, abs=1e-7 * W)
        np.testing.assert_allclose(sol.forces, np.tile([fx * W, 0, W], (4, 1)) / 4,
                                   atol=1e-6 * W)
