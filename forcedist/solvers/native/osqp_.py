"""``native:osqp``: OSQP's ADMM, set up once, updated in place and warm-started.

OSQP solves min 1/2 x'Px + q'x s.t. l <= A x <= u with sparse data: the
conic A as it is, l = b on the zero rows and -inf on the others, u = b.
Stationarity is P x + q + A'y = 0 with y > 0 on active upper bounds: y is the
conic dual.  ``update`` changes q, l, u and the values of A and P (same
structure; P upper triangular) and OSQP warm-starts from its previous
iterate.  A first-order method: its answers are certified only when
polishing succeeded or it converged tightly; otherwise they stay
``inaccurate``.  With ``primal infeasible`` OSQP gives a ray (``prim_inf_cert``).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import scipy.sparse as sp

from forcedist.solvers.native.compiler import ConicData
from forcedist.solvers.native.session import Answer, Session, triu_map

STATUS = {"solved": "optimal", "solved inaccurate": "inaccurate",
          "maximum iterations reached": "inaccurate", "run time limit reached": "inaccurate",
          "primal infeasible": "infeasible", "primal infeasible inaccurate": "infeasible",
          "dual infeasible": "unbounded", "dual infeasible inaccurate": "unbounded",
          "interrupted": "error", "problem non convex": "error", "unsolved": "error"}


class OsqpSession(Session):
    """OSQP on a linear conic structure."""

    classes: ClassVar[frozenset[str]] = frozenset({"LP", "QP"})
    module = "osqp"

    def __init__(self, data: ConicData, options: dict[str, Any]) -> None:
        import osqp

        super().__init__(data, options)
        if not data.dims.linear:
            raise ValueError("second-order cones are not in OSQP's problem form")
        self.osqp = osqp
        self.zero = data.dims.zero
        if data.P is not None:
            self.P, self.p_index = triu_map(data.P)
        else:
            self.P, self.p_index = sp.csc_array((data.n, data.n)), None  # type: ignore[assignment]
        self.l = np.full(data.m, -np.inf)
        self.solver: Any = None

    def configure(self, options: dict[str, Any]) -> None:
        super().configure(options)
        self.solver = None

    def solve(self, data: ConicData) -> Answer:
        self.l[: self.zero] = data.b[: self.zero]
        start = self.timed()
        if self.solver is None:
            if self.p_index is not None and data.P is not None:
                self.P.data[:] = data.P.data[self.p_index]
            solver = self.osqp.OSQP()
            options = {"verbose": False, **self.options}
            if "time_limit" in options:
                options["time_limit"] = float(options["time_limit"])
            solver.setup(P=sp.csc_matrix(self.P), q=data.c, A=sp.csc_matrix(data.A), l=self.l,
                         u=data.b, **options)
            self.solver = solver
        else:
            kwargs: dict[str, Any] = {"q": data.c, "l": self.l, "u": data.b,
                                      "Ax": data.A.data}
            if self.p_index is not None and data.P is not None:
                kwargs["Px"] = data.P.data[self.p_index]
            self.solver.update(**kwargs)
        # errors come back as statuses (OSQP 1.x warns when this is left to its default)
        result = self.solver.solve(raise_error=False)
        elapsed = self.timed() - start
        raw = str(result.info.status)
        claim = STATUS.get(raw, "error")
        iterations = int(result.info.iter)
        if claim in ("optimal", "inaccurate") and result.x is not None:
            x = np.array(result.x, dtype=float)
            y = np.array(result.y, dtype=float)
            if not (np.isfinite(x).all() and np.isfinite(y).all()):
                return Answer("error", raw, iterations=iterations, time_s=elapsed,
                              message="OSQP returned non-finite values")
            return Answer(claim, raw, x, y, iterations=iterations, time_s=elapsed)
        if claim == "infeasible":
            cert = getattr(result, "prim_inf_cert", None)
            ray = None if cert is None else np.array(cert, dtype=float)
            return Answer(claim, raw, ray=ray, iterations=iterations, time_s=elapsed)
        if claim == "unbounded":
            cert = getattr(result, "dual_inf_cert", None)
            ray = None if cert is None else np.array(cert, dtype=float)
            return Answer(claim, raw, ray=ray, iterations=iterations, time_s=elapsed)
        return Answer(claim, raw, iterations=iterations, time_s=elapsed,
                      message=f"OSQP stopped with {raw}")
