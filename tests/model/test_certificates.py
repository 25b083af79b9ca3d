"""The balanced force set of a stability proof against the pseudo-inverse of the whole G."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from forcedist import Stance
from forcedist.model.certificates import balance, primal_proof
from forcedist.model.friction import get_friction
from forcedist.model.metrics import residuals
from tests.stances import stances


def reference_balance(stance: Stance, forces: np.ndarray) -> np.ndarray:
    """q + G+ (w - G q) with G (6, 3n) built whole and solved by least squares."""
    n = stance.n
    G = np.vstack([np.tile(np.eye(3), n), stance.moment_rows])
    residual = stance.centroid_wrench - G @ forces.reshape(-1)
    return (forces.reshape(-1) + np.linalg.lstsq(G, residual, rcond=None)[0]).reshape(n, 3)


@settings(max_examples=60, deadline=None)
@given(stances(min_contacts=2, max_contacts=8), st.integers(0, 2**31 - 1))
def test_balance_is_the_minimum_norm_correction(stance: Stance, seed: int) -> None:
    rng = np.random.default_rng(seed)
    forces = rng.normal(0.0, stance.load / stance.n, (stance.n, 3))
    got = balance(stance, forces)
    # the same correction as G+ r to 1e-12 of the load, and a residual at rounding level
    assert np.abs(got - reference_balance(stance, forces)).max() <= 1e-12 * stance.load
    if stance.n >= 3:  # two contacts leave the moment about their line unbalanced
        assert max(residuals(stance, got)) <= 1e-12


def test_balance_of_collinear_contacts_takes_the_least_squares_branch() -> None:
    # three feet on a line: M = sum R_i R_i' is singular (no moment about the line)
    pos = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.5, 0.0, 0.0]])
    normals = np.tile([0.0, 0.0, 1.0], (3, 1))
    stance = Stance.from_arrays(pos, normals, 0.5, [0.0, 0.0, 900.0, 0.0, -1000.0, 0.0])
    forces = np.random.default_rng(3).normal(0.0, 100.0, (3, 3))
    assert np.abs(balance(stance, forces) - reference_balance(stance, forces)).max() <= 1e-9


def test_primal_proof_measures_the_balanced_forces() -> None:
    # a hand-worked stance: four feet on a square, the weight over the centre, vertical
    # forces of a quarter each; the paper's pyramid is inscribed in the mu = 0.5 cone,
    # its sides at mu' = mu / sqrt(2): margin mu' Fn / sqrt(1 + mu'^2)
    pos = np.array([[1.0, 1.0, 0.0], [-1.0, 1.0, 0.0], [-1.0, -1.0, 0.0], [1.0, -1.0, 0.0]])
    stance = Stance.from_arrays(pos, np.tile([0.0, 0.0, 1.0], (4, 1)), 0.5,
                                [0.0, 0.0, 1000.0, 0.0, 0.0, 0.0])
    proof = primal_proof(stance, get_friction("pyramid"), np.tile([0.0, 0.0, 250.0], (4, 1)))
    mu = 0.5 / np.sqrt(2.0)
    assert abs(proof.margin_N - mu * 250.0 / np.sqrt(1.0 + mu * mu)) <= 1e-9
    assert proof.residual <= 1e-15 and proof.hard_violation_N == 0.0


@settings(max_examples=60, deadline=None)
@given(stances(min_contacts=2, max_contacts=8))
def test_grasp_pinv_is_the_pseudo_inverse_of_g(stance: Stance) -> None:
    G = np.vstack([np.tile(np.eye(3), stance.n), stance.moment_rows])
    want = np.linalg.pinv(G)
    # entries to 1e-9 of the largest (a 2-contact stance's M is singular: pinv's branch)
    assert np.abs(stance.grasp_pinv - want).max() <= 1e-9 * np.abs(want).max()


@settings(max_examples=60, deadline=None)
@given(stances(min_contacts=2, max_contacts=8), st.integers(0, 2**31 - 1),
       st.sampled_from(["pyramid", "cone", "polyhedral-8", "polyhedral-5-outer"]))
def test_smallest_margin_on_floats_equals_the_array_margins(stance: Stance, seed: int,
                                                            name: str) -> None:
    from forcedist.model.certificates import component_margins, smallest_margin

    friction = get_friction(name)
    rng = np.random.default_rng(seed)
    zeta = rng.normal(0.0, 100.0, (stance.n, 3)) + [0.0, 0.0, 150.0]
    want = float(component_margins(friction, zeta, stance.mus).min())
    got = smallest_margin(friction, zeta.reshape(-1).tolist(), stance.mu_list)
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)
