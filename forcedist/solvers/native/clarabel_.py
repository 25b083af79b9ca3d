"""``native:clarabel``: Clarabel's interior-point solver, its data updated in place.

Clarabel takes the conic form of :mod:`forcedist.solvers.native.compiler`
as it is (A x + s = b, s in K; P upper triangular), so its dual z is the conic
dual and, with ``PrimalInfeasible``, the Farkas ray; with ``DualInfeasible``
x is the unboundedness ray.  The solver is built once per problem and each
solve updates P, q, A and b in place (``update``, which needs Clarabel's
presolve off: with presolve the structure could change).  An interior-point
method has no warm start.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from forcedist.solvers.native.compiler import ConicData
from forcedist.solvers.native.session import Answer, Session, triu_map

STATUS = {"Solved": "optimal", "AlmostSolved": "inaccurate",
          "PrimalInfeasible": "infeasible", "AlmostPrimalInfeasible": "infeasible",
          "DualInfeasible": "unbounded", "AlmostDualInfeasible": "unbounded",
          "MaxIterations": "inaccurate", "MaxTime": "inaccurate",
          "InsufficientProgress": "inaccurate", "NumericalError": "error",
          "CallbackTerminated": "error", "Unsolved": "error"}


class ClarabelSession(Session):
    """Clarabel on any conic structure (zero, non-negative and second-order cones)."""

    classes: ClassVar[frozenset[str]] = frozenset({"LP", "QP", "SOCP"})
    module = "clarabel"

    def __init__(self, data: ConicData, options: dict[str, Any]) -> None:
        import clarabel

        super().__init__(data, options)
        self.clarabel = clarabel
        dims = data.dims
        cones: list[Any] = []
        if dims.zero:
            cones.append(clarabel.ZeroConeT(dims.zero))
        if dims.nonneg:
            cones.append(clarabel.NonnegativeConeT(dims.nonneg))
        cones += [clarabel.SecondOrderConeT(q) for q in dims.soc]
        self.cones = cones
        import scipy.sparse as sp

        if data.P is not None:
            self.P, self.p_index = triu_map(data.P)
        else:
            self.P, self.p_index = sp.csc_array((data.n, data.n)), None  # type: ignore[assignment]
        self.solver: Any = None

    def _settings(self) -> Any:
        settings = self.clarabel.DefaultSettings()
        settings.verbose = False
        settings.presolve_enable = False  # in-place updates need a fixed structure
        for key, value in self.options.items():
            setattr(settings, key, value)
        return settings

    def configure(self, options: dict[str, Any]) -> None:
        super().configure(options)
        self.solver = None  # rebuilt with the new settings at the next solve

    def solve(self, data: ConicData) -> Answer:
        start = self.timed()
        if self.p_index is not None and data.P is not None:
            self.P.data[:] = data.P.data[self.p_index]
        if self.solver is None:
            self.solver = self.clarabel.DefaultSolver(self.P, data.c, data.A, data.b,
                                                      self.cones, self._settings())
        else:
            if self.p_index is not None:
                self.solver.update(P=self.P.data, q=data.c, A=data.A.data, b=data.b)
            else:
                self.solver.update(q=data.c, A=data.A.data, b=data.b)
        solution = self.solver.solve()
        elapsed = self.timed() - start
        raw = str(solution.status)
        status = STATUS.get(raw, "error")
        iterations = int(solution.iterations)
        x = np.array(solution.x, dtype=float)
        z = np.array(solution.z, dtype=float)
        if status in ("optimal", "inaccurate"):
            return Answer(status, raw, x, z, iterations=iterations, time_s=elapsed)
        if status == "infeasible":
            return Answer(status, raw, ray=z, iterations=iterations, time_s=elapsed)
        if status == "unbounded":
            return Answer(status, raw, ray=x, iterations=iterations, time_s=elapsed)
        return Answer(status, raw, iterations=iterations, time_s=elapsed,
                      message=f"Clarabel stopped with {raw}")
