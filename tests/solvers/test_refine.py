"""The working-set refinement of an inexact answer against a hand-worked QP."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from forcedist.solvers.native.batch import refine_on_working_set
from forcedist.solvers.native.certify import certify_optimal
from forcedist.solvers.native.compiler import ConicData, Dims


def degenerate_qp() -> ConicData:
    """min 1/2 (x1^2 + x2^2) s.t. x1 + x2 = 1, x1 <= t, x2 <= t, t <= 1/2.

    P is singular (t has no curvature) and every inequality is tight at the optimum
    x = (1/2, 1/2, 1/2) with zero multipliers there (y = (-1/2, 0, 0, 0) solves
    P x + c + A'y = 0): a working set must come from the tight rows, not the
    multipliers.
    """
    P = np.diag([1.0, 1.0, 0.0])
    A = np.array([[1.0, 1.0, 0.0], [1.0, 0.0, -1.0], [0.0, 1.0, -1.0], [0.0, 0.0, 1.0]])
    b = np.array([1.0, 0.0, 0.0, 0.5])
    return ConicData(sp.csc_array(P), np.zeros(3), 0.0, sp.csc_array(A), b, Dims(1, 3),
                     dense=A, dense_P=P)


def test_an_inexact_answer_is_refined_to_the_exact_optimum() -> None:
    data = degenerate_qp()
    x = np.array([0.5 + 2e-9, 0.5 - 1e-9, 0.5 + 3e-9])  # a back-end that stopped near it
    y = np.array([-0.5 + 1e-6, 1e-7, 0.0, 0.0])
    assert not certify_optimal(data, x, y, 1e-10).certified
    refined = refine_on_working_set(data, x, y)
    assert refined is not None
    x_new, y_new = refined
    assert np.abs(x_new - 0.5).max() <= 1e-14
    cert = certify_optimal(data, x_new, y_new, 1e-12)
    assert cert.certified and abs(cert.primal_objective - 0.25) <= 1e-14  # type: ignore[operator]


def test_no_refinement_without_a_dense_linear_problem() -> None:
    data = degenerate_qp()
    data.dense = None
    assert refine_on_working_set(data, np.full(3, 0.5), np.array([-0.5, 0, 0, 0])) is None
