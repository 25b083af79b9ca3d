"""forcedist's own LP solver (``forcedist/_lp.c``, ``_kernel.lp_solve``) on its own.

Oracles: scipy's HiGHS (:func:`scipy.optimize.linprog`, called directly) for the
optimum, and the optimality conditions themselves (primal feasibility,
c + A'y = 0 with y >= 0 on the inequality rows, zero gap), checked here in numpy
for every answer; a Farkas ray (A'y = 0, y_I >= 0, b'y < 0) for an
``infeasible``, an improving ray for an ``unbounded``.  The route
(``native:simplex``) is compared with ``native:highs`` on stances in
``tests/solvers/test_native.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

_kernel = pytest.importorskip("forcedist._kernel")

OPTIMAL, INFEASIBLE, UNBOUNDED, ITERATION_LIMIT, NUMERICAL = range(5)
#: Tolerance of the optimality conditions (data of order 1).
TOL = 1e-8


def solve(A, b, c, me, basis=None, max_iterations=0):
    """One instance (or a batch, A (N, m, n)) through the kernel; arrays out."""
    A = np.ascontiguousarray(A, dtype=float)
    batch = A.ndim == 3
    A3 = A if batch else A[None]
    N, m, n = A3.shape
    b2 = np.ascontiguousarray(np.reshape(b, (N, m)), dtype=float)
    c2 = np.ascontiguousarray(np.reshape(c, (N, n)), dtype=float)
    x, y = np.zeros((N, n)), np.zeros((N, m))
    status, iterations = np.zeros(N, dtype=np.int64), np.zeros(N, dtype=np.int64)
    args = [A3, b2, c2, m, n, me, x, y, status, iterations, max_iterations]
    if basis is not None:
        args.append(basis)
    _kernel.lp_solve(*args)
    if batch:
        return status, x, y, iterations
    return int(status[0]), x[0], y[0], int(iterations[0])


def assert_optimal(A, b, c, me, x, y, tol=TOL):
    """The optimality conditions of min c'x s.t. A[:me] x = b[:me], A[me:] x <= b[me:]."""
    scale = 1.0 + np.abs(b).max(initial=0.0) + np.abs(c).max(initial=0.0)
    r = A @ x - b
    assert np.abs(r[:me]).max(initial=0.0) <= tol * scale
    assert r[me:].max(initial=0.0) <= tol * scale
    assert np.abs(c + A.T @ y).max() <= tol * scale
    assert y[me:].min(initial=0.0) >= -tol * scale
    assert abs(c @ x + b @ y) <= tol * scale * (1.0 + np.abs(x).max())


def random_lp(seed: int, n: int = 5, me: int = 2, mi: int = 12):
    """A feasible LP, bounded by a box among its rows (x0 strictly inside)."""
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(-1, 1, n)
    E = rng.normal(size=(me, n))
    G = np.vstack([rng.normal(size=(mi, n)), np.eye(n), -np.eye(n)])
    h = G @ x0 + rng.uniform(0.0, 1.0, len(G))
    h[mi:] = 5.0
    return np.vstack([E, G]), np.concatenate([E @ x0, h]), rng.normal(size=n), me


def reference(A, b, c, me):
    ref = linprog(c, A_ub=A[me:], b_ub=b[me:], A_eq=A[:me] if me else None,
                  b_eq=b[:me] if me else None, bounds=(None, None), method="highs")
    return ref


@pytest.mark.parametrize("seed", range(20))
def test_random_lp_matches_highs_and_optimality(seed: int) -> None:
    A, b, c, me = random_lp(seed, n=3 + seed % 6, me=seed % 3, mi=4 + 2 * (seed % 7))
    status, x, y, _ = solve(A, b, c, me)
    ref = reference(A, b, c, me)
    assert ref.status == 0 and status == OPTIMAL
    assert c @ x == pytest.approx(ref.fun, abs=1e-8 * (1 + abs(ref.fun)))
    assert_optimal(A, b, c, me, x, y)


@settings(derandomize=True, deadline=None, max_examples=40)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 9), me=st.integers(0, 3),
       mi=st.integers(0, 20))
def test_hypothesis_lps_match_highs(seed: int, n: int, me: int, mi: int) -> None:
    me = min(me, n)
    A, b, c, me = random_lp(seed, n=n, me=me, mi=mi)
    status, x, y, _ = solve(A, b, c, me)
    ref = reference(A, b, c, me)
    assert ref.status == 0 and status == OPTIMAL
    assert c @ x == pytest.approx(ref.fun, abs=1e-8 * (1 + abs(ref.fun)))
    assert_optimal(A, b, c, me, x, y)


def test_hand_worked_lp() -> None:
    """min -x - y s.t. x + 2y <= 4, 3x + y <= 6, x, y >= 0: the vertex (1.6, 1.2), value
    -2.8, multipliers (0.4, 0.2) on the two rows (by hand: 0.4 (1, 2) + 0.2 (3, 1) = (1, 1))."""
    A = np.array([[1.0, 2.0], [3.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    b = np.array([4.0, 6.0, 0.0, 0.0])
    status, x, y, _ = solve(A, b, np.array([-1.0, -1.0]), 0)
    assert status == OPTIMAL
    np.testing.assert_allclose(x, [1.6, 1.2], atol=1e-12)
    np.testing.assert_allclose(y, [0.4, 0.2, 0.0, 0.0], atol=1e-12)


def test_degenerate_vertex() -> None:
    """Ten rows through the optimal vertex (0, 0) of min x + y over x, y >= 0: degenerate
    pivots, no cycling, the vertex and a valid dual."""
    angles = np.linspace(0.1, 1.4, 10)
    A = np.vstack([-np.column_stack([np.cos(angles), np.sin(angles)]), -np.eye(2)])
    b = np.zeros(len(A))
    c = np.array([1.0, 1.0])
    status, x, y, _ = solve(A, b, c, 0)
    assert status == OPTIMAL
    np.testing.assert_allclose(x, 0.0, atol=1e-12)
    assert_optimal(A, b, c, 0, x, y)


def test_infeasible_gives_a_farkas_ray() -> None:
    """x <= -1 and x >= 1 (with a second, free coordinate): infeasible; y proves it."""
    A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    b = np.array([-1.0, -1.0, 1.0, 1.0])
    status, _, y, _ = solve(A, b, np.array([1.0, 1.0]), 0)
    assert status == INFEASIBLE
    assert np.abs(A.T @ y).max() <= 1e-12
    assert y.min() >= 0.0 and b @ y < -1e-9


def test_infeasible_equalities_and_inequalities() -> None:
    """x1 + x2 = 3 with x1, x2 <= 1: a ray over both kinds of row (y_E free)."""
    A = np.array([[1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
    b = np.array([3.0, 1.0, 1.0])
    status, _, y, _ = solve(A, b, np.zeros(2), 1)
    assert status == INFEASIBLE
    assert np.abs(A.T @ y).max() <= 1e-12
    assert y[1:].min() >= 0.0 and b @ y < -1e-9


def test_unbounded_gives_a_ray() -> None:
    """min -x s.t. -x <= 0, y <= 1, -y <= 1: unbounded along +x."""
    A = np.array([[-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    b = np.array([0.0, 1.0, 1.0])
    c = np.array([-1.0, 0.0])
    status, d, _, _ = solve(A, b, c, 0)
    assert status == UNBOUNDED
    assert (A @ d).max() <= 1e-12 and c @ d < 0.0


def test_dependent_equalities() -> None:
    """A repeated equality row is fine; an inconsistent repeat is infeasible (no ray)."""
    A, b, c, me = random_lp(3, n=4, me=2, mi=6)
    A2 = np.vstack([A[:1], A[:1] * 2.0, A[1:]])
    b2 = np.concatenate([b[:1], b[:1] * 2.0, b[1:]])
    status, x, y, _ = solve(A2, b2, c, me + 1)
    assert status == OPTIMAL
    assert c @ x == pytest.approx(reference(A, b, c, me).fun, abs=1e-9)
    assert_optimal(A2, b2, c, me + 1, x, y)
    b2[1] += 1.0
    status, _, y, _ = solve(A2, b2, c, me + 1)
    assert status == INFEASIBLE and not y.any()


def test_equalities_only() -> None:
    """No inequality rows: the unique point of a square system, or unbounded."""
    E = np.array([[2.0, 1.0], [1.0, 3.0]])
    status, x, y, _ = solve(E, np.array([3.0, 5.0]), np.array([1.0, 1.0]), 2)
    assert status == OPTIMAL
    np.testing.assert_allclose(E @ x, [3.0, 5.0], atol=1e-12)
    np.testing.assert_allclose(np.array([1.0, 1.0]) + E.T @ y, 0.0, atol=1e-12)
    status, *_ = solve(E[:1], np.array([3.0]), np.array([1.0, 1.0]), 1)
    assert status == UNBOUNDED


def test_batch_equals_single_solves() -> None:
    """N instances in one call give what N calls give, bitwise."""
    lps = [random_lp(s, n=5, me=2, mi=10) for s in range(12)]
    A = np.stack([lp[0] for lp in lps])
    b = np.stack([lp[1] for lp in lps])
    c = np.stack([lp[2] for lp in lps])
    status, x, y, _ = solve(A, b, c, 2)
    for i, (Ai, bi, ci, me) in enumerate(lps):
        s1, x1, y1, _ = solve(Ai, bi, ci, me)
        assert s1 == status[i] == OPTIMAL
        assert np.array_equal(x1, x[i]) and np.array_equal(y1, y[i])


def test_warm_start_from_the_last_working_set() -> None:
    """The same instance again starts at its optimum (no pivot); a nearby one from it,
    to the optimum a cold start finds; the state counts misses."""
    A, b, c, me = random_lp(7, n=6, me=2, mi=14)
    basis = np.full(A.shape[1] + 2, -1, dtype=np.int64)
    basis[-1] = 0
    status, x0, _, cold = solve(A, b, c, me, basis)
    assert status == OPTIMAL and cold > 0 and basis[0] >= 0
    status, x1, _, again = solve(A, b, c, me, basis)
    assert status == OPTIMAL and again == 0
    np.testing.assert_allclose(x1, x0, atol=1e-12)
    rng = np.random.default_rng(0)
    b2 = b + np.concatenate([np.zeros(me), rng.uniform(0, 1e-6, len(b) - me)])
    status, x2, y2, warm = solve(A, b2, c, me, basis)
    ref = reference(A, b2, c, me)
    assert status == OPTIMAL and c @ x2 == pytest.approx(ref.fun, abs=1e-9)
    assert_optimal(A, b2, c, me, x2, y2)
    assert basis[-1] == 0 and warm < cold  # that start was taken (b2 only widens the rows)


def test_the_dual_phase_starts_from_a_working_set_outside_the_new_rows() -> None:
    """The last optimum's rows moved in past its vertex (which now violates them, its
    working set still regular): the warm start is taken (no miss counted), reaches HiGHS's
    optimum with valid multipliers, in fewer pivots than the cold start."""
    A, b, c, me = random_lp(7, n=6, me=2, mi=14)
    basis = np.full(A.shape[1] + 2, -1, dtype=np.int64)
    basis[-1] = 0
    status, x0, _, _ = solve(A, b, c, me, basis)
    assert status == OPTIMAL
    slack = b[me:] - A[me:] @ x0
    b2 = b.copy()
    tight = np.flatnonzero(slack < 1e-9) + me  # the vertex's rows, moved in past it
    b2[tight] -= 0.01 * (1 + np.abs(b[tight]))
    assert (A[me:] @ x0 - b2[me:]).max() > 0.009  # the old vertex is outside
    ref = reference(A, b2, c, me)
    assert ref.status == 0
    _, _, _, cold = solve(A, b2, c, me)
    status, x2, y2, warm = solve(A, b2, c, me, basis)
    assert status == OPTIMAL and c @ x2 == pytest.approx(ref.fun, abs=1e-9)
    assert_optimal(A, b2, c, me, x2, y2)
    assert basis[-1] == 0 and warm < cold


def _perturbed(base: tuple, rng: np.random.Generator, size: float) -> tuple:
    """base's A, b and c moved by ``size`` (relative, uniform), equality rows too."""
    A, b, c, me = base
    return (A * (1 + size * rng.uniform(-1, 1, A.shape)),
            b * (1 + size * rng.uniform(-1, 1, b.shape)) + size * rng.uniform(-1, 1, b.shape),
            c * (1 + size * rng.uniform(-1, 1, c.shape)), me)


@settings(derandomize=True, deadline=None, max_examples=40)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 9), me=st.integers(0, 3),
       mi=st.integers(4, 24), size=st.sampled_from([1e-6, 1e-3, 0.05, 0.5]))
def test_a_warm_batch_of_perturbed_lps_answers_as_cold_starts(
        seed: int, n: int, me: int, mi: int, size: float) -> None:
    """A sequence of LPs near one another (A, b and c moved, some now infeasible: the
    box rows of x0 made contradictory, others by large moves) in one warm-started batch:
    each status as its cold solve's, each optimum HiGHS's value with valid multipliers,
    each infeasible one HiGHS's too, with a valid ray."""
    rng = np.random.default_rng(seed)
    base = random_lp(seed, n=n, me=min(me, n - 1), mi=mi)
    lps = [_perturbed(base, rng, size) for _ in range(12)]
    for k in (4, 9):  # the box rows of x0 made x0 <= -6 and -x0 <= 5: infeasible
        A, b, c, me_ = lps[k]
        A, b = A.copy(), b.copy()
        up, down = me_ + mi, me_ + mi + n
        A[up], A[down] = 0.0, 0.0
        A[up, 0], A[down, 0] = 1.0, -1.0
        b[up], b[down] = -6.0, 5.0
        lps[k] = (A, b, c, me_)
    me_ = lps[0][3]
    status, x, y, _ = solve(np.stack([lp[0] for lp in lps]), np.stack([lp[1] for lp in lps]),
                            np.stack([lp[2] for lp in lps]), me_,
                            np.full(n + 2, -1, dtype=np.int64))
    assert status[4] == status[9] == INFEASIBLE
    for i, (A, b, c, _) in enumerate(lps):
        cold = solve(A, b, c, me_)[0]
        assert status[i] == cold, i
        if status[i] == OPTIMAL:
            ref = reference(A, b, c, me_)
            assert c @ x[i] == pytest.approx(ref.fun, abs=1e-8 * (1 + abs(ref.fun))), i
            assert_optimal(A, b, c, me_, x[i], y[i])
        elif status[i] == INFEASIBLE:  # (4 and 9 by construction, others by the moves)
            assert reference(A, b, c, me_).status == 2, i
            scale = 1 + np.abs(b).max()
            assert np.abs(A.T @ y[i]).max() <= 1e-9 * scale * (1 + np.abs(y[i]).max())
            assert y[i][me_:].min() >= 0.0 and b @ y[i] < 0.0


def test_warm_starts_save_pivots_on_force_distribution() -> None:
    """The six-foot LP (c) of forcedist bench on 100 perturbed stances, in one warm batch:
    the same optima as cold starts (1e-9 of the largest), in under half their pivots
    (29.4 a stance cold, 9.4 warm, measured 2026-12-22)."""
    from forcedist.bench.floor import instances
    from forcedist.bench.stances import asv_six, perturbed

    items = instances(perturbed(asv_six(), 100, seed=11), "min-max-force", "pyramid",
                      norm="inf", tie_break=False)
    A = np.stack([it.dense for it in items])
    b = np.stack([it.b for it in items])
    c = np.stack([it.c for it in items])
    me = items[0].zero
    s_cold, x_cold, _, i_cold = solve(A, b, c, me)
    s_warm, x_warm, y_warm, i_warm = solve(A, b, c, me, np.full(A.shape[2] + 2, -1,
                                                                 dtype=np.int64))
    assert (s_cold == OPTIMAL).all() and (s_warm == OPTIMAL).all()
    f_cold, f_warm = np.einsum("ij,ij->i", c, x_cold), np.einsum("ij,ij->i", c, x_warm)
    np.testing.assert_allclose(f_warm, f_cold, rtol=0, atol=1e-9 * np.abs(f_cold).max())
    for i in range(0, 100, 10):
        assert_optimal(A[i], b[i], c[i], me, x_warm[i], y_warm[i])
    assert i_warm.sum() < 0.5 * i_cold.sum()


def test_a_basis_that_does_not_fit_falls_back_to_a_cold_start() -> None:
    A, b, c, me = random_lp(8, n=4, me=1, mi=8)
    n = A.shape[1]
    for junk in ([0] * (n + 1), list(range(n + 1)), [10**6] * (n + 1)):
        basis = np.array([*junk, 0], dtype=np.int64)
        status, x, _, _ = solve(A, b, c, me, basis)
        assert status == OPTIMAL
        assert c @ x == pytest.approx(reference(A, b, c, me).fun, abs=1e-9)


def test_iteration_limit() -> None:
    A, b, c, me = random_lp(5, n=8, me=1, mi=20)
    status, *_ = solve(A, b, c, me, max_iterations=1)
    assert status == ITERATION_LIMIT


def test_non_finite_data_is_numerical_trouble() -> None:
    A, b, c, me = random_lp(6)
    A[3, 1] = np.nan
    assert solve(A, b, c, me)[0] == NUMERICAL
    A[3, 1] = 0.0
    c[0] = np.inf
    assert solve(A, b, c, me)[0] == NUMERICAL


def test_bad_arguments_raise() -> None:
    A, b, c, me = random_lp(1, n=3, me=1, mi=4)
    m, n = A.shape
    x, y = np.zeros(n), np.zeros(m)
    s, it = np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
    with pytest.raises(ValueError):
        _kernel.lp_solve(A, b, c, m, n, m + 1, x, y, s, it, 0)
    with pytest.raises(ValueError):
        _kernel.lp_solve(A, b[:-1], c, m, n, me, x, y, s, it, 0)
    with pytest.raises(TypeError):
        _kernel.lp_solve(A, b, c, m, n, me, x, y, s.astype(np.int32), it, 0)
    with pytest.raises(TypeError):
        _kernel.lp_solve(A, b, c, m, n, me, x, y, s, it, 0, np.zeros(n + 1, dtype=np.int64))
    with pytest.raises((TypeError, ValueError)):
        _kernel.lp_solve(A.astype(np.float32), b, c, m, n, me, x, y, s, it, 0)
    with pytest.raises((TypeError, ValueError, BufferError)):
        _kernel.lp_solve(A, b, c, m, n, me, x[:-1], y, s, it, 0)
