"""Region areas against an independent projection (720 support functions, inner and outer).

The independent projection (``independent.py``: highspy LPs, Clarabel SOCPs, its
own rows) gives the support value h(d) in 720 directions.  The region's inner
polygon must lie inside the true region and its outer polygon contain it, so at
every direction h_inner(d) <= h(d) <= h_outer(d) (to 1e-6 of the stance size: the
solvers' accuracy).  The area is the issue's target: within 0.1 % of the
independent inner polygon's (whose own error is its missed corners, below 1e-4
on these stances; its outer polygon is looser, first order in the 0.5 degree
step, and only bounds the area from above).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from regions.independent import directions, independent_region
from regions.rcases import body_stances, hexapod, square, walk_stances

import forcedist
from forcedist import Stance

FRICTIONS = ["pyramid", "polyhedral-8", "polyhedral-8-outer", "cone"]
COUNT = 720
#: Target of issue 12: the area within 0.1 % of the independent projection's.
AREA_TOL = 1e-3
#: Support values agree to this fraction of the stance size (LP/SOCP tolerances).
SUPPORT_TOL = 1e-6


def check_against_independent(stance: Stance, friction: str) -> tuple[float, float]:
    """Assert the support sandwich and the area target; return (area, independent area)."""
    region = forcedist.support_region(stance, friction=friction)
    ind = independent_region(stance, friction, COUNT)
    if ind is None:
        assert region.empty
        return 0.0, 0.0
    assert region.status == "ok" and region.converged
    D = directions(COUNT)
    eps = SUPPORT_TOL * region.length
    inner = (D @ region.vertices.T).max(axis=1)
    outer = (D @ region.outer.T).max(axis=1)
    assert np.all(inner <= ind.offsets + eps), np.max(inner - ind.offsets)
    assert np.all(ind.offsets <= outer + eps), np.max(ind.offsets - outer)
    assert abs(region.area - ind.inner_area) <= AREA_TOL * ind.inner_area
    # inner <= true <= outer, to the solvers' accuracy on the boundary (SUPPORT_TOL)
    assert region.area <= ind.outer_area * (1 + SUPPORT_TOL)
    assert region.outer_area >= ind.inner_area * (1 - SUPPORT_TOL)
    return region.area, ind.inner_area


CASES = {
    "square": lambda: square(),
    "square-accelerating": lambda: square(acceleration=(2.0, 1.0, 0.5)),
    "hexapod-6": lambda: hexapod(0),
    "hexapod-3": lambda: hexapod(2, n=3),
    "hexapod-4-slippery": lambda: hexapod(1, n=4, mu=0.25),
    "walk-5-torque-limits": lambda: walk_stances()[0],
    "walk-4-torque-limits": lambda: walk_stances()[1],
}


@pytest.mark.parametrize("friction", FRICTIONS)
@pytest.mark.parametrize("case", sorted(CASES))
def test_hand_made_stances(case: str, friction: str) -> None:
    check_against_independent(CASES[case](), friction)


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(stance=body_stances(3, 8), friction=st.sampled_from(["pyramid", "cone", "polyhedral-6"]))
def test_random_stances(stance: Stance, friction: str) -> None:
    region = forcedist.support_region(stance, friction="polyhedral-6-outer")
    assume(region.bounded)  # force closure: the independent LPs would be unbounded
    check_against_independent(stance, friction)
