"""Many instances of one compiled problem (LP, QP, SOCP), and working sets (LP, QP).

- :func:`batch_data`: the dense conic data of N instances of one structure at
  once (:meth:`NativeProblem.data_batch`), and :func:`certify_batch`,
  forcedist's certificate (:func:`forcedist.solvers.native.certify.certify_optimal`)
  vectorised over them: what :mod:`forcedist.formulations.batched` solves a
  batch of stances with.
- :func:`working_set`: the rows an optimal pair keeps as equalities (a basis of
  its KKT system), and :func:`refine_on_working_set`: an inexact answer's exact
  primal-dual pair on its working set, by one KKT solve.

Nothing is assumed: an instance is ``optimal`` only with its certificate.
Knows no stance.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

import forcedist.kernel as kernel
from forcedist.solvers.native.certify import Certificate, cones_of
from forcedist.solvers.native.compiler import ConicData, Dims, NativeProblem


@dataclass
class BatchData:
    """N instances of one conic structure, dense.

    Attributes
    ----------
    A, b, c, offset
        (N, m, n), (N, m), (N, n), (N,); A is ``None`` where the instances were solved
        and certified as their data was made, one by one (``lp_gathered``), and the
        dense batch was never formed.
    P
        (N, n, n) or ``None`` for a linear objective.
    dims
        The cone.
    """

    A: NDArray[np.float64] | None
    b: NDArray[np.float64]
    c: NDArray[np.float64]
    offset: NDArray[np.float64]
    P: NDArray[np.float64] | None
    dims: Dims

    def __len__(self) -> int:
        return int(self.b.shape[0])


#: Largest dense batch array (bytes) a compiled problem keeps for its next batch.  A
#: batch's dense A and P are the batch path's largest arrays (60 six-contact stances: 0.9
#: and 0.3 MB), above glibc's threshold for mapping fresh pages from the system: made
#: anew at every batch they cost their page faults every time (a batch's dense data took
#: 775-831 us in the flow of solve_many with the tie-break, against 89-106 us alone, and
#: 181 us with malloc told to keep its memory; measured 2026-12-19).
BATCH_KEEP_BYTES = 1 << 24


def _kept(native: NativeProblem, name: str, rows: int, width: int) -> NDArray[np.float64]:
    """A zeroed-once (rows, width) array for ``native``'s batch data, kept between batches
    where it is small enough (:data:`BATCH_KEEP_BYTES`).  Only a structure's fixed
    nonzero positions are ever written, so the other entries stay zero."""
    buf = native.batch_buffers.get(name)
    if buf is not None and buf.shape[0] >= rows and buf.shape[1] == width:
        return buf[:rows]
    buf = np.zeros((rows, width))
    if buf.nbytes <= BATCH_KEEP_BYTES:
        native.batch_buffers[name] = buf
    return buf


def batch_data(native: NativeProblem, vectors: NDArray[np.float64]) -> BatchData:
    """The dense data of N parameter vectors (N, width): the compiled gather run on each
    (one kernel call, :func:`_gathered`) where the problem has one, else one sparse
    product per block.

    A and P are views of arrays the compiled problem keeps (:func:`_kept`): the next
    batch of the same problem writes over them.
    """
    count = vectors.shape[0]
    m, n = native.m, native.n
    gathered = _gathered(native, vectors)
    if gathered is not None:
        return gathered
    A_values, b, c, offset, P_values = native.data_batch(vectors.T)
    A = _kept(native, "A", count, m * n)
    A[:, native.A_positions] = A_values.T
    P: NDArray[np.float64] | None = None
    if native.P_positions is not None:
        dense_P = _kept(native, "P", count, n * n)
        dense_P[:, native.P_positions] = P_values.T
        P = dense_P.reshape(count, n, n)
    dims: Dims = native.dims
    return BatchData(A.reshape(count, m, n), b.T.copy(), c.T.copy(), np.asarray(offset),
                     P, dims)


def _gathered(native: NativeProblem, vectors: NDArray[np.float64]) -> BatchData | None:
    """:func:`batch_data` by the compiled gather from the vectors (``Gather.many``: each
    instance's entries written where :meth:`NativeProblem.data` writes one instance's),
    or ``None`` where there is no such gather (no kernel, no plan, no dense A or P)."""
    compiled = kernel.compiled
    plan = native.gather_plan() if compiled is not None else None
    if plan is None or "dense" not in plan.roles or ("P" in plan.roles
                                                     and "dense_P" not in plan.roles):
        return None
    count = vectors.shape[0]
    # the dense A and P kept (only their structure's entries are written), the rest fresh
    kept = {"dense", "dense_P", "A", "P"}
    targets = tuple(_kept(native, f"gather:{role}", count, target.size) if role in kept
                    else np.zeros((count, target.size))
                    for role, target in zip(plan.roles, plan.targets, strict=True))
    try:
        plan.from_vector.many((np.ascontiguousarray(vectors, dtype=float),), targets)
    except (TypeError, ValueError, BufferError):
        return None
    got = dict(zip(plan.roles, targets, strict=True))
    m, n = native.m, native.n
    P = got["dense_P"].reshape(count, n, n) if "dense_P" in got else None
    return BatchData(got["dense"].reshape(count, m, n), got["b"], got["c"],
                     got["offset"][:, 0], P, native.dims)


def working_set(data: ConicData, x: NDArray[np.float64], y: NDArray[np.float64],
                active_tol: float = 1e-9) -> NDArray[np.int64] | None:
    """The rows an optimal (x, y) keeps as equalities: a basis of the KKT system, or ``None``.

    The zero rows, then the inequalities with a positive multiplier, then (for an
    LP whose vertex is degenerate in the dual) other tight inequalities, chosen by
    a pivoted QR so that the rows are linearly independent; an LP needs n of them.
    """
    from scipy.linalg import qr

    dims = data.dims
    z = dims.zero
    A = data.dense if data.dense is not None else data.A.toarray()
    s = data.b - A @ x
    scale = 1.0 + float(np.abs(data.b).max(initial=0.0))
    y_scale = max(float(np.abs(y).max(initial=0.0)), 1e-300)
    carrying = z + np.flatnonzero(y[z:] > 1e-12 * y_scale)
    if data.P is None and z + len(carrying) == data.n:
        # the usual case: the multipliers name a square basis (its solve checks it)
        return np.concatenate([np.arange(z), carrying]).astype(np.int64)
    tight = z + np.flatnonzero((s[z:] <= active_tol * scale) & (y[z:] <= 1e-12 * y_scale))
    order = np.concatenate([np.arange(z), carrying, tight]).astype(np.int64)
    if order.size == 0:
        return order
    _, R, pivots = qr(A[order].T, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    rank = int(np.sum(diag > 1e-10 * max(float(diag.max(initial=0.0)), 1e-300)))
    chosen = np.sort(order[pivots[:rank]])
    # every zero row and every multiplier-carrying row must be in the basis
    if rank < z + len(carrying) or not (pivots[:rank] < z + len(carrying)).sum() == z + len(
            carrying):
        return None  # the zero rows and the multiplier-carrying rows must all be in it
    if data.P is None and rank != data.n:
        return None  # an LP's vertex needs n independent rows
    return chosen


def refine_on_working_set(data: ConicData, x: NDArray[np.float64], y: NDArray[np.float64]
                          ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """One instance's exact primal-dual pair on the working set of an inexact answer.

    Where a back-end stopped near the optimum without reaching it to the
    certificate's tolerance (DAQP's proximal iterations on a QP whose P is
    singular: the tie-break's), the working set of its (x, y)
    (:func:`working_set`) held as equalities gives the exact pair by one KKT
    solve.  For small problems with a dense A only; ``None`` when there is no
    working set, the system is singular or the pair is not finite.  The result
    is certified like any answer.
    """
    A = data.dense
    if A is None or not data.dims.linear:
        return None
    rows = working_set(data, x, y, active_tol=1e-7)
    if rows is None:
        return None
    n, k = data.n, len(rows)
    A_W = A[rows]
    K = np.zeros((n + k, n + k))
    if data.dense_P is not None:
        K[:n, :n] = data.dense_P
    elif data.P is not None:
        K[:n, :n] = data.P.toarray()
    K[:n, n:] = A_W.T
    K[n:, :n] = A_W
    try:
        sol = np.linalg.solve(K, np.concatenate([-data.c, data.b[rows]]))
    except np.linalg.LinAlgError:
        return None
    if not np.isfinite(sol).all():
        return None
    y_new = np.zeros(data.m)
    y_new[rows] = sol[n:]
    return sol[:n], y_new


@dataclass
class BatchCertificate:
    """:func:`certify_batch`'s checks of N instances, (N,) arrays in the problem's units.

    Attributes
    ----------
    certified
        Every check within the tolerance (and x, y finite).
    dual
        The relative dual violation (stationarity and dual cone), as
        :attr:`forcedist.solvers.native.certify.Certificate.dual`.
    primal_objective, dual_objective
        Both objectives of each pair, the data's offsets included.
    """

    certified: NDArray[np.bool_]
    dual: NDArray[np.float64]
    primal_objective: NDArray[np.float64]
    dual_objective: NDArray[np.float64]

    def take(self, i: int, cert: Certificate) -> None:
        """Instance i certified one by one (a rescued answer): its checks in place."""
        assert cert.dual is not None and cert.primal_objective is not None
        assert cert.dual_objective is not None
        self.certified[i] = cert.certified
        self.dual[i] = cert.dual
        self.primal_objective[i] = cert.primal_objective
        self.dual_objective[i] = cert.dual_objective


def _soc_violations(blocks: list[NDArray[np.intp]], v: NDArray[np.float64]
                    ) -> NDArray[np.float64]:
    """(N,) the largest ||u|| - t over the second-order blocks of each row of v (N, m),
    0 when every block is inside; ``blocks`` the (k, q) row indices of each cone size."""
    worst = np.zeros(v.shape[0])
    for rows in blocks:
        part = v[:, rows]  # (N, k, q)
        excess = np.sqrt(np.einsum("bkq,bkq->bk", part[:, :, 1:], part[:, :, 1:]))
        excess -= part[:, :, 0]
        np.maximum(worst, excess.max(axis=1), out=worst)
    return worst


def certificate_from(out: NDArray[np.float64], offset: NDArray[np.float64], tol: float
                     ) -> BatchCertificate:
    """The :class:`BatchCertificate` of the kernel's rows ``out`` (N, 6): [1 when computed,
    primal, dual, gap, pobj, dobj] (``certify_many``'s and ``lp_gathered``'s), the
    offsets added to both objectives; certified when computed and all three within tol."""
    primal, dual, gap = out[:, 1], out[:, 2], out[:, 3]
    with np.errstate(invalid="ignore"):
        certified = (out[:, 0] == 1.0) & (primal <= tol) & (dual <= tol) & (gap <= tol)
    return BatchCertificate(certified, dual, out[:, 4] + offset, out[:, 5] + offset)


def certify_batch(batch: BatchData, x: NDArray[Any], y: NDArray[Any],
                  tol: float) -> BatchCertificate:
    """Forcedist's certificate (:func:`forcedist.solvers.native.certify.certify_optimal`)
    of every instance: the compiled certificate on each (one kernel call,
    ``_kernel.certify_many``: an instance with an entry of x or y not finite or past
    1e100 is not certified), or the same checks vectorised in numpy."""
    z = batch.dims.zero
    assert batch.A is not None, "certify_batch needs the dense batch"
    compiled = kernel.compiled
    if compiled is not None:
        out = np.empty((len(batch), 6))
        try:
            compiled.certify_many(batch.A, batch.b, batch.c, batch.P, x, y, z,
                                  batch.dims.nonneg, tuple(batch.dims.soc), out)
        except (TypeError, ValueError, BufferError):
            pass
        else:
            return certificate_from(out, batch.offset, tol)
    finite = np.isfinite(x).all(axis=1) & np.isfinite(y).all(axis=1)
    x0, y0 = np.where(finite[:, None], x, 0.0), np.where(finite[:, None], y, 0.0)
    s = batch.b - np.einsum("bmn,bn->bm", batch.A, x0)
    b_norm = 1.0 + np.abs(batch.b).max(axis=1, initial=0.0)
    c_norm = 1.0 + np.abs(batch.c).max(axis=1, initial=0.0)
    y_norm = 1.0 + np.abs(y0).max(axis=1, initial=0.0)
    k = z + batch.dims.nonneg
    primal = np.maximum(np.abs(s[:, :z]).max(axis=1, initial=0.0),
                        (-s[:, z:k]).max(axis=1, initial=0.0))
    y_cone = (-y0[:, z:k]).max(axis=1, initial=0.0)
    if batch.dims.soc:  # each second-order block (t, u): how far ||u|| exceeds t
        cones = cones_of(batch.dims)
        primal = np.maximum(primal, _soc_violations(cones.soc, s))
        y_cone = np.maximum(y_cone, _soc_violations(cones.soc, y0))
    primal /= b_norm
    residual = batch.c + np.einsum("bmn,bm->bn", batch.A, y0)
    quad = np.zeros(len(batch))
    if batch.P is not None:
        Px = np.einsum("bij,bj->bi", batch.P, x0)
        residual += Px
        quad = np.einsum("bi,bi->b", x0, Px)
    dual = np.maximum(np.abs(residual).max(axis=1, initial=0.0) / c_norm, y_cone / y_norm)
    primal_objective = 0.5 * quad + np.einsum("bi,bi->b", batch.c, x0)
    dual_objective = -0.5 * quad - np.einsum("bi,bi->b", batch.b, y0)
    gap = np.abs(primal_objective - dual_objective) / (1.0 + np.abs(primal_objective))
    certified = np.asarray(finite & (primal <= tol) & (dual <= tol) & (gap <= tol), dtype=bool)
    return BatchCertificate(certified, dual, primal_objective + batch.offset,
                            dual_objective + batch.offset)
