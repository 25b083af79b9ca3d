"""``native:simplex``: forcedist's own dense LP solver (``forcedist/_lp.c``), LPs only.

A primal active-set (simplex) method on the inequality form min c'x s.t.
A_E x = b_E, A_I x <= b_I, written for the small dense LPs of force
distribution: one C call per instance (or per batch), no Python between the
pivots.  Its answers are vertices, so its
multipliers are exact (c + A'y = 0 with y >= 0 on the inequality rows: the
conic convention itself); an ``infeasible`` comes with a Farkas ray (the
multipliers of its elastic phase I) and an ``unbounded`` with an improving
ray, and forcedist certifies either as it does any back-end's.  The one
exception: equality rows that are dependent and inconsistent give no ray (the
solver layer has a reliable route confirm that ``infeasible``).

The route needs the compiled kernel (``forcedist._kernel``, built when
forcedist is installed with a C compiler); without it the route is not
installed and the defaults fall back to the third-party back-ends.

Each solve starts from the working set of the session's last optimum when that
set is regular for the new data: from its vertex when that is feasible (then phase
II alone, often no pivot: consecutive instants of a walk sampled every 2 ms took
19-24 us a stance warm against 90-102 cold, 5 feet), else after a dual phase that
pivots the rows its vertex violates into the working set until the vertex is
feasible (perturbed six-foot stances of ``forcedist bench``: 9.4 pivots a stance
for LP (c) against 29.4 cold, 6.0 against 18.6 for the verdict's LP; measured
2026-12-22).  A dual phase that fails (no row can leave: perhaps infeasible) or
runs past 2 (n + 1) + 20 pivots gives way to the cold start; after two misses in a
row only every 16th solve tries (a failed try costs one factorisation).  Where an
LP's optimum is not unique (no tie-break), the vertex reached may depend on the
solve before it; its objective does not.  The data of the session's last optimum again gets that
optimum's answer, bitwise (a warm start would reach the same vertex through other
arithmetic).

Option: ``max_iterations`` (pivots; 0 or absent: 20 (m + n + 1) + 100).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

import forcedist.kernel as kernel
from forcedist.solvers.native.compiler import ConicData
from forcedist.solvers.native.session import Answer, LinearForm, Session

#: The kernel's status codes (``_lp.h``) -> the normalised status and the raw word.
STATUS = {0: ("optimal", "optimal"), 1: ("infeasible", "infeasible"),
          2: ("unbounded", "unbounded"), 3: ("error", "iteration limit"),
          4: ("error", "numerical trouble")}


@dataclass
class GatheredLP:
    """:meth:`SimplexSession.solve_gathered`'s N instances: which the simplex solved to an
    optimum (``claimed``), x (N, n), y (N, m), the kernel's certificate rows (N, 6) (see
    :func:`forcedist.solvers.native.batch.certificate_from`), and each instance's b, c
    and objective offset."""

    claimed: NDArray[np.bool_]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    certificate: NDArray[np.float64]
    b: NDArray[np.float64]
    c: NDArray[np.float64]
    offset: NDArray[np.float64]


class SimplexSession(Session):
    """forcedist's own simplex on the dense form of a linear structure."""

    classes: ClassVar[frozenset[str]] = frozenset({"LP"})
    module = "forcedist._kernel"

    def __init__(self, data: ConicData, options: dict[str, Any]) -> None:
        import forcedist._kernel as _kernel

        super().__init__(data, options)
        if data.P is not None:
            raise ValueError("forcedist's simplex solves LPs only (no quadratic objective)")
        self.lp_solve = _kernel.lp_solve
        self.form = form = LinearForm(data)
        self.m, self.n = form.zero + form.nonneg, form.n
        self.A = np.zeros((self.m, self.n))
        self.x = np.zeros(self.n)
        self.y = np.zeros(self.m)
        self.status = np.zeros(1, dtype=np.int64)
        self.iterations = np.zeros(1, dtype=np.int64)
        #: The last optimum's working set and the warm starts missed in a row (the
        #: kernel's ``basis``): each solve starts from the one before.
        self.basis = np.full(self.n + 2, -1, dtype=np.int64)
        self.basis[-1] = 0
        #: The last optimum's data (A, b, c) and answer (x, y), behind a flag (the kernel's
        #: ``memo``): the same data again gets that answer, bitwise.
        self.memo = np.zeros(1 + self.m * self.n + 2 * (self.m + self.n))
        self.configure(options)

    def configure(self, options: dict[str, Any]) -> None:
        super().configure(options)
        self._lane: tuple[Any, Any] | None = None
        unknown = set(options) - {"max_iterations"}
        if unknown:
            raise ValueError(f"native:simplex takes the option max_iterations, not "
                             f"{', '.join(sorted(unknown))}")
        self.max_iterations = int(options.get("max_iterations", 0))

    def solve_batch(self, A: NDArray[np.float64], b: NDArray[np.float64],
                    c: NDArray[np.float64], P: NDArray[np.float64] | None = None
                    ) -> tuple[NDArray[np.bool_], NDArray[np.float64],
                               NDArray[np.float64]] | None:
        """Every instance in one kernel call (the GIL released for all of them); ``None``
        for a quadratic objective."""
        if P is not None:
            return None
        count = A.shape[0]
        x, y = np.zeros((count, self.n)), np.zeros((count, self.m))
        status = np.zeros(count, dtype=np.int64)
        iterations = np.zeros(count, dtype=np.int64)
        self.lp_solve(A, b, c, self.m, self.n, self.form.zero, x, y, status, iterations,
                      self.max_iterations, self.basis, self.memo)
        return status == 0, x, y

    def solve_gathered(self, native: Any, sources: tuple[NDArray[np.float64], ...]
                       ) -> GatheredLP | None:
        """Every instance of the gather's sources (N rows each: the parameters' values then
        the constant, :meth:`NativeProblem.batch_sources`) in one kernel
        call (``_kernel.lp_gathered``): each instance's data made by the compiled gather in
        the problem's own arrays, solved there from the last optimum's working set (the
        session's warm start and memo, as :meth:`solve_batch`) and certified, with no dense
        batch formed; the instances split over :func:`forcedist.kernel.threads` threads.
        ``None`` without the kernel or a gather plan of a linear problem with a dense A
        (the caller then forms the batch)."""
        compiled = kernel.compiled
        plan = native.gather_plan() if compiled is not None else None
        if (plan is None or "dense" not in plan.roles or "P" in plan.roles
                or (native.m, native.n) != (self.m, self.n)):
            return None
        assert compiled is not None
        count = len(sources[-1])
        m, n = self.m, self.n
        at = np.array([plan.roles.index(r) for r in ("dense", "b", "c", "offset")],
                      dtype=np.int64)
        x, y = np.zeros((count, n)), np.zeros((count, m))
        status = np.zeros(count, dtype=np.int64)
        iterations = np.zeros(count, dtype=np.int64)
        cert, b, c, offset = (np.empty((count, 6)), np.empty((count, m)),
                              np.empty((count, n)), np.empty(count))
        try:
            compiled.lp_gathered(plan.from_values, plan.targets, at, sources, m, n,
                                 self.form.zero, x, y, status, iterations,
                                 self.max_iterations, self.basis, self.memo, cert, b, c,
                                 offset, kernel.threads())
        except (TypeError, ValueError, BufferError):
            return None
        return GatheredLP(status == 0, x, y, cert, b, c, offset)

    def lane(self, native: Any) -> Any:
        """forcedist's simplex with the gather before it and the certificate after it, in
        one kernel call on this session's arrays (``_kernel.LPLane``; the same warm start
        and memo as :meth:`solve`); ``None`` where the compiled problem has no gather plan or
        no dense A, or with the kernel's checks off (``FORCEDIST_KERNEL=0``)."""
        kept = self._lane
        if kept is not None and kept[0] is native:
            return kept[1]
        if kernel.compiled is None:  # FORCEDIST_KERNEL=0: the compiled checks are off
            self._lane = (native, None)
            return None
        plan = native.gather_plan()
        dense = native.data_view.dense
        lane = None
        if plan is not None and dense is not None and any(t is dense for t in plan.targets):
            import forcedist._kernel as _kernel

            view = native.data_view
            lane = _kernel.LPLane(plan.from_values, plan.targets, dense, view.b, view.c,
                                  self.m, self.n, self.form.zero, self.x, self.y, self.basis,
                                  self.memo, self.max_iterations)
        self._lane = (native, lane)
        return lane

    def solve(self, data: ConicData) -> Answer:
        form = self.form
        A = form.dense_of(data, self.A)
        start = self.timed()
        self.lp_solve(A, data.b, data.c, self.m, self.n, form.zero, self.x, self.y,
                      self.status, self.iterations, self.max_iterations, self.basis, self.memo)
        elapsed = self.timed() - start
        code = int(self.status[0])
        status, raw = STATUS.get(code, ("error", f"status {code}"))
        iterations = int(self.iterations[0])
        if status == "optimal":
            return Answer(status, raw, self.x.copy(), self.y.copy(), iterations=iterations,
                          time_s=elapsed)
        if status == "infeasible":
            ray = self.y.copy() if self.y.any() else None
            return Answer(status, raw, ray=ray, iterations=iterations, time_s=elapsed)
        if status == "unbounded":
            return Answer(status, raw, ray=self.x.copy(), iterations=iterations,
                          time_s=elapsed)
        return Answer(status, raw, iterations=iterations, time_s=elapsed,
                      message=f"forcedist's simplex stopped after {iterations} pivots"
                      if code == 3 else "forcedist's simplex met a singular working set "
                                        "or non-finite data")
