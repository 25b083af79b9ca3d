"""Invariance properties (hypothesis, derandomised) of every optimisation formulation.

Same optimal objectives and verdicts when the contacts are reordered, when the load (and so
the forces) is scaled by 1000, and, for the cone variants, when the whole scene is rigidly
rotated; the feasibility verdict is monotone in mu.  Stances whose stability margin is
within 1e-5 of zero are skipped (their verdict is a solver tolerance away from flipping).
The ``@example`` stances pin the smallest cases hypothesis shrinks to (three contacts).
"""

from __future__ import annotations

import numpy as np
import pytest
from formulations.fcases import optimisers
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from stances import stances

import forcedist
from forcedist import Stance, get_formulation
from forcedist.formulations.convex import Scaling

SETTINGS = settings(derandomize=True, deadline=None, max_examples=6)
PINNED = Stance.from_arrays(
    [[1.0, 0.0, 0.05], [-0.5, 0.9, -0.05], [-0.5, -0.9, 0.0]],
    [[0.1, 0.0, 1.0], [0.0, -0.2, 1.0], [0.05, 0.1, 1.0]], 0.5, [5.0, 2.0, 100.0, 3.0, -6.0, 0.0])


def _not_borderline(stance: Stance, friction: str) -> None:
    margin = forcedist.solve(stance, "feasibility", friction=friction, margin=True)
    assume(margin.extras["margin"] is None or abs(margin.extras["margin"]) > 1e-5)


def _assert_same(a: Stance, b: Stance, friction: str, factor: float = 1.0,
                 euclidean: bool = False) -> None:
    for method in optimisers():
        formulation = get_formulation(method)
        # The foot frames' x axes follow the world y axis (stance format), so only the
        # Euclidean norm is invariant under a rigid rotation of the whole scene.
        options = {"norm": "2"} if euclidean and "norm" in formulation.options else {}
        sa = forcedist.solve(a, method, friction=friction, **options)
        sb = forcedist.solve(b, method, friction=friction, **options)
        assert sa.status == sb.status, method
        if sa.status != "optimal":
            continue
        scale = formulation.objective_scale(Scaling.of(a))
        power = {"N": 1, "N^2": 2, "1": 0}[formulation.objective_unit]
        tol = max(1e-6 * scale, float(sa.extras.get("tol", 0.0)))
        assert sb.objective == pytest.approx(sa.objective * factor**power,
                                             abs=tol * factor**power), method


@SETTINGS
@given(stance=stances(), seed=st.integers(0, 1000))
@example(stance=PINNED, seed=1)
def test_reordering_contacts(stance: Stance, seed: int) -> None:
    _not_borderline(stance, "pyramid")
    order = np.random.default_rng(seed).permutation(stance.n)
    shuffled = Stance(tuple(stance.contacts[i] for i in order), wrench=stance.wrench,
                      mu=stance.mu)
    _assert_same(stance, shuffled, "pyramid")


@SETTINGS
@given(stance=stances())
@example(stance=PINNED)
def test_scaling_the_load(stance: Stance) -> None:
    _not_borderline(stance, "pyramid")
    _assert_same(stance, stance.with_wrench(1000.0 * np.asarray(stance.wrench)), "pyramid",
                 factor=1000.0)


@SETTINGS
@given(stance=stances(), seed=st.integers(0, 1000))
@example(stance=PINNED, seed=2)
def test_rigid_rotation_cone(stance: Stance, seed: int) -> None:
    _not_borderline(stance, "cone")
    R = Rotation.random(random_state=seed).as_matrix()
    w = np.asarray(stance.wrench)
    rotated = Stance.from_arrays(stance.positions @ R.T, stance.normals @ R.T, stance.mus,
                                 np.concatenate([R @ w[:3], R @ w[3:]]))
    _assert_same(stance, rotated, "cone", euclidean=True)


@SETTINGS
@given(stance=stances())
@example(stance=PINNED)
def test_feasibility_monotone_in_mu(stance: Stance) -> None:
    for friction in ("pyramid", "cone"):
        verdicts = []
        for mu in (0.1, 0.3, 0.6, 1.2):
            scaled = Stance.from_arrays(stance.positions, stance.normals, mu, stance.wrench)
            verdicts.append(forcedist.solve(scaled, "feasibility", friction=friction).status)
        feasible = [v == "optimal" for v in verdicts]
        assert feasible == sorted(feasible), (friction, verdicts)
