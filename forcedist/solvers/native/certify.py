"""Certificates of an answer to the conic problem, checked by forcedist itself.

For the conic data of :mod:`forcedist.solvers.native.compiler`,

    minimise 1/2 x'Px + c'x   s.t.  A x + s = b,  s in K,

a pair (x, y) is *certified optimal* when, in the problem's own
(nondimensional) units,

- primal feasibility: s = b - A x lies in K (zero rows zero, non-negative rows
  non-negative, each second-order block inside its cone), each violation at
  most ``tol * (1 + ||b||_inf)``;
- dual feasibility: the stationarity residual P x + c + A'y is at most
  ``tol * (1 + ||c||_inf)`` and y lies in the dual cone K* (free on the zero
  rows, non-negative, second-order), violations at most ``tol * (1 + ||y||_inf)``;
- the duality gap |x'Px + c'x + b'y| (primal minus dual objective) is at most
  ``tol * (1 + |primal objective|)``.

An infeasibility certificate is a ray y in K* with A'y = 0 and b'y < 0
(scaled to b'y = -1, then A'y and the cone violation within ``tol``); an
unboundedness certificate is an x with P x = 0, A x in -K and c'x < 0
(scaled to c'x = -1).  Nothing here trusts a back-end's status word.

Where a back-end's dual fails, :func:`polish_dual` recomputes y from the
primal answer alone: the constraints active at x, and the least-squares
multipliers that make the stationarity residual vanish on them (LP and QP).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

import forcedist.kernel as kernel
from forcedist.records import quick_init
from forcedist.solvers.native.compiler import ConicData, Dims

#: Default tolerance of every certificate check (relative, nondimensional units).
CERTIFICATE_TOL = 1e-7
#: Rows whose slack is below this (relative to 1 + ||b||) count as active when polishing.
ACTIVE_TOL = 1e-7


@quick_init
@dataclass(frozen=True)
class Certificate:
    """What forcedist checked of an answer, and whether it stands.

    Attributes
    ----------
    kind
        ``"optimal"``, ``"infeasible"`` or ``"unbounded"``: what is certified.
    certified
        True when every check holds within ``tol``.
    primal, dual, gap
        Largest relative primal violation, dual violation and the relative
        duality gap (``None`` where a kind has no such check).
    primal_objective, dual_objective
        The objectives of the pair (optimal kind), in the problem's units.
    tol
        The tolerance the checks used.
    by
        Where the dual came from: ``"duals"`` (the back-end's own), ``"polish"``
        (recomputed from the active set), ``"working set"`` (x and y both
        recomputed on the answer's working set:
        :func:`forcedist.solvers.native.batch.refine_on_working_set`), ``"ray"`` (an
        infeasibility or unboundedness direction).
    """

    kind: str
    certified: bool
    primal: float | None
    dual: float | None
    gap: float | None
    primal_objective: float | None = None
    dual_objective: float | None = None
    tol: float = CERTIFICATE_TOL
    by: str = "duals"

    def to_dict(self) -> dict[str, Any]:
        """The certificate as kept in ``extras["kkt"]``."""
        return {"kind": self.kind, "certified": self.certified, "primal": self.primal,
                "dual": self.dual, "gap": self.gap, "tol": self.tol, "by": self.by}


class Cones:
    """Index arrays of a cone's blocks, precomputed for vectorised membership checks."""

    def __init__(self, dims: Dims) -> None:
        self.dims = dims
        self.zero = slice(0, dims.zero)
        self.nonneg = slice(dims.zero, dims.zero + dims.nonneg)
        start = dims.zero + dims.nonneg
        groups: dict[int, list[int]] = {}
        for q in dims.soc:
            groups.setdefault(q, []).append(start)
            start += q
        #: Per SOC dimension q: (k, q) row indices of the k cones of that size.
        self.soc = [np.asarray(starts)[:, None] + np.arange(q) for q, starts in groups.items()]
        #: The same as (head (k,), tail (k, q - 1)) index arrays, and the tail's two
        #: columns for the three-dimensional cones of friction (a hypot)
        self._blocks = [(rows[:, 0].copy(), rows[:, 1:].copy(),
                         (rows[:, 1].copy(), rows[:, 2].copy()) if rows.shape[1] == 3 else None)
                        for rows in self.soc]

    def soc_violation(self, v: NDArray[np.float64]) -> float:
        """Largest ||u|| - t over the second-order blocks (t, u) of ``v`` (0 when inside)."""
        worst = 0.0
        for head, tail, pair in self._blocks:
            if pair is not None:
                norm = np.hypot(v[pair[0]], v[pair[1]])
            else:
                block = v[tail]
                norm = np.sqrt(np.einsum("ij,ij->i", block, block))
            excess = float(np.maximum.reduce(norm - v[head]))
            if excess > worst:
                worst = excess
        return worst

    def primal_violation(self, s: NDArray[np.float64]) -> float:
        """How far s lies outside K (absolute)."""
        zero = float(np.abs(s[self.zero]).max(initial=0.0))
        nonneg = -float(s[self.nonneg].min(initial=0.0))
        worst = zero if zero > nonneg else nonneg
        return max(worst, self.soc_violation(s)) if self.soc else worst

    def dual_violation(self, y: NDArray[np.float64]) -> float:
        """How far y lies outside K* (absolute; the zero rows are free)."""
        nonneg = -float(y[self.nonneg].min(initial=0.0))
        return max(nonneg, self.soc_violation(y)) if self.soc else nonneg


_CONES: dict[Dims, Cones] = {}


def cones_of(dims: Dims) -> Cones:
    """The (cached) :class:`Cones` of ``dims``."""
    cones = _CONES.get(dims)
    if cones is None:
        cones = _CONES[dims] = Cones(dims)
    return cones


#: Entries of a primal-dual pair past this (in units where the load is 1) mean a back-end
#: diverged: the pair is refused before any product could overflow.
HUGE = 1e100


def _inf_norm(v: NDArray[np.float64]) -> float:
    """max |v_i| (NaN when v holds one; 0 for an empty v)."""
    return float(np.abs(v).max(initial=0.0))


#: One zero: stands in for an empty block in :func:`_block_maxima` (max with initial 0).
_ZERO = np.zeros(1)


_STARTS: dict[tuple[int, ...], NDArray[np.intp]] = {}


def _block_maxima(blocks: list[NDArray[np.float64]]) -> list[float]:
    """max |v_i| of each block (0 for an empty one), in one pass over them all."""
    parts = [v if v.size else _ZERO for v in blocks]
    sizes = tuple(v.size for v in parts)
    starts = _STARTS.get(sizes)
    if starts is None:
        starts = _STARTS[sizes] = np.cumsum((0, *sizes[:-1]))
    out: list[float] = np.maximum.reduceat(np.abs(np.concatenate(parts)), starts).tolist()
    return out


def within(tol: float, primal: float, dual: float, gap: float) -> bool:
    """Whether a pair's relative residuals certify it optimal: primal and dual
    feasibility and the gap within ``tol``, the gap finite (a NaN fails)."""
    return primal <= tol and dual <= tol and gap <= tol and math.isfinite(gap)


def certify_optimal(data: ConicData, x: NDArray[np.float64], y: NDArray[np.float64],
                    tol: float = CERTIFICATE_TOL, by: str = "duals") -> Certificate:
    """Check a primal-dual pair (x, y) for optimality (see the module docstring).

    A pair with a non-finite or absurdly large entry (beyond :data:`HUGE`, a
    diverged back-end's) is not certified, without computing in overflow.  The
    norms are taken in one pass (this runs on every native answer).
    """
    compiled = kernel.compiled
    if compiled is not None and data.dense is not None and (data.P is None
                                                            or data.dense_P is not None):
        try:  # the same checks in compiled code (forcedist.kernel)
            found = compiled.certify(data.dense, data.b, data.c, data.dense_P, x, y,
                                     data.dims.zero, data.dims.nonneg, data.dims.soc)
        except (TypeError, ValueError, BufferError):  # an array the kernel cannot read
            pass
        else:
            if found is None:
                return Certificate("optimal", False, None, None, None, tol=tol, by=by)
            primal, dual, gap, pobj, dobj = found
            ok = within(tol, primal, dual, gap)
            return Certificate("optimal", ok, primal, dual, gap, pobj + data.offset,
                               dobj + data.offset, tol, by)
    x_norm, y_norm = _block_maxima([x, y])
    if not (x_norm < HUGE and y_norm < HUGE):
        return Certificate("optimal", False, None, None, None, tol=tol, by=by)
    dims = data.dims
    z, k = dims.zero, dims.zero + dims.nonneg
    b, c = data.b, data.c
    s = b - data.matvec(x)
    residual = data.rmatvec(y)
    residual += c
    Px = data.pmatvec(x)
    if Px is not None:
        residual += Px
    # |b|, |c|, |s| on the zero rows, |stationarity|, and how far s and y dip below 0
    # on the orthant
    b_norm, c_norm, zero, r_norm, nonneg, y_cone = _block_maxima(
        [b, c, s[:z], residual, np.minimum(s[z:k], 0.0), np.minimum(y[z:k], 0.0)])
    worst = zero if zero > nonneg else nonneg
    if dims.soc:
        cones = cones_of(dims)
        worst = max(worst, cones.soc_violation(s))
        y_cone = max(y_cone, cones.soc_violation(y))
    primal = worst / (1.0 + b_norm)
    dual = max(r_norm / (1.0 + c_norm), y_cone / (1.0 + y_norm))
    quad = float(x @ Px) if Px is not None else 0.0
    linear = float(c @ x)
    primal_objective = 0.5 * quad + linear
    dual_objective = -0.5 * quad - float(b @ y)
    gap = abs(primal_objective - dual_objective) / (1.0 + abs(primal_objective))
    ok = within(tol, primal, dual, gap)
    return Certificate("optimal", ok, primal, dual, gap, primal_objective + data.offset,
                       dual_objective + data.offset, tol, by)


def certify_infeasible(data: ConicData, y: NDArray[np.float64],
                       tol: float = CERTIFICATE_TOL) -> Certificate:
    """Check a Farkas ray y: y in K*, A'y = 0, b'y < 0 (scaled to b'y = -1)."""
    if not _inf_norm(y) < HUGE:
        return Certificate("infeasible", False, None, None, None, tol=tol, by="ray")
    by = float(data.b @ y)
    if not np.isfinite(by) or by >= 0:
        return Certificate("infeasible", False, None, None, None, tol=tol, by="ray")
    ray = y / -by
    cones = cones_of(data.dims)
    residual = _inf_norm(data.rmatvec(ray)) / (1.0 + _inf_norm(data.c))
    cone = cones.dual_violation(ray) / (1.0 + _inf_norm(ray))
    dual = max(residual, cone)
    return Certificate("infeasible", bool(dual <= tol), None, dual, None, tol=tol, by="ray")


def certify_unbounded(data: ConicData, x: NDArray[np.float64],
                      tol: float = CERTIFICATE_TOL) -> Certificate:
    """Check an improving ray x: P x = 0, -A x in K, c'x < 0 (scaled to c'x = -1)."""
    if not _inf_norm(x) < HUGE:
        return Certificate("unbounded", False, None, None, None, tol=tol, by="ray")
    cx = float(data.c @ x)
    if not np.isfinite(cx) or cx >= 0:
        return Certificate("unbounded", False, None, None, None, tol=tol, by="ray")
    ray = x / -cx
    cones = cones_of(data.dims)
    primal = cones.primal_violation(-data.matvec(ray)) / (1.0 + _inf_norm(ray))
    if data.P is not None:
        primal = max(primal, _inf_norm(data.P @ ray) / (1.0 + _inf_norm(ray)))
    return Certificate("unbounded", bool(primal <= tol), primal, None, None, tol=tol, by="ray")


def polish_dual(data: ConicData, x: NDArray[np.float64], hint: NDArray[np.float64] | None = None,
                active_tol: float = ACTIVE_TOL) -> NDArray[np.float64] | None:
    """Multipliers of the constraints active at x, recomputed (LP and QP only).

    The active set: the zero rows, and the non-negative rows whose slack is
    within ``active_tol * (1 + ||b||)``.  The multipliers solve
    min ||A_act' y_act + P x + c|| with y >= 0 on the inequalities; the other
    rows get zero.  Tried in order: least squares on the rows where the
    back-end's own dual ``hint`` is nonzero (its working set: exact where the
    hint was only slightly off), least squares on the whole active set, then
    non-negative least squares on it (degenerate vertices).  Returns ``None``
    for a problem with second-order cones.  The result is certified like any
    dual: a residual left over fails the check.
    """
    dims = data.dims
    if not dims.linear:
        return None
    s = data.b - data.matvec(x)
    cutoff = active_tol * (1.0 + _inf_norm(data.b))
    z = dims.zero
    active = np.concatenate([np.arange(z), z + np.flatnonzero(s[z:] <= cutoff)])
    rhs = -(data.c + (data.P @ x if data.P is not None else 0.0))
    candidates = []
    if hint is not None:
        big = 1e-9 * max(_inf_norm(hint), 1e-300)
        inner = active[z:] if active.size > z else active[:0]
        candidates.append(np.concatenate([np.arange(z), inner[np.abs(hint[inner]) > big]]))
    candidates.append(active)
    for rows in candidates:
        y = _least_squares(data, rows, rhs)
        if y[z:].min(initial=0.0) >= -cutoff:
            return np.maximum(y, np.concatenate([np.full(z, -np.inf), np.zeros(data.m - z)]))
    return _nonnegative_least_squares(data, active, rhs, z)


def _least_squares(data: ConicData, rows: NDArray[np.int64],
                   rhs: NDArray[np.float64]) -> NDArray[np.float64]:
    y = np.zeros(data.m)
    if rows.size:
        M = _rows_of(data, rows).T  # (n, active)
        y[rows] = np.linalg.lstsq(M, rhs, rcond=None)[0]
    return y


def _rows_of(data: ConicData, rows: NDArray[np.int64]) -> NDArray[np.float64]:
    """Rows of A as a dense array (from the kept dense A where there is one)."""
    if data.dense is not None:
        return data.dense[rows]
    return np.asarray(data.A[rows].toarray())


def _nonnegative_least_squares(data: ConicData, rows: NDArray[np.int64],
                               rhs: NDArray[np.float64], zero: int) -> NDArray[np.float64]:
    """min ||M y - rhs|| with y >= 0 on the inequality rows (free rows split as u - v)."""
    from scipy.optimize import nnls

    y = np.zeros(data.m)
    if not rows.size:
        return y
    M = _rows_of(data, rows).T
    free = rows < zero
    system = np.hstack([M, -M[:, free]])
    sol, _ = nnls(system, rhs, maxiter=50 * system.shape[1])
    y[rows] = sol[: rows.size]
    y[rows[free]] -= sol[rows.size:]
    return y
