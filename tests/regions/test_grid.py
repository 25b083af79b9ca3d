"""Regions against a brute-force grid of ``feasibility`` verdicts (method (e), one CoM at a time).

Each grid point over the outer polygon's bounding box (plus a margin) is a
stance of its own: the body's CoM moved there, its motion kept.  A point
inside the inner polygon must be feasible and a point outside the outer one
infeasible; points between the two (within the tolerance band of either
boundary) are not judged, as the region does not decide them.
"""

from __future__ import annotations

import numpy as np
import pytest
from regions.rcases import hexapod, square, walk_stances, with_com

import forcedist
from forcedist import Stance

#: Points within this fraction of the stance size of a polygon's boundary are not judged.
BAND = 1e-6
STEPS = 13

CASES = {
    "square-torque-cut": lambda: square(max_normal_force=10.0 * 9.80665 / 4,
                                        acceleration=(1.0, 0.5, 0.0)),
    "hexapod-6": lambda: hexapod(0),
    "hexapod-4-slippery": lambda: hexapod(1, n=4, mu=0.25),
    "walk-5-torque-limits": lambda: walk_stances()[0],
}


def grid_verdicts(stance: Stance, friction: str) -> tuple[int, int, int]:
    region = forcedist.support_region(stance, friction=friction)
    lo, hi = region.outer.min(axis=0), region.outer.max(axis=0)
    pad = 0.15 * (hi - lo)
    xs = np.linspace(lo[0] - pad[0], hi[0] + pad[0], STEPS)
    ys = np.linspace(lo[1] - pad[1], hi[1] + pad[1], STEPS)
    points = np.array([[x, y] for x in xs for y in ys])
    band = BAND * region.length
    inside = region.margin(points) > band
    outside = region.margin(points, "outer") < -band
    for point, yes, no in zip(points, inside, outside, strict=True):
        if not (yes or no):
            continue
        moved = with_com(stance, region.plane.world(point)[0])
        status = forcedist.solve(moved, "feasibility", friction=friction).status
        assert status == ("optimal" if yes else "infeasible"), (point, status, yes)
    return int(inside.sum()), int(outside.sum()), int(len(points) - inside.sum() - outside.sum())


@pytest.mark.parametrize("friction", ["pyramid", "cone"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_grid_agrees_with_the_polygons(case: str, friction: str) -> None:
    inside, outside, between = grid_verdicts(CASES[case](), friction)
    assert inside >= 20 and outside >= 20
    assert between <= 0.05 * STEPS**2  # the two polygons are close (tol 1e-3)
