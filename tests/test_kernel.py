"""The compiled checks (forcedist._kernel) give what their numpy versions give.

``certify_optimal`` with the kernel against itself with the kernel switched off, on
random dense conic data (LP, QP, second-order cones, pairs near and far from optimal,
diverged and non-finite ones) and on real answers of the formulations; the kernel's
argument checks.  ``verify``'s two paths are compared in tests/model/test_verify.py.
The kernel must be built wherever a C compiler is (``pip install -e .``): its absence
fails here, not silently, unless ``FORCEDIST_KERNEL=0`` asks for the numpy path.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from stances import stances

import forcedist
import forcedist.kernel as kernel
from forcedist.bench.stances import asv_six, perturbed
from forcedist.solvers.native.certify import Certificate, certify_optimal
from forcedist.solvers.native.compiler import ConicData, Dims

KERNEL = kernel.compiled


def test_the_kernel_is_built() -> None:
    """Built by the install (setup.py's extension), loaded by forcedist.kernel."""
    if os.environ.get(kernel.ENVIRONMENT, "1").strip() == "0":
        pytest.skip(f"{kernel.ENVIRONMENT}=0: the numpy checks were asked for")
    assert KERNEL is not None, "forcedist._kernel is not built: pip install -e . builds it"


def _data(rng: np.random.Generator, zero: int, nonneg: int, soc: tuple[int, ...], n: int,
          quadratic: bool) -> ConicData:
    dims = Dims(zero, nonneg, soc)
    m = dims.rows
    dense = rng.normal(0, 1.0, (m, n)) * (rng.random((m, n)) < 0.5)
    P_dense = None
    if quadratic:
        root = rng.normal(0, 1.0, (n, n))
        P_dense = root @ root.T
    A = sp.csc_array(dense)
    return ConicData(None if P_dense is None else sp.csc_array(P_dense), rng.normal(0, 1.0, n),
                     float(rng.normal()), A, rng.normal(0, 1.0, m), dims, dense,
                     None, P_dense)


def _numpy(data: ConicData, x: np.ndarray, y: np.ndarray, tol: float) -> Certificate:
    saved = kernel.compiled
    kernel.compiled = None
    try:
        return certify_optimal(data, x, y, tol)
    finally:
        kernel.compiled = saved


def _same(a: Certificate, b: Certificate) -> None:
    assert a.certified == b.certified
    for name in ("primal", "dual", "gap", "primal_objective", "dual_objective"):
        u, v = getattr(a, name), getattr(b, name)
        assert (u is None) == (v is None), name
        if u is not None:
            assert u == pytest.approx(v, rel=1e-12, abs=1e-14), name


@pytest.mark.skipif(KERNEL is None, reason="forcedist._kernel is not built")
@settings(derandomize=True, deadline=None, max_examples=200,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), zero=st.integers(0, 6), nonneg=st.integers(0, 30),
       soc=st.lists(st.integers(1, 5), max_size=6), n=st.integers(1, 25),
       quadratic=st.booleans(), near=st.booleans())
def test_certify_matches_numpy(seed: int, zero: int, nonneg: int, soc: list[int], n: int,
                               quadratic: bool, near: bool) -> None:
    """Every field to 1e-12 relative (1e-14 absolute: a residual that cancels), the
    verdict alike, on pairs far from optimal and on pairs made nearly optimal (x and
    s = b - A x inside K, y in K*: the checks then sit near the tolerance)."""
    rng = np.random.default_rng(seed)
    data = _data(rng, zero, nonneg, tuple(soc), n, quadratic)
    x, y = rng.normal(0, 1.0, n), rng.normal(0, 1.0, data.m)
    tol = 1e-7
    if near:  # b := A x + s with s in K and y in K*, so only stationarity and gap remain
        s = np.abs(rng.normal(0, 1.0, data.m)) * 1e-9
        s[:zero] = 0.0
        data = ConicData(data.P, data.c, data.offset, data.A, data.dense @ x + s, data.dims,
                         data.dense, None, data.dense_P)
        y[zero:] = np.abs(y[zero:])
        tol = 1e3
    _same(certify_optimal(data, x, y, tol), _numpy(data, x, y, tol))


@pytest.mark.skipif(KERNEL is None, reason="forcedist._kernel is not built")
@pytest.mark.parametrize("bad", [np.nan, np.inf, 1e101])
def test_a_diverged_pair_is_refused(bad: float) -> None:
    """An entry not finite or past 1e100: not certified, no numbers, as numpy's path."""
    rng = np.random.default_rng(1)
    data = _data(rng, 2, 5, (3,), 4, True)
    x, y = rng.normal(0, 1.0, 4), rng.normal(0, 1.0, data.m)
    for xx, yy in ((x.copy(), y), (x, y.copy())):
        (xx if xx is not x else yy)[1] = bad
        cert = certify_optimal(data, xx, yy)
        assert not cert.certified and cert.primal is None and cert.gap is None
        _same(cert, _numpy(data, xx, yy, 1e-7))


@pytest.mark.skipif(KERNEL is None, reason="forcedist._kernel is not built")
@pytest.mark.parametrize(("method", "friction"), [
    ("min-max-force", "pyramid"), ("min-norm-friction", "pyramid"),
    ("min-max-force", "cone"), ("feasibility", "cone"), ("feasibility", "pyramid")])
def test_real_answers_are_certified_alike(method: str, friction: str) -> None:
    """The formulations' own answers: certified by both paths, with the same numbers."""
    from forcedist.formulations.convex import Scaling

    formulation = forcedist.get_formulation(method)
    model = forcedist.get_friction(friction)
    for stance in perturbed(asv_six(), 5, seed=3):
        given = {"tie_break": False} if "tie_break" in formulation.options else {}
        opts, problem_class = formulation.resolved(model, given)
        built, _ = formulation.built_for(stance, model, opts)
        built.sp.set_stance(stance, Scaling.of(stance))
        formulation.set_parameters(built, stance, Scaling.of(stance), opts)
        program = built.program()
        run = program.solve(forcedist.solvers.default_solver(problem_class, stance.n),
                            problem_class)
        assert run.status == "optimal" and run.native
        data, x, y = run._data, run._x, run._y
        assert data is not None and x is not None and y is not None
        cert = certify_optimal(data, x, y)
        assert cert.certified
        _same(cert, _numpy(data, x, y, cert.tol))


@pytest.mark.skipif(KERNEL is None, reason="forcedist._kernel is not built")
def test_bad_arguments_raise_clear_errors() -> None:
    """Wrong dtypes, sizes and cones: TypeError or ValueError naming the argument (the
    callers fall back to numpy on them; they never crash the interpreter)."""
    assert KERNEL is not None
    A, b, c = np.zeros((3, 2)), np.zeros(3), np.zeros(2)
    x, y = np.zeros(2), np.zeros(3)
    with pytest.raises(TypeError, match="float64"):
        KERNEL.certify(A.astype(np.float32), b, c, None, x, y, 1, 2, ())
    with pytest.raises(ValueError, match="A has 4 values"):
        KERNEL.certify(np.zeros((2, 2)), b, c, None, x, y, 1, 2, ())
    with pytest.raises(ValueError, match="cone has 4 rows"):
        KERNEL.certify(A, b, c, None, x, y, 1, 3, ())
    with pytest.raises(ValueError, match="at least one row"):
        KERNEL.certify(A, b, c, None, x, y, 1, 2, (0,))
    with pytest.raises(TypeError, match="tuple"):
        KERNEL.certify(A, b, c, None, x, y, 1, 2, [])
    with pytest.raises(ValueError, match="contiguous"):
        KERNEL.certify(np.zeros((3, 4))[:, ::2], b, c, None, x, y, 1, 2, ())
    V, q, w, mus = np.zeros((12, 6)), np.zeros(6), np.zeros(6), np.ones(2)
    assert KERNEL.verify(V, q, w, mus, 0, 1.0, np.zeros((0, 2)), 0.0, None)[4] is None
    with pytest.raises(ValueError, match="3 values a contact"):
        KERNEL.verify(V, np.zeros(5), w, mus, 0, 1.0, np.zeros((0, 2)), 0.0, None)
    with pytest.raises(ValueError, match="unknown friction kind"):
        KERNEL.verify(V, q, w, mus, 7, 1.0, np.zeros((0, 2)), 0.0, None)
    with pytest.raises(ValueError, match="directions"):
        KERNEL.verify(V, q, w, mus, 2, 1.0, np.zeros((2, 2)), 0.0, None)
    with pytest.raises(ValueError, match="limits has 1 values"):
        KERNEL.verify(V, q, w, mus, 1, 1.0, np.zeros((0, 2)), 0.0, np.zeros(1))


@pytest.mark.skipif(KERNEL is None, reason="forcedist._kernel is not built")
@settings(derandomize=True, deadline=None, max_examples=60)
@given(stance=stances(2, 12), friction=st.sampled_from(
    ["pyramid", "polyhedral-3", "polyhedral-8", "polyhedral-6-outer"]))
def test_friction_rows_match_numpy(stance: forcedist.Stance, friction: str) -> None:
    """The parameter rows of equation (10): the kernel's against numpy's, to 1e-15 (the
    rows have unit norm; the same operations in the same order, BLAS's matmul aside)."""
    from forcedist.formulations.convex import StanceProblem, Structure

    model = forcedist.get_friction(friction)
    problem = StanceProblem(Structure.of(stance, model))
    mu = model.coefficient(stance.mus)
    rows = problem._friction_rows(stance.axes, stance.normals, mu)
    saved = kernel.compiled
    kernel.compiled = None
    try:
        reference = problem._friction_rows(stance.axes, stance.normals, mu)
    finally:
        kernel.compiled = saved
    assert rows.shape == reference.shape == (problem.k * stance.n, 3)
    np.testing.assert_allclose(rows, reference, rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(rows, axis=1), 1.0, rtol=0, atol=1e-15)


@pytest.mark.skipif(KERNEL is None, reason="forcedist._kernel is not built")
@settings(derandomize=True, deadline=None, max_examples=60)
@given(stance=stances(2, 12), friction=st.sampled_from(
    ["pyramid", "cone", "polyhedral-3", "polyhedral-8", "polyhedral-6-outer"]),
    limited=st.booleans())
def test_stance_values_match_numpy(stance: forcedist.Stance, friction: str,
                                   limited: bool) -> None:
    """set_stance's parameter values (G, w, the friction rows or the cone's coefficients,
    the limits) by the kernel's stance_values against numpy's: G, w and the cone's
    bitwise, the rows to 1e-15 (BLAS's matmul aside), the same keys."""
    from forcedist.formulations.convex import Scaling, StanceProblem, Structure

    if limited:
        stance = forcedist.Stance.from_dict({**stance.to_dict(), "contacts": [
            {**c, "max_normal_force": 2.0 * stance.load_scale} if i == 0 else c
            for i, c in enumerate(stance.to_dict()["contacts"])]})
    model = forcedist.get_friction(friction)
    problem = StanceProblem(Structure.of(stance, model))
    scale = Scaling.of(stance)
    problem.set_stance(stance, scale)
    got = dict(problem.values)
    saved = kernel.compiled
    kernel.compiled = None
    try:
        problem.set_stance(stance, scale)
    finally:
        kernel.compiled = saved
    want = problem.values
    assert got.keys() == want.keys()
    rows = problem.rows.id if problem.rows is not None else None
    for key, value in want.items():
        if key == rows:
            np.testing.assert_allclose(got[key], value, rtol=0, atol=1e-15)
        else:
            np.testing.assert_array_equal(got[key], value)


@pytest.mark.skipif(KERNEL is None, reason="forcedist._kernel is not built")
def test_stance_values_check_their_arguments() -> None:
    assert KERNEL is not None
    n = 2
    G, w, a = np.zeros((3, 3 * n)), np.zeros(6), np.zeros((4 * n, 3))
    args = (np.zeros((3, 3 * n)), 1.0, np.zeros(6), 1.0, np.zeros((4, 2)),
            np.zeros((n, 3, 3)), np.zeros((n, 3)), np.ones(n), 1.0)
    KERNEL.stance_values(G, w, a, None, *args)
    with pytest.raises(ValueError, match="a must be float64 with 24 values"):
        KERNEL.stance_values(G, w, np.zeros((3, 3)), None, *args)
    with pytest.raises(ValueError, match="G must be float64 with 18 values"):
        KERNEL.stance_values(np.zeros(3), w, a, None, *args)
    cone = (*args[:4], None, *args[5:])
    with pytest.raises(ValueError, match="need b"):
        KERNEL.stance_values(G, w, np.zeros((n, 3)), None, *cone)
    KERNEL.stance_values(G, w, np.zeros((n, 3)), np.zeros(n), *cone)
    with pytest.raises(ValueError, match="axes has 9 values"):
        KERNEL.stance_values(G, w, a, None, *args[:5], np.zeros((1, 3, 3)), *args[6:])


@pytest.mark.skipif(KERNEL is None, reason="forcedist._kernel is not built")
def test_friction_rows_check_their_arguments() -> None:
    assert KERNEL is not None
    u, axes, normals, mus = np.zeros((4, 2)), np.zeros((2, 3, 3)), np.zeros((2, 3)), np.ones(2)
    with pytest.raises(ValueError, match="out must be float64 with 24 values"):
        KERNEL.friction_rows(np.zeros((7, 3)), u, axes, normals, mus)
    with pytest.raises(ValueError, match="axes has 9 values"):
        KERNEL.friction_rows(np.zeros((8, 3)), u, axes[:1], normals, mus)
    with pytest.raises(ValueError, match="directions"):
        KERNEL.friction_rows(np.zeros((8, 3)), np.zeros(7), axes, normals, mus)
    readonly = np.zeros((8, 3))
    readonly.setflags(write=False)
    with pytest.raises((ValueError, BufferError)):
        KERNEL.friction_rows(readonly, u, axes, normals, mus)


@pytest.mark.skipif(KERNEL is None, reason="forcedist._kernel is not built")
@settings(derandomize=True, deadline=None, max_examples=80)
@given(stance=stances(2, 12), seed=st.integers(0, 2**32 - 1), friction=st.sampled_from(
    ["pyramid", "cone", "polyhedral-8", "polyhedral-6-outer"]))
def test_primal_proof_matches_numpy(stance: forcedist.Stance, seed: int, friction: str) -> None:
    """The stability proof (balance, smallest margin, residual): the kernel's against
    numpy's, the margin to 1e-13 of the load, the residual to 1e-15, forces inside and
    outside friction."""
    from forcedist.model.certificates import primal_proof

    rng = np.random.default_rng(seed)
    model = forcedist.get_friction(friction)
    forces = (stance.normals * stance.load_scale / stance.n
              + rng.normal(0, 0.1, (stance.n, 3)) * stance.load_scale)
    proof = primal_proof(stance, model, forces)
    saved = kernel.compiled
    kernel.compiled = None
    try:
        reference = primal_proof(stance, model, forces)
    finally:
        kernel.compiled = saved
    assert proof.margin_N == pytest.approx(reference.margin_N, abs=1e-13 * stance.load_scale)
    assert proof.residual == pytest.approx(reference.residual, abs=1e-15)
    assert proof.hard_violation_N == reference.hard_violation_N == 0.0


@pytest.mark.skipif(KERNEL is None, reason="forcedist._kernel is not built")
def test_margin_checks_its_arguments() -> None:
    assert KERNEL is not None
    V, q, w, G, mus = np.zeros((12, 6)), np.zeros(6), np.zeros(6), np.zeros((6, 6)), np.ones(2)
    none = np.zeros((0, 2))
    assert KERNEL.margin(V, q, w, G, mus, 1, 1.0, none) == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="Gpinv has 18 values"):
        KERNEL.margin(V, q, w, np.zeros((3, 6)), mus, 1, 1.0, none)
    with pytest.raises(ValueError, match="unknown friction kind"):
        KERNEL.margin(V, q, w, G, mus, 5, 1.0, none)
    with pytest.raises(ValueError, match="directions"):
        KERNEL.margin(V, q, w, G, mus, 2, 1.0, np.zeros((1, 2)))


@settings(derandomize=True, deadline=None, max_examples=60)
@given(seed=st.integers(0, 2**32 - 1), zero=st.integers(0, 4), nonneg=st.integers(0, 10),
       soc=st.lists(st.integers(1, 4), max_size=5), n=st.integers(1, 12),
       quadratic=st.booleans())
def test_the_batch_certificate_matches_one_by_one(seed: int, zero: int, nonneg: int,
                                                  soc: list[int], n: int,
                                                  quadratic: bool) -> None:
    """certify_batch (second-order cones included) against certify_optimal on each row:
    the verdict alike, the dual violation and both objectives to 1e-12."""
    from forcedist.solvers.native.batch import BatchData, certify_batch

    rng = np.random.default_rng(seed)
    rows = [_data(rng, zero, nonneg, tuple(soc), n, quadratic) for _ in range(5)]
    pairs = []
    for data in rows:
        x, y = rng.normal(0, 1.0, n), rng.normal(0, 1.0, data.m)
        y[zero:] = np.abs(y[zero:])
        pairs.append((x, y))
    batch = BatchData(np.stack([d.dense for d in rows]), np.stack([d.b for d in rows]),
                      np.stack([d.c for d in rows]), np.array([d.offset for d in rows]),
                      None if not quadratic else np.stack([d.dense_P for d in rows]),
                      rows[0].dims)
    cert = certify_batch(batch, np.stack([p[0] for p in pairs]), np.stack([p[1] for p in pairs]),
                         1e3)
    for i, (data, (x, y)) in enumerate(zip(rows, pairs, strict=True)):
        one = certify_optimal(data, x, y, 1e3)
        assert bool(cert.certified[i]) == one.certified
        assert cert.dual[i] == pytest.approx(one.dual, rel=1e-12, abs=1e-14)
        assert cert.primal_objective[i] == pytest.approx(one.primal_objective, rel=1e-12,
                                                         abs=1e-12)
        assert cert.dual_objective[i] == pytest.approx(one.dual_objective, rel=1e-12,
                                                       abs=1e-12)
