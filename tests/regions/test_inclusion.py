"""Friction models nest, and so do their regions: pyramid ⊆ cone, K-inner ⊆ cone ⊆ K-outer.

A force inside the pyramid (or any inscribed polyhedral cone) is inside the
Coulomb cone, which is inside every circumscribed one; so is every CoM that
one of them can hold.  Checked on the computed polygons, which bracket each
true region: the inner polygon of the smaller model must lie in the outer
polygon of the larger one (to the solvers' accuracy).
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from regions.rcases import body_stances

import forcedist
from forcedist import Stance
from forcedist.regions import Region

#: Relative slack on areas (the solvers' accuracy on the boundary).
SLACK = 1e-6
#: How far (times the stance size) a vertex of one region may lie outside another's outer
#: polygon: an SOCP's vertices (Clarabel, feasibility 1e-8 in the solver's units) can sit
#: that far outside the true region, more than the 1e-7 L of Region.outer_contains.
VERTEX_TOL = 1e-6


def assert_inside(smaller: Region, larger: Region) -> None:
    """The true region of ``smaller`` lies in that of ``larger``, as far as the polygons tell."""
    if smaller.empty:
        return
    assert not larger.empty, (smaller.friction, larger.friction)
    if not larger.bounded:
        return
    assert smaller.bounded
    margins = larger.margin(smaller.vertices, "outer")
    assert np.all(margins >= -VERTEX_TOL * larger.length), (smaller.friction, larger.friction,
                                                            float(np.min(margins)))
    assert smaller.area <= larger.outer_area * (1 + SLACK)


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(stance=body_stances(3, 8), k=st.integers(3, 12))
def test_friction_models_nest(stance: Stance, k: int) -> None:
    regions = {name: forcedist.support_region(stance, friction=name)
               for name in ("pyramid", "cone", f"polyhedral-{k}", f"polyhedral-{k}-outer")}
    cone = regions["cone"]
    assert_inside(regions["pyramid"], cone)
    assert_inside(regions[f"polyhedral-{k}"], cone)
    assert_inside(cone, regions[f"polyhedral-{k}-outer"])
