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
from typing import Any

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


@settings(derandomize=True, deadline=None, max_examples=40)
@given(seed=st.integers(0, 2**32 - 1), zero=st.integers(0, 4), nonneg=st.integers(0, 10),
       soc=st.lists(st.integers(1, 4), max_size=5), n=st.integers(1, 12),
       quadratic=st.booleans())
def test_the_batch_certificate_is_numpys_with_the_kernel(seed: int, zero: int, nonneg: int,
                                                         soc: list[int], n: int,
                                                         quadratic: bool) -> None:
    """certify_batch through the kernel (certify_many) against its numpy path: the verdict
    alike and the figures to 1e-12, a row with a non-finite x not certified by either."""
    from forcedist.solvers.native.batch import BatchData, certify_batch

    if KERNEL is None:
        pytest.skip("the kernel is not built")
    rng = np.random.default_rng(seed)
    rows = [_data(rng, zero, nonneg, tuple(soc), n, quadratic) for _ in range(6)]
    x = rng.normal(0, 1.0, (6, n))
    y = rng.normal(0, 1.0, (6, rows[0].m))
    y[:, zero:] = np.abs(y[:, zero:])
    x[5, 0] = np.nan
    batch = BatchData(np.stack([d.dense for d in rows]), np.stack([d.b for d in rows]),
                      np.stack([d.c for d in rows]), np.array([d.offset for d in rows]),
                      None if not quadratic else np.stack([d.dense_P for d in rows]),
                      rows[0].dims)
    tol = 1e3
    got = certify_batch(batch, x, y, tol)
    saved = kernel.compiled
    kernel.compiled = None
    try:
        want = certify_batch(batch, x, y, tol)
    finally:
        kernel.compiled = saved
    np.testing.assert_array_equal(got.certified, want.certified)
    assert not got.certified[5]
    for name in ("dual", "primal_objective", "dual_objective"):
        np.testing.assert_allclose(getattr(got, name)[:5], getattr(want, name)[:5],
                                   rtol=1e-12, atol=1e-12)


def test_certify_many_checks_its_arguments() -> None:
    if KERNEL is None:
        pytest.skip("the kernel is not built")
    A, b, c, x, y = np.zeros((2, 3, 2)), np.zeros((2, 3)), np.zeros((2, 2)), np.zeros(
        (2, 2)), np.zeros((2, 3))
    out = np.zeros((2, 6))
    KERNEL.certify_many(A, b, c, None, x, y, 1, 2, (), out)
    assert (out[:, 0] == 1.0).all() and (out[:, 1:] == 0.0).all()
    with pytest.raises(ValueError, match="cone has 4 rows"):
        KERNEL.certify_many(A, b, c, None, x, y, 2, 2, (), out)
    with pytest.raises(ValueError, match=r"\(N, 6\)"):
        KERNEL.certify_many(A, b, c, None, x, y, 1, 2, (), np.zeros(5))
    with pytest.raises(ValueError, match="A has"):
        KERNEL.certify_many(A[:1], b, c, None, x, y, 1, 2, (), out)
    with pytest.raises(ValueError, match="read-only"):
        frozen = np.zeros((2, 6))
        frozen.flags.writeable = False
        KERNEL.certify_many(A, b, c, None, x, y, 1, 2, (), frozen)


@pytest.mark.usefixtures("every_group_batched")
@pytest.mark.parametrize("method", ["min-max-force", "min-norm-friction", "feasibility"])
def test_the_gathered_batch_data_is_the_sparse_products(method: str) -> None:
    """batch_data by the compiled gather (Gather.many) against its sparse products, on
    the parameter vectors of real stances: the same data, entry for entry."""
    from forcedist.formulations import batched
    from forcedist.model.stance_batch import StanceBatch
    from forcedist.solvers.native import batch as native_batch

    if KERNEL is None:
        pytest.skip("the kernel is not built")
    seen: dict[str, Any] = {}
    original = batched.batch_data

    def spy(native: Any, vectors: np.ndarray) -> Any:
        seen.setdefault("args", (native, vectors.copy()))
        return original(native, vectors)

    batched.batch_data = spy
    try:
        forcedist.solve_many(StanceBatch.from_stances(perturbed(asv_six(), 7, seed=3)), method,
                             friction="pyramid")
    finally:
        batched.batch_data = original
    native, vectors = seen["args"]
    got = native_batch._gathered(native, vectors)
    assert got is not None
    saved = kernel.compiled
    kernel.compiled = None
    try:
        want = native_batch.batch_data(native, vectors)
    finally:
        kernel.compiled = saved
    for name in ("A", "b", "c", "offset", "P"):
        a, b = getattr(got, name), getattr(want, name)
        assert (a is None) == (b is None)
        if a is not None:
            np.testing.assert_allclose(a, b, rtol=1e-15, atol=0.0)


# ----- Gather, the lane and check ---------------------------------------------------------
def _compiled() -> object:
    compiled = kernel.compiled
    if compiled is None:
        pytest.skip("the kernel is not built")
    return compiled


def _random_plan(rng: np.random.Generator, sizes: list[int], targets_n: list[int],
                 count: int) -> tuple[np.ndarray, np.ndarray]:
    """A gather plan of up to ``count`` rows, each target entry written at most once, from
    random source entries, and its coefficients."""
    where = [(t, i) for t in range(len(targets_n)) for i in range(targets_n[t])]
    chosen = rng.choice(len(where), size=min(count, len(where)), replace=False)
    rows = []
    for c in chosen:
        t, i = where[c]
        s = int(rng.integers(0, len(sizes)))
        rows.append([s, int(rng.integers(0, sizes[s])), t, i])
    return np.array(rows, dtype=np.int64), rng.normal(size=len(rows))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), count=st.integers(1, 60))
def test_a_gather_does_what_gather_does(seed: int, count: int) -> None:
    """Gather (its plan checked once, kept in runs) writes what the gather function
    writes, entry for entry, from random plans over three sources and two targets."""
    compiled: Any = _compiled()
    rng = np.random.default_rng(seed)
    sizes, targets_n = [5, 1, 7], [40, 30]
    plan, coef = _random_plan(rng, sizes, targets_n, count)
    sources = tuple(rng.normal(size=k) for k in sizes)
    want = (np.zeros(40), np.zeros(30))
    compiled.gather(sources, np.array(sizes, dtype=np.int64), plan, coef, want)
    got = (np.zeros(40), np.zeros(30))
    compiled.Gather(sizes, plan, coef, targets_n)(sources, got)
    for a, b in zip(got, want, strict=True):
        np.testing.assert_array_equal(a, b)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), count=st.integers(1, 60), instances=st.integers(0, 9))
def test_gather_many_is_the_gather_instance_by_instance(seed: int, count: int,
                                                        instances: int) -> None:
    """Gather.many on N stacked instances writes, row by row, what the Gather's call
    writes on that row's sources, and leaves the entries outside the plan as they were."""
    compiled: Any = _compiled()
    rng = np.random.default_rng(seed)
    sizes, targets_n = [5, 1, 7], [40, 30]
    plan, coef = _random_plan(rng, sizes, targets_n, count)
    g = compiled.Gather(sizes, plan, coef, targets_n)
    sources = tuple(rng.normal(size=(instances, k)) for k in sizes)
    before = tuple(rng.normal(size=(instances, k)) for k in targets_n)
    got = tuple(t.copy() for t in before)
    g.many(sources, got)
    for k in range(instances):
        want = tuple(t[k].copy() for t in before)
        g(tuple(s[k] for s in sources), want)
        for a, b in zip(got, want, strict=True):
            np.testing.assert_array_equal(a[k], b)


def test_gather_many_refuses_mismatched_rows() -> None:
    compiled: Any = _compiled()
    g = compiled.Gather([3], np.array([[0, 1, 0, 0]], dtype=np.int64), np.ones(1), [2])
    with pytest.raises(ValueError, match="rows"):
        g.many((np.zeros((4, 3)),), (np.zeros((3, 2)),))
    with pytest.raises(ValueError, match="rows"):
        g.many((np.zeros(7),), (np.zeros((3, 2)),))
    with pytest.raises(ValueError, match="1 sources"):
        g.many((np.zeros((2, 3)), np.zeros((2, 3))), (np.zeros((2, 2)),))
    with pytest.raises(TypeError):
        g.many((np.zeros((2, 3), dtype=np.float32),), (np.zeros((2, 2)),))


def test_a_gather_refuses_what_it_cannot_do() -> None:
    compiled: Any = _compiled()
    plan = np.array([[0, 1, 0, 0]], dtype=np.int64)
    with pytest.raises(ValueError, match="out of range"):
        compiled.Gather([1], plan, np.ones(1), [2])
    with pytest.raises(ValueError, match="again"):
        compiled.Gather([3], np.array([[0, 1, 0, 0], [0, 2, 0, 0]], dtype=np.int64),
                        np.ones(2), [2])
    with pytest.raises(ValueError, match="int64"):
        compiled.Gather([3], plan.astype(np.int32), np.ones(1), [2])
    g = compiled.Gather([3], plan, np.ones(1), [2])
    with pytest.raises(ValueError, match="expected 3"):
        g((np.zeros(4),), (np.zeros(2),))
    with pytest.raises(ValueError, match="target 0"):
        g((np.zeros(3),), (np.zeros(5),))
    with pytest.raises(ValueError, match="1 sources"):
        g((np.zeros(3), np.zeros(3)), (np.zeros(2),))
    with pytest.raises(TypeError):
        g((np.zeros(3, dtype=np.float32),), (np.zeros(2),))


def _lp(rng: np.random.Generator, m: int, n: int, zero: int) -> tuple[np.ndarray, ...]:
    """A feasible, bounded LP min c'x, A[:zero] x = b, A[zero:] x <= b (box rows included)."""
    A = rng.normal(size=(m, n))
    A[zero: zero + 2 * n] = np.vstack([np.eye(n), -np.eye(n)])
    x0 = rng.uniform(-0.5, 0.5, n)
    b = A @ x0
    b[zero:] += rng.uniform(0.0, 1.0, m - zero)
    b[zero: zero + 2 * n] = 1.0 + np.abs(np.concatenate([x0, -x0]))
    return np.ascontiguousarray(A), b, rng.normal(size=n)


def _lp_lane(compiled: Any, A: np.ndarray, b: np.ndarray, c: np.ndarray, zero: int,
             written: np.ndarray) -> tuple[Any, np.ndarray, tuple[np.ndarray, ...]]:
    """An LPLane whose gather writes A's entries at ``written`` (flat indices; the rest of
    the dense A stays zero), b and c from one source: (lane, source, (dense A, x, y))."""
    m, n = A.shape
    source = np.concatenate([A.ravel()[written], b, c])
    rows = ([[0, k, 0, int(e)] for k, e in enumerate(written)]
            + [[0, written.size + i, 1, i] for i in range(m)]
            + [[0, written.size + m + j, 2, j] for j in range(n)])
    plan = np.array(rows, dtype=np.int64)
    gather = compiled.Gather([source.size], plan, np.ones(len(rows)), [m * n, m, n])
    dense, bb, cc = np.zeros((m, n)), np.zeros(m), np.zeros(n)
    x, y = np.zeros(n), np.zeros(m)
    basis = np.full(n + 2, -1, dtype=np.int64)
    memo = np.zeros(1 + m * n + 2 * (m + n))
    lane = compiled.LPLane(gather, (dense, bb, cc), dense, bb, cc, m, n, zero, x, y, basis,
                           memo, 0)
    return lane, source, (dense, x, y)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_the_lane_is_gather_simplex_and_certify(seed: int) -> None:
    """An LPLane's call equals gather, then lp_solve (the same warm start and memo state),
    then certify, on random LPs, bitwise; the same data again is the memo's answer."""
    compiled: Any = _compiled()
    rng = np.random.default_rng(seed)
    m, n, zero = 14, 4, 2
    A, b, c = _lp(rng, m, n, zero)
    # the data come from one source: A's entries, b and c, through a plan
    lane, source, (_, x, y) = _lp_lane(compiled, A, b, c, zero, np.arange(m * n))
    info = np.zeros(7)
    code = lane((source,), info)
    wx, wy = np.zeros(n), np.zeros(m)
    status, iterations = np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
    compiled.lp_solve(A, b, c, m, n, zero, wx, wy, status, iterations, 0)
    assert code == status[0] == 0
    np.testing.assert_array_equal(x, wx)
    np.testing.assert_array_equal(y, wy)
    assert info[0] == 1.0 and info[6] == iterations[0]
    cert = compiled.certify(A, b, c, None, wx, wy, zero, m - zero, ())
    np.testing.assert_array_equal(info[1:6], cert)
    # the same data again: the memo's answer, no pivots
    x[:], y[:] = 0.0, 0.0
    assert lane((source,), info) == 0 and info[6] == 0
    np.testing.assert_array_equal(x, wx)
    with pytest.raises(ValueError):
        lane((source[:-1],), info)
    with pytest.raises(ValueError, match="info"):
        lane((source,), np.zeros(6))


def test_lp_gathered_checks_its_arguments() -> None:
    compiled: Any = _compiled()
    g = compiled.Gather([2], np.array([[0, 0, 0, 0], [0, 1, 1, 0]], dtype=np.int64),
                        np.ones(2), [1, 1, 1, 1])
    targets = (np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1))
    at = np.array([0, 1, 2, 3], dtype=np.int64)
    N, m, n = 2, 1, 1

    def call(**changed: Any) -> None:
        args = dict(gather=g, targets=targets, at=at, vectors=np.zeros((N, 2)), m=m, n=n,
                    zero=0, x=np.zeros((N, n)), y=np.zeros((N, m)),
                    status=np.zeros(N, dtype=np.int64), iterations=np.zeros(N, dtype=np.int64),
                    max_iterations=0, basis=np.full(n + 2, -1, dtype=np.int64),
                    memo=np.zeros(1 + m * n + 2 * (m + n)), cert=np.zeros((N, 6)),
                    b_out=np.zeros((N, m)), c_out=np.zeros((N, n)), offset_out=np.zeros(N))
        args.update(changed)
        compiled.lp_gathered(*args.values())

    call()  # min x s.t. x <= 0 (the vector's entries give A = 1, b = 0): unbounded
    with pytest.raises(ValueError, match="N rows"):
        call(vectors=np.zeros(5))
    with pytest.raises(ValueError, match="at must name"):
        call(at=np.array([0, 1, 2, 7], dtype=np.int64))
    with pytest.raises(TypeError, match="at must be int64"):
        call(at=np.array([0, 1, 2], dtype=np.int64))
    with pytest.raises(ValueError, match="float64 with 12 values"):
        call(cert=np.zeros((N, 5)))
    with pytest.raises(ValueError, match="takes 2 sources"):
        compiled.lp_gathered(compiled.Gather([1, 1], np.zeros((0, 4), dtype=np.int64),
                                             np.zeros(0), [1]), (np.zeros(1),), at,
                             np.zeros(2), 1, 1, 0, *([None] * 4), 0, *([None] * 6))


@pytest.mark.parametrize(("threads", "two_sources"), [(1, False), (2, False), (3, False),
                                                    (4, False), (50, False), (1, True),
                                                    (2, True)])
def test_lp_gathered_on_threads_solves_each_instance_and_ends_as_one_pass(
        threads: int, two_sources: bool) -> None:
    """N = 70 instances of min -x s.t. a x <= b (a, b from each vector, or from two
    sources of N rows; c = -1 kept in its target): x = b / a and y = 1 / a, hand-worked,
    whatever the threads (at most one per 16 instances: 50 asked gives 4); after the
    call the targets hold the last instance's data and the memo its optimum, as after
    one pass."""
    compiled: Any = _compiled()
    plan = (np.array([[0, 0, 0, 0], [1, 0, 1, 0]], dtype=np.int64) if two_sources
            else np.array([[0, 0, 0, 0], [0, 1, 1, 0]], dtype=np.int64))
    g = compiled.Gather([1, 1] if two_sources else [2], plan, np.ones(2), [1, 1, 1, 1])
    N, m, n = 70, 1, 1
    rng = np.random.default_rng(threads)
    vectors = np.column_stack([rng.uniform(0.5, 2.0, N), rng.uniform(-3.0, 3.0, N)])
    given: Any = ((np.ascontiguousarray(vectors[:, 0]), np.ascontiguousarray(vectors[:, 1]))
                  if two_sources else vectors)
    if two_sources:
        with pytest.raises(ValueError, match="N rows"):
            compiled.lp_gathered(g, (np.zeros(1),) * 4, np.array([0, 1, 2, 3], dtype=np.int64),
                                 (given[0], given[1][:-1]), m, n, 0, np.zeros((N, n)),
                                 np.zeros((N, m)), np.zeros(N, dtype=np.int64),
                                 np.zeros(N, dtype=np.int64), 0,
                                 np.full(n + 2, -1, dtype=np.int64),
                                 np.zeros(1 + m * n + 2 * (m + n)), np.zeros((N, 6)),
                                 np.zeros((N, m)), np.zeros((N, n)), np.zeros(N))
    targets = (np.zeros(1), np.zeros(1), np.array([-1.0]), np.array([0.25]))
    x, y = np.zeros((N, n)), np.zeros((N, m))
    status, iterations = np.zeros(N, dtype=np.int64), np.zeros(N, dtype=np.int64)
    basis, memo = np.full(n + 2, -1, dtype=np.int64), np.zeros(1 + m * n + 2 * (m + n))
    cert, b_out, c_out, off = np.zeros((N, 6)), np.zeros((N, m)), np.zeros((N, n)), np.zeros(N)
    compiled.lp_gathered(g, targets, np.array([0, 1, 2, 3], dtype=np.int64), given, m, n,
                         0, x, y, status, iterations, 0, basis, memo, cert, b_out, c_out,
                         off, threads)
    assert status.tolist() == [0] * N
    np.testing.assert_allclose(x[:, 0], vectors[:, 1] / vectors[:, 0], rtol=1e-14)
    np.testing.assert_allclose(y[:, 0], 1.0 / vectors[:, 0], rtol=1e-14)
    assert (cert[:, 0] == 1.0).all()
    np.testing.assert_array_equal(b_out[:, 0], vectors[:, 1])
    assert (c_out == -1.0).all() and (off == 0.25).all()
    assert targets[0][0] == vectors[-1, 0] and targets[1][0] == vectors[-1, 1]
    assert memo[0] == 1.0
    np.testing.assert_array_equal(memo[1:], [vectors[-1, 0], vectors[-1, 1], -1.0,
                                             x[-1, 0], y[-1, 0]])
    assert basis[0] >= 0


@pytest.mark.parametrize("threads", [1, 2])
def test_lp_gathered_reads_the_constant_entries_of_a(threads: int) -> None:
    """The simplex reads A through the entries the gather writes and those nonzero when
    the call starts (its pattern): min x s.t. a x <= b (a, b gathered), -x <= 5 (A's -1 and
    b's 5 constant in the targets) has x = -5 and y = (0, 1), hand-worked (a >= 0.7 and
    b >= -3 keep the first row slack); a pattern without the constant row would leave it
    0 x <= 5 and the LP unbounded.  A last instance infeasible leaves no optimum in the
    memo, on any number of threads."""
    compiled: Any = _compiled()
    # vector (a, b) -> A[0, 0] (dense target 0, entry 0) and b[0] (target 1, entry 0)
    g = compiled.Gather([2], np.array([[0, 0, 0, 0], [0, 1, 1, 0]], dtype=np.int64),
                        np.ones(2), [2, 2, 1, 1])
    N, m, n = 40, 2, 1
    rng = np.random.default_rng(3)
    vectors = np.column_stack([rng.uniform(0.7, 2.0, N), rng.uniform(-3.0, 3.0, N)])
    targets = (np.array([0.0, -1.0]), np.array([0.0, 5.0]), np.array([1.0]), np.zeros(1))
    x, y = np.zeros((N, n)), np.zeros((N, m))
    status, iterations = np.zeros(N, dtype=np.int64), np.zeros(N, dtype=np.int64)
    compiled.lp_gathered(g, targets, np.array([0, 1, 2, 3], dtype=np.int64), vectors, m, n,
                         0, x, y, status, iterations, 0, np.full(n + 2, -1, dtype=np.int64),
                         np.zeros(1 + m * n + 2 * (m + n)), np.zeros((N, 6)),
                         np.zeros((N, m)), np.zeros((N, n)), np.zeros(N), threads)
    assert status.tolist() == [0] * N
    np.testing.assert_allclose(x[:, 0], -5.0, rtol=1e-14)
    np.testing.assert_allclose(y, np.tile([0.0, 1.0], (N, 1)), atol=1e-14)
    # the last instance infeasible (x <= -6 and x >= -5): the memo holds no optimum after
    # the call, as after one pass
    vectors[-1] = (1.0, -6.0)
    memo = np.zeros(1 + m * n + 2 * (m + n))
    compiled.lp_gathered(g, targets, np.array([0, 1, 2, 3], dtype=np.int64), vectors, m, n,
                         0, x, y, status, iterations, 0, np.full(n + 2, -1, dtype=np.int64),
                         memo, np.zeros((N, 6)), np.zeros((N, m)), np.zeros((N, n)),
                         np.zeros(N), threads)
    assert status[-1] == 1 and (status[:-1] == 0).all() and memo[0] == 0.0


def test_a_lane_checks_its_arrays() -> None:
    compiled: Any = _compiled()
    gather = compiled.Gather([1], np.array([[0, 0, 0, 0]], dtype=np.int64), np.ones(1), [6])
    targets = (np.zeros(6),)
    args = [gather, targets, np.zeros(6), np.zeros(3), np.zeros(2), 3, 2, 1, np.zeros(2),
            np.zeros(3), np.full(4, -1, dtype=np.int64), np.zeros(1 + 6 + 10), 0]
    compiled.LPLane(*args)
    for k, bad in [(2, np.zeros(5)), (8, np.zeros(3)), (10, np.full(4, -1, dtype=np.int32)),
                   (11, np.zeros(3))]:
        wrong = list(args)
        wrong[k] = bad
        with pytest.raises(ValueError):
            compiled.LPLane(*wrong)
    wrong = list(args)
    wrong[7] = 4  # zero > m
    with pytest.raises(ValueError, match="zero"):
        compiled.LPLane(*wrong)


def _daqp_entry() -> tuple[int, int]:
    from forcedist.solvers.native.daqp_ import C_API_VERSIONS, c_entry

    found = c_entry()
    if found is None:
        from importlib import metadata

        version = metadata.version("daqp")
        assert version not in C_API_VERSIONS, "a DAQP of C_API_VERSIONS must give its entry"
        pytest.skip(f"DAQP {version} is not a version whose C structs the kernel declares")
    return found


def _daqp_lane(compiled: Any, A: np.ndarray, b: np.ndarray, c: np.ndarray,
               P: np.ndarray | None, zero: int, settings: dict[str, Any]) -> tuple[Any, ...]:
    """A DaqpLane over one source (A's entries, b, c and P's) and its arrays."""
    m, n = A.shape
    parts = [A.ravel(), b, c] + ([] if P is None else [P.ravel()])
    source = np.concatenate(parts)
    rows, at = [], 0
    for t, part in enumerate(parts):
        rows += [[0, at + k, t, k] for k in range(part.size)]
        at += part.size
    plan = np.array(rows, dtype=np.int64)
    sizes = [p.size for p in parts]
    gather = compiled.Gather([source.size], plan, np.ones(len(rows)), sizes)
    arrays = (np.zeros((m, n)), np.zeros(m), np.zeros(n)) + (
        () if P is None else (np.zeros((n, n)),))
    x, y = np.zeros(n), np.zeros(m)
    quadprog, defaults = _daqp_entry()
    lane = compiled.DaqpLane(gather, arrays, arrays[0], arrays[1], arrays[2],
                             None if P is None else arrays[3], m, n, zero, x, y, quadprog,
                             defaults, settings)
    return lane, source, x, y


@settings(max_examples=25, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31 - 1), quadratic=st.booleans(),
       semidefinite=st.booleans())
def test_the_daqp_lane_is_gather_daqp_and_certify(seed: int, quadratic: bool,
                                                  semidefinite: bool) -> None:
    """A DaqpLane's call equals gather, then daqp.solve with the same settings, then
    certify, on random LPs and QPs (positive definite, or semidefinite with DAQP's
    proximal iterations), bitwise."""
    import daqp

    compiled: Any = _compiled()
    rng = np.random.default_rng(seed)
    m, n, zero = 14, 4, 2
    A, b, c = _lp(rng, m, n, zero)
    P = None
    settings_: dict[str, Any] = {"primal_tol": 1e-9}
    if quadratic:
        M = rng.normal(size=(n, n))
        P = M @ M.T + (0.0 if semidefinite else 1.0) * np.eye(n)
        if semidefinite:
            P[:, -1] = P[-1, :] = 0.0
            settings_["eps_prox"] = 0.1
    lane, source, x, y = _daqp_lane(compiled, A, b, c, P, zero, settings_)
    info = np.zeros(7)
    code = lane((source,), info)
    blower = np.concatenate([b[:zero], np.full(m - zero, -1e20)])
    sense = np.zeros(m, dtype=np.int32)
    sense[:zero] = 5
    wx, _, flag, got = daqp.solve(P, c, A, b, blower, sense, **settings_)
    assert flag in (1, 2) and code == 0
    np.testing.assert_array_equal(x, wx)
    np.testing.assert_array_equal(y, got["lam"])
    assert info[0] == 1.0 and info[6] == got["iterations"]
    cert = compiled.certify(A, b, c, P, wx, got["lam"], zero, m - zero, ())
    np.testing.assert_array_equal(info[1:6], cert)
    # DAQP reached the optimum these LPs and QPs have (its proximal iterations on a
    # semidefinite P to about 3e-7: forcedist's certificate decides what is accepted)
    assert max(info[1:4]) < 1e-5


@settings(max_examples=10, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31 - 1), quadratic=st.booleans())
def test_daqp_batch_is_daqp_solve_instance_by_instance(seed: int, quadratic: bool) -> None:
    """daqp_batch on N instances equals daqp.solve on each (x, y, exit flag and
    iterations, bitwise), an infeasible instance among them."""
    import daqp

    compiled: Any = _compiled()
    quadprog, defaults = _daqp_entry()
    rng = np.random.default_rng(seed)
    N, m, n, zero = 5, 14, 4, 2
    items = [_lp(rng, m, n, zero) for _ in range(N)]
    A = np.array([it[0] for it in items])
    b = np.array([it[1] for it in items])
    c = np.array([it[2] for it in items])
    b[2, zero] = -b[2, zero + n] - 1.0  # x_0 <= b and -x_0 <= b' that cannot both hold
    P = None
    if quadratic:
        M = rng.normal(size=(N, n, n))
        P = np.ascontiguousarray(M @ M.transpose(0, 2, 1) + np.eye(n))
    settings_ = {"primal_tol": 1e-9}
    x, y = np.zeros((N, n)), np.zeros((N, m))
    flags, its = np.zeros(N, dtype=np.int64), np.zeros(N, dtype=np.int64)
    compiled.daqp_batch(quadprog, defaults, settings_, A, b, c, P, zero, x, y, flags, its)
    blower = np.full(m, -1e20)
    sense = np.zeros(m, dtype=np.int32)
    sense[:zero] = 5
    for k in range(N):
        blower[:zero] = b[k, :zero]
        wx, _, flag, info = daqp.solve(None if P is None else P[k], c[k], A[k], b[k], blower,
                                       sense, **settings_)
        assert flags[k] == flag and its[k] == info["iterations"]
        if flag in (1, 2):
            np.testing.assert_array_equal(x[k], wx)
            np.testing.assert_array_equal(y[k], info["lam"])
    assert flags[2] == -1 and set(flags.tolist()) - {-1} <= {1, 2}
    with pytest.raises(ValueError, match="x must"):
        compiled.daqp_batch(quadprog, defaults, settings_, A, b, c, P, zero, x[:2], y, flags,
                            its)
    with pytest.raises(TypeError, match="flags"):
        compiled.daqp_batch(quadprog, defaults, settings_, A, b, c, P, zero, x, y,
                            flags.astype(np.int32), its)


def test_the_daqp_lane_passes_on_an_exit_flag() -> None:
    """An infeasible instance: DAQP's exit flag -1 back, no certificate."""
    compiled: Any = _compiled()
    A = np.array([[1.0, 0.0], [1.0, 0.0], [-1.0, 0.0]])
    b = np.array([0.0, -1.0, -1.0])  # x1 = 0 and x1 >= 1
    lane, source, _, _ = _daqp_lane(compiled, A, b, np.zeros(2), np.eye(2), 1, {})
    info = np.full(7, 9.0)
    assert lane((source,), info) == -1
    assert info[0] == 0.0


def test_a_daqp_lane_checks_its_arguments() -> None:
    compiled: Any = _compiled()
    quadprog, defaults = _daqp_entry()
    gather = compiled.Gather([1], np.array([[0, 0, 0, 0]], dtype=np.int64), np.ones(1), [6])
    targets = (np.zeros(6),)
    args = [gather, targets, np.zeros(6), np.zeros(3), np.zeros(2), np.zeros(4), 3, 2, 1,
            np.zeros(2), np.zeros(3), quadprog, defaults, {"primal_tol": 1e-9}]
    compiled.DaqpLane(*args)
    for k, bad, match in [(2, np.zeros(5), "A must"), (5, np.zeros(3), "P must"),
                          (10, np.zeros(2), "y must"), (8, 4, "zero"), (11, 0, "entry"),
                          (13, {"tolerance": 1.0}, "no setting tolerance"),
                          (13, {"iter_limit": 2**40}, "iter_limit")]:
        wrong = list(args)
        wrong[k] = bad
        with pytest.raises((ValueError, OverflowError), match=match):
            compiled.DaqpLane(*wrong)
    wrong = list(args)
    wrong[13] = {"primal_tol": "tight"}
    with pytest.raises(TypeError):
        compiled.DaqpLane(*wrong)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(stance=stances(), seed=st.integers(0, 2**31 - 1),
       friction=st.sampled_from(["pyramid", "cone", "polyhedral-8"]))
def test_check_is_verify(stance: forcedist.Stance, seed: int, friction: str) -> None:
    """check (forces from x, verify's compiled checks and verdict) gives what
    forcedist.model.solution.verify's numpy path gives for those forces (the forces
    bitwise, the verdict, the dicts' keys, their values to 1e-14 relative, residuals and
    violations also to 1e-15 and 1e-14 of the load), on forces near a solution and far
    from one; with forces None (x's tail read in place) and through verify, bitwise."""
    from forcedist.model.friction import get_friction
    from forcedist.model.metrics import LOADED_FRACTION
    from forcedist.model.solution import DEFAULT_TOLERANCES, verify

    compiled: Any = _compiled()
    rng = np.random.default_rng(seed)
    model = get_friction(friction)
    form = model.kernel_form
    assert form is not None
    base = forcedist.solve(stance, "pseudo-inverse")
    assert base.forces is not None
    n = stance.n
    for noise in (0.0, 1e-9, 1e-3):
        x = np.concatenate([rng.normal(size=2), base.forces.ravel() / stance.load_scale
                            * (1.0 + noise * rng.normal(size=3 * n)), rng.normal(size=1)])
        F = stance.load_scale
        forces = np.empty((n, 3))
        got = compiled.check(stance.verification_matrix, x, 2, F, forces,
                             stance.centroid_wrench, stance.mus, form[0], form[1], form[2],
                             LOADED_FRACTION * F, None, F, stance.size,
                             DEFAULT_TOLERANCES.residual, DEFAULT_TOLERANCES.force)
        np.testing.assert_array_equal(forces, (x[2: 2 + 3 * n] * F).reshape(n, 3))
        with pytest.MonkeyPatch.context() as patch:  # verify's numpy path
            patch.setattr(forcedist.kernel, "compiled", None)
            want = verify(stance, forces, model, DEFAULT_TOLERANCES)
        assert got[0] == want[0] and list(got[1]) == list(want[1])
        assert list(got[2]) == list(want[2])
        for key, value in want[1].items():
            assert got[1][key] == pytest.approx(value, rel=1e-14, abs=1e-14 * F), key
        for key, value in want[2].items():  # the kernel's sums are compensated
            assert (got[2][key] is None) == (value is None), key
            floor = 1e-15 if key.endswith("_residual") else 0.0
            assert got[2][key] == pytest.approx(value, rel=1e-14, abs=floor), key
        # forces None: x[start:] are the forces themselves, read in place; verify calls it
        q = forces.ravel().copy()
        alone = compiled.check(stance.verification_matrix, q, 0, 1.0, None,
                               stance.centroid_wrench, stance.mus, form[0], form[1],
                               form[2], LOADED_FRACTION * F, None, F, stance.size,
                               DEFAULT_TOLERANCES.residual, DEFAULT_TOLERANCES.force)
        assert alone == got
        assert verify(stance, forces, model, DEFAULT_TOLERANCES) == got


def test_check_checks_its_arguments() -> None:
    compiled: Any = _compiled()
    V, w, mus = np.zeros((12, 6)), np.zeros(6), np.ones(2)
    ok = [V, np.zeros(8), 1, 1.0, np.zeros(6), w, mus, 0, 1.0, None, 0.0, None, 1.0, 1.0,
          1e-6, 1e-6]
    compiled.check(*ok)
    for k, bad in [(2, 3), (4, np.zeros(5)), (0, np.zeros((11, 6))), (6, np.ones(3)),
                   (7, 5)]:
        wrong = list(ok)
        wrong[k] = bad
        with pytest.raises(ValueError):
            compiled.check(*wrong)
    for start, x in [(9, np.zeros(8)), (0, np.zeros(13)), (8, np.zeros(8))]:
        wrong = list(ok)  # forces None: x[start:] must be 3 values a contact, V's n
        wrong[1], wrong[2], wrong[4] = x, start, None
        with pytest.raises(ValueError):
            compiled.check(*wrong)
    fine = list(ok)
    fine[1], fine[2], fine[4] = np.zeros(8), 2, None
    compiled.check(*fine)


_SWITCHED_OFF = """
import json, sys
import numpy as np
import forcedist
from forcedist.bench.stances import asv_six, perturbed
stances = perturbed(asv_six(), 6, seed=3)
out = {}
for method, options in [("min-max-force", {"norm": "inf", "tie_break": False}),
                        ("min-max-force", {"norm": "inf"}), ("min-norm-friction", {}),
                        ("feasibility", {})]:
    key = method + str(sorted(options.items()))
    one = [forcedist.solve(s, method, **options) for s in stances * 2]
    many = forcedist.solve_many(stances, method, **options)
    out[key] = {"status": [s.status for s in one] + list(map(str, many.status)),
                "forces": [s.forces.tolist() for s in one]
                + [many[i].forces.tolist() for i in range(len(stances))]}
json.dump(out, sys.stdout)
"""


def test_the_solves_answer_alike_with_the_kernel_switched_off() -> None:
    """With FORCEDIST_KERNEL=0 (the numpy checks, no lanes) the solves and batches of an
    LP, its tie-break, a QP and a verdict answer as with the kernel (a fresh process
    each: the switch is read at import), to 1e-9 of the load: forcedist's simplex and
    DAQP take the same data either way.  Before, a solve's short path stopped on an
    assertion there (the simplex's lane asked the kernel for its gather)."""
    import json
    import subprocess
    import sys

    answers = {}
    for switch in ("1", "0"):
        env = dict(os.environ, FORCEDIST_KERNEL=switch)
        done = subprocess.run([sys.executable, "-c", _SWITCHED_OFF], env=env,
                              capture_output=True, text=True, timeout=300, check=False)
        assert done.returncode == 0, done.stderr[-2000:]
        assert done.stderr == ""
        answers[switch] = json.loads(done.stdout)
    load = asv_six().load_scale
    on, off = answers["1"], answers["0"]
    assert on.keys() == off.keys() and len(on) == 4
    for key, got in off.items():
        assert got["status"] == on[key]["status"], key
        assert set(got["status"]) == {"optimal"}, key
        for a, b in zip(got["forces"], on[key]["forces"], strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * load, err_msg=key)


class _Other(np.ndarray):
    """An ndarray subclass: the kernel takes it through the buffer protocol, not off the
    array itself (get_view's shortcut is for exact ndarrays)."""


def _through_the_protocol(a: np.ndarray) -> np.ndarray:
    return a.view(_Other)


@pytest.mark.skipif(KERNEL is None, reason="forcedist._kernel is not built")
def test_the_kernel_reads_numpy_arrays_where_numpy_was_there_to_build_it() -> None:
    """setup.py builds against numpy's headers (a build requirement in pyproject.toml)."""
    assert KERNEL is not None
    assert KERNEL.READS_NUMPY == 1


@pytest.mark.skipif(KERNEL is None, reason="forcedist._kernel is not built")
@settings(derandomize=True, deadline=None, max_examples=30)
@given(seed=st.integers(0, 2**32 - 1))
def test_arrays_read_off_numpy_answer_as_through_the_buffer_protocol(seed: int) -> None:
    """The same certificate, the same LP answer and the same stance values, bitwise,
    whether the kernel reads the arrays straight off numpy or through the buffer
    protocol (an ndarray subclass, a memoryview)."""
    assert KERNEL is not None
    rng = np.random.default_rng(seed)
    data = _data(rng, 2, 8, (3,), 5, bool(seed % 2))
    x, y = rng.normal(0, 1, 5), rng.normal(0, 1, 13)
    args = (data.dense, data.b, data.c, data.dense_P, x, y)
    direct = KERNEL.certify(*args, 2, 8, (3,))
    other = KERNEL.certify(*(None if a is None else _through_the_protocol(a) for a in args),
                           2, 8, (3,))
    viewed = KERNEL.certify(*(None if a is None else memoryview(a) for a in args), 2, 8,
                            (3,))
    assert direct == other == viewed
    # the LP solver: its outputs written through either way
    A = np.vstack([rng.normal(0, 1, (2, 4)), np.eye(4), -np.eye(4)])
    b = np.concatenate([rng.normal(0, 0.1, 2), np.ones(8)])
    c = rng.normal(0, 1, 4)
    got = []
    for wrap in (np.asarray, _through_the_protocol):
        out = [np.zeros((1, 4)), np.zeros((1, 10)), np.zeros(1, np.int64), np.zeros(1, np.int64)]
        wrapped = [wrap(o) for o in out]
        KERNEL.lp_solve(wrap(A[None].copy()), wrap(b[None].copy()), wrap(c[None].copy()), 10,
                        4, 2, *wrapped, 0)
        got.append([np.asarray(o).copy() for o in wrapped])
    for a, o in zip(*got, strict=True):
        assert np.array_equal(a, o)
    assert got[0][2][0] == 0


@pytest.mark.skipif(KERNEL is None, reason="forcedist._kernel is not built")
def test_what_the_shortcut_passes_on_is_refused_as_before() -> None:
    """Arrays the shortcut does not take (another dtype, byte order, a read-only output,
    a strided view) go to the buffer protocol and get its errors."""
    assert KERNEL is not None
    A, b, c = np.zeros((3, 2)), np.zeros(3), np.zeros(2)
    x, y = np.zeros(2), np.zeros(3)
    with pytest.raises(TypeError, match="float64"):
        KERNEL.certify(A.astype(np.int64), b, c, None, x, y, 1, 2, ())
    with pytest.raises(TypeError, match="float64"):
        KERNEL.certify(A.astype(">f8"), b, c, None, x, y, 1, 2, ())
    with pytest.raises(ValueError, match="contiguous"):
        KERNEL.certify(np.zeros((3, 4))[:, ::2], b, c, None, x, y, 1, 2, ())
    frozen = np.zeros((1, 2))
    frozen.flags.writeable = False
    with pytest.raises((ValueError, BufferError, TypeError)):
        KERNEL.lp_solve(np.zeros((1, 3, 2)), np.zeros((1, 3)), np.zeros((1, 2)), 3, 2, 1,
                        frozen, np.zeros((1, 3)), np.zeros(1, np.int64),
                        np.zeros(1, np.int64), 0)
    with pytest.raises(TypeError, match="int64"):
        KERNEL.lp_solve(np.zeros((1, 3, 2)), np.zeros((1, 3)), np.zeros((1, 2)), 3, 2, 1,
                        np.zeros((1, 2)), np.zeros((1, 3)), np.zeros(1),
                        np.zeros(1, np.int64), 0)


def test_stack_copies_arrays_in_order_and_checks_them() -> None:
    """_kernel.stack: the arrays one after another, as np.concatenate gives them (bitwise);
    an array of another size or dtype, or an out of the wrong size, is a ValueError."""
    compiled: Any = _compiled()
    rng = np.random.default_rng(0)
    arrays = [rng.normal(size=(6, 3)) for _ in range(50)]
    out = np.empty((50, 6, 3))
    compiled.stack(arrays, out)
    np.testing.assert_array_equal(out, np.concatenate(arrays).reshape(50, 6, 3))
    compiled.stack([], np.empty(0))
    with pytest.raises(ValueError, match=r"arrays\[2\]"):
        compiled.stack([arrays[0], arrays[1], arrays[2][:5]], np.empty(54))
    with pytest.raises(ValueError, match=r"arrays\[1\]"):
        compiled.stack([arrays[0], arrays[1].astype(np.float32)], np.empty(36))
    with pytest.raises(ValueError, match="out must be"):
        compiled.stack(arrays[:2], np.empty(35))
    with pytest.raises(TypeError):
        compiled.stack(7, out)


def test_stacked_batches_equal_checked_ones() -> None:
    """StanceBatch.stacked (the kernel's copies) holds from_arrays' arrays for the same
    stances, bitwise, normal-force limits included."""
    from forcedist.bench.stances import asv_six, perturbed
    from forcedist.model.stance_batch import StanceBatch

    stances = perturbed(asv_six(), 30, seed=4)
    batch = StanceBatch.stacked(stances)
    np.testing.assert_array_equal(batch.positions, np.array([s.positions for s in stances]))
    np.testing.assert_array_equal(batch.normals, np.array([s.normals for s in stances]))
    np.testing.assert_array_equal(batch.mus, np.array([s.mus for s in stances]))
    np.testing.assert_array_equal(batch.wrenches, np.array([s.wrench for s in stances]))
    assert batch.max_normal_forces is None and not batch.positions.flags.writeable
    from forcedist.model.stance import Contact, Stance

    limited = [Stance(tuple(Contact(c.name, c.position, c.unit_normal, c.mu,
                                    1e4 if k % 2 else None)
                            for k, c in enumerate(s.contacts)), wrench=s.wrench, mu=s.mu)
               for s in stances]
    got = StanceBatch.stacked(limited)
    assert got.max_normal_forces is not None
    np.testing.assert_array_equal(got.max_normal_forces,
                                  np.array([s.max_normal_forces for s in limited]))
    assert (got.max_normal_forces[:, 1] == 1e4).all()


def test_stack_alike_stacks_alike_objects_and_names_the_first_misfit() -> None:
    """_kernel.stack_alike on plain objects: the fields copied in order (bitwise); the
    index of the first object of another class, another length, an `absent` attribute
    that is set, or a field that is not a float64 array of the size; -1 when all fit."""
    compiled: Any = _compiled()
    rng = np.random.default_rng(1)

    class Item:
        def __init__(self, k: int) -> None:
            self.parts = (1, 2, 3)
            self.extra: object = None
            self.flag = False
            self.a = rng.normal(size=(3, 2))
            self.b = rng.normal(size=4)

    class Other(Item):
        pass

    items = [Item(k) for k in range(20)]
    outs = (np.empty((20, 3, 2)), np.empty((20, 4)))
    args = ("parts", 3, ("extra", "flag"), ("a", "b"))
    assert compiled.stack_alike(items, Item, *args, outs) == -1
    np.testing.assert_array_equal(outs[0], np.array([it.a for it in items]))
    np.testing.assert_array_equal(outs[1], np.array([it.b for it in items]))
    assert compiled.stack_alike(items[:3] + [Other(0)], Item, *args,
                                (np.empty(24), np.empty(16))) == -1  # a subclass fits
    for k, spoil in [(4, lambda it: setattr(it, "parts", (1, 2))),
                     (7, lambda it: setattr(it, "extra", ())),
                     (9, lambda it: setattr(it, "flag", True)),
                     (11, lambda it: setattr(it, "b", it.b.astype(np.float32))),
                     (12, lambda it: setattr(it, "a", it.a.T)),  # not C-contiguous
                     (13, lambda it: setattr(it, "b", it.b[:3].copy())),
                     (15, lambda it: delattr(it, "b"))]:
        trial = [Item(j) for j in range(20)]
        spoil(trial[k])
        assert compiled.stack_alike(trial, Item, *args, outs) == k
    assert compiled.stack_alike(items[:5] + [object()], Item, *args,
                                (np.empty(36), np.empty(24))) == 5
    assert compiled.stack_alike([], Item, *args, (np.empty(0), np.empty(0))) == -1
    with pytest.raises(ValueError, match=r"outs\[1\]"):
        compiled.stack_alike(items, Item, *args, (outs[0], np.empty(79)))
    with pytest.raises(ValueError, match="fields and outs"):
        compiled.stack_alike(items, Item, *args, (outs[0],))
    with pytest.raises(TypeError):
        compiled.stack_alike(items, 3, *args, outs)
    with pytest.raises(TypeError):
        compiled.stack_alike(items, Item, "parts", 3, ("extra", 5), ("a", "b"), outs)


def test_stacked_alike_is_stacked_or_none() -> None:
    """StanceBatch.stacked_alike: stacked's arrays (bitwise) for stances of one shape; None
    when a stance has another contact count, a normal-force limit or linear constraints,
    or is not a Stance."""
    from forcedist.bench.stances import asv_six, perturbed, quadruped
    from forcedist.model.stance import Contact, LinearConstraints, Stance
    from forcedist.model.stance_batch import StanceBatch

    _compiled()
    stances = perturbed(asv_six(), 30, seed=5)
    got, want = StanceBatch.stacked_alike(stances), StanceBatch.stacked(stances)
    assert got is not None and got.max_normal_forces is None and got.names == want.names
    for key in ("positions", "normals", "mus", "wrenches"):
        np.testing.assert_array_equal(getattr(got, key), getattr(want, key))
        assert not getattr(got, key).flags.writeable
    s = stances[3]
    limited = Stance(tuple(Contact(c.name, c.position, c.unit_normal, c.mu, 1e4 if k == 2
                                   else None) for k, c in enumerate(s.contacts)),
                     wrench=s.wrench, mu=s.mu)
    constrained = Stance(s.contacts, wrench=s.wrench, mu=s.mu,
                         linear_constraints=LinearConstraints(np.eye(1, 3 * s.n), np.ones(1)))
    for odd in (limited, constrained, quadruped(), "stance"):
        assert StanceBatch.stacked_alike([*stances[:4], odd, *stances[4:]]) is None
    assert StanceBatch.stacked_alike([]) is None


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_the_lane_certifies_through_a_sparse_pattern_as_certify_does(seed: int) -> None:
    """An LPLane whose gather writes some of A's entries (the rest zero: the pattern the
    simplex and the certificate read A through): its certificate equals certify's on the
    dense A, bitwise (the zeros left out add nothing)."""
    compiled: Any = _compiled()
    rng = np.random.default_rng(seed)
    m, n, zero = 14, 4, 2
    A, b, c = _lp(rng, m, n, zero)
    keep = rng.uniform(size=(m, n)) < 0.5
    keep[zero: zero + 2 * n] = np.vstack([np.eye(n), np.eye(n)]).astype(bool)  # the box
    keep[:zero] = True
    A = np.where(keep, A, 0.0)
    x0 = np.linalg.lstsq(A[:zero], b[:zero], rcond=None)[0]  # feasible at x0 again:
    b[:zero] = A[:zero] @ x0
    b[zero: zero + 2 * n] = 1.0 + np.abs(np.concatenate([x0, -x0]))
    b[zero + 2 * n:] = A[zero + 2 * n:] @ x0 + rng.uniform(0.0, 1.0, m - zero - 2 * n)
    lane, source, (dense, x, y) = _lp_lane(compiled, A, b, c, zero,
                                           np.flatnonzero(keep.ravel()))
    info = np.zeros(7)
    code = lane((source,), info)
    np.testing.assert_array_equal(dense, A)
    assert code == 0 and info[0] == 1.0
    np.testing.assert_array_equal(info[1:6], compiled.certify(A, b, c, None, x, y, zero,
                                                              m - zero, ()))
