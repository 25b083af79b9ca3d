"""Regions against the peers: pypoman's projection and hpp-centroidal-dynamics' polytope.

Both peers compute Bretl & Lall's static-equilibrium region under a linearised
cone; forcedist's pyramid is the same cone as hpp's four generators (on the
Coulomb cone, at 45 degrees to tangents built from ŷ) and as the rows given to
pypoman here (``independent.region_rows``).  Skipped, with the reason, only
where the ``peers`` extra cannot be installed or imported.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from regions.independent import region_rows
from regions.peers import clip_polygon, hpp_com_inequalities, hpp_polytopes, hpp_unavailable
from regions.rcases import body_stances, hexapod, random_stance, square, walk_stances
from scipy.spatial import ConvexHull

import forcedist
from forcedist import Stance

#: pypoman's accuracy: its polygon within 0.1 % of the region's area.
PYPOMAN_TOL = 1e-3
#: hpp's polytope (cdd, exact up to rounding) against the region: area within tol (1e-3).
HPP_TOL = 1e-3
#: Containment slack (m per m of stance size): the solvers' accuracy.
SLACK = 1e-6


def pypoman_polygon(stance: Stance, unit: float) -> np.ndarray:
    """pypoman's ``project_polytope`` (method "bretl") of the pyramid problem, in metres.

    ``unit``: the length unit pypoman sees (1 for metres, 100 for centimetres).
    pypoman drops a vertex closer than 0.01 (its unit) to the previous one
    (``export_vertices(min_dist=1e-2)``), so in metres it can cut a region's
    corners by a fraction of a percent; in centimetres that threshold is 0.1 mm.
    """
    pypoman = pytest.importorskip(
        "pypoman", reason="pypoman is not installed (`make pypoman`: the pypoman extra, "
                          "with Debian's libcdd-dev)")
    data = region_rows(stance, "pyramid")
    E = np.zeros((2, data.A_eq.shape[1]))
    E[0, -2] = E[1, -1] = unit
    vertices = pypoman.project_polytope((E, np.zeros(2)), (data.A_ub, data.b_ub),
                                        (data.A_eq, data.b_eq), method="bretl")
    return np.array(vertices) / unit


def check_pypoman(stance: Stance) -> tuple[float, float]:
    region = forcedist.support_region(stance)
    if region.empty or not region.bounded:
        return 0.0, 0.0
    metres, centimetres = pypoman_polygon(stance, 1.0), pypoman_polygon(stance, 100.0)
    for vertices in (metres, centimetres):  # pypoman's vertices are extreme points
        assert np.all(region.outer_contains(vertices))
    area_cm = ConvexHull(centimetres).volume
    assert abs(area_cm - region.area) <= PYPOMAN_TOL * region.area
    area_m = ConvexHull(metres).volume
    assert area_m <= region.outer_area * (1 + SLACK)
    return area_m / region.area - 1, area_cm / region.area - 1


@pytest.mark.parametrize("make", [square, hexapod, lambda: walk_stances()[0],
                                  lambda: walk_stances()[1]],
                         ids=["square", "hexapod", "walk-5", "walk-4"])
def test_pypoman_on_hand_made_stances(make) -> None:
    in_metres, _ = check_pypoman(make())
    assert abs(in_metres) <= PYPOMAN_TOL  # no two vertices within 1 cm on these


@settings(max_examples=15, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(stance=body_stances(3, 8))
def test_pypoman_on_random_stances(stance: Stance) -> None:
    check_pypoman(stance)


def _hpp_case(stance: Stance) -> dict:
    return {"positions": stance.positions.tolist(), "normals": stance.normals.tolist(),
            "mu": float(stance.mu)}


def test_hpp_polytope_on_random_stances() -> None:
    reason = hpp_unavailable()
    if reason:
        pytest.skip(reason)
    stances = [random_stance(seed, 3 + seed % 6, static=True) for seed in range(24)]
    stances += [Stance(s.contacts, body=s.body, mu=s.mu) for s in (square(), )]
    answers = hpp_polytopes([_hpp_case(s) for s in stances])
    compared = 0
    for stance, answer in zip(stances, answers, strict=True):
        if not answer["ok"]:
            continue
        assert stance.body is not None
        A, b = hpp_com_inequalities(np.array(answer["H"]), np.array(answer["h"]),
                                    float(stance.body.com[2]))
        region = forcedist.support_region(stance)
        polygon = clip_polygon(A, b)
        if region.empty:
            assert len(polygon) < 3 or ConvexHull(polygon).volume < 1e-9
            continue
        assert region.bounded
        eps = SLACK * region.length
        assert np.all(A @ region.vertices.T <= b[:, None] + eps)  # inner inside hpp's
        assert np.all(region.outer_contains(polygon))              # hpp's inside outer
        assert abs(ConvexHull(polygon).volume - region.area) <= HPP_TOL * region.area
        compared += 1
    assert compared >= 20
