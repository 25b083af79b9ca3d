"""The signed stability margin (N) against an independent formulation of the same definition.

``forcedist.solve(stance, "feasibility")`` reports ``margin_N``: the largest common
Euclidean distance of the contact forces inside their friction sets (the pyramid's side
planes; the cone's surface), over the force sets that balance the load.
:func:`knife.independent_margin` writes the same definition from the stance format
alone and solves it with scipy's HiGHS (pyramid) or cvxpy's Clarabel (cone), to 1e-10.
They agree within 1e-6 relative (plus 1e-9 of the load, for margins near zero) on
1,000 random stances, stable and unstable (pyramid), and on 200 under the cone.
"""

from __future__ import annotations

import numpy as np
import pytest
from knife import independent_margin, stance_at

import forcedist


def random_stance(seed: int) -> forcedist.Stance:
    """3 to 8 contacts, tilted normals, mu 0.3-1, the CoM anywhere over or off the feet."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 9))
    angles = np.sort(rng.uniform(0, 2 * np.pi, n))
    radius = rng.uniform(0.3, 1.5, n)
    pos = np.column_stack([radius * np.cos(angles), radius * np.sin(angles),
                           rng.normal(0, 0.1, n)])
    normals = np.column_stack([rng.normal(0, 0.25, (n, 2)), np.ones(n)])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    com = np.array([*rng.normal(0, 0.6, 2), rng.uniform(0.2, 1.5)])
    return stance_at(pos, normals, float(rng.uniform(0.3, 1.0)),
                     float(rng.uniform(1.0, 3000.0)), com)


@pytest.mark.parametrize(("friction", "count"), [("pyramid", 1000), ("cone", 200)])
def test_margin_equals_an_independent_lp(friction: str, count: int) -> None:
    signs = {True: 0, False: 0}
    for seed in range(count):
        stance = random_stance(seed)
        sol = forcedist.solve(stance, "feasibility", friction=friction)
        margin = sol.extras["margin_N"]
        assert margin is not None and sol.extras["force_closure"] is False, seed
        reference = independent_margin(stance, friction)
        tol = 1e-6 * abs(reference) + 1e-9 * stance.load
        assert margin == pytest.approx(reference, abs=tol), (seed, margin, reference)
        signs[reference > 0] += 1
    # both kinds of stance are in the set
    assert signs[True] > count // 10 and signs[False] > count // 10
