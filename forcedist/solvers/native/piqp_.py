"""``native:piqp``: PIQP's proximal interior-point solver, dense, its data updated in place.

PIQP solves min 1/2 x'Px + c'x s.t. A x = b, h_l <= G x <= h_u (x_l <= x <= x_u).
The zero rows are A x = b, the non-negative rows G x <= h_u.  The Lagrangian
stationarity is P x + c + A'y + G'(z_u - z_l) = 0, so the conic dual is
(y, z_u - z_l).  The dense solver is set up once and updated; arrays are
Fortran-ordered, as PIQP's Eigen bindings take them without a copy.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from forcedist.solvers.native.compiler import ConicData
from forcedist.solvers.native.session import Answer, DenseP, LinearForm, Session

STATUS = {"PIQP_SOLVED": "optimal", "PIQP_MAX_ITER_REACHED": "inaccurate",
          "PIQP_PRIMAL_INFEASIBLE": "infeasible", "PIQP_DUAL_INFEASIBLE": "unbounded",
          "PIQP_NUMERICS": "error", "PIQP_UNSOLVED": "error",
          "PIQP_INVALID_SETTINGS": "error"}


class PiqpSession(Session):
    """PIQP (dense) on a linear conic structure."""

    classes: ClassVar[frozenset[str]] = frozenset({"LP", "QP"})
    module = "piqp"

    def __init__(self, data: ConicData, options: dict[str, Any]) -> None:
        import piqp

        super().__init__(data, options)
        self.piqp = piqp
        self.form = form = LinearForm(data)
        n = data.n
        self.P = np.zeros((n, n), order="F")
        self.dense_P = DenseP(data)
        self.A = np.zeros((form.zero, n), order="F")
        self.G = np.zeros((form.nonneg, n), order="F")
        self.h_l = np.full(form.nonneg, -np.inf)
        self.solver: Any = None

    def configure(self, options: dict[str, Any]) -> None:
        super().configure(options)
        self.solver = None

    def solve(self, data: ConicData) -> Answer:
        form = self.form
        form.blocks(data.A.data, self.A, self.G)
        self.dense_P.write(data, self.P)
        z = form.zero
        b, h_u = data.b[:z].copy(), data.b[z:].copy()
        start = self.timed()
        if self.solver is None:
            solver = self.piqp.DenseSolver()
            solver.settings.verbose = False
            for key, value in self.options.items():
                setattr(solver.settings, key, value)
            solver.setup(self.P, data.c, self.A, b, self.G, self.h_l, h_u)
            self.solver = solver
        else:
            self.solver.update(P=self.P, c=data.c, A=self.A, b=b, G=self.G, h_u=h_u)
        status = self.solver.solve()
        elapsed = self.timed() - start
        raw = str(status).split(".")[-1]
        claim = STATUS.get(raw, "error")
        result = self.solver.result
        iterations = int(result.info.iter)
        if claim in ("optimal", "inaccurate"):
            y = np.concatenate([np.asarray(result.y, dtype=float),
                                np.asarray(result.z_u, dtype=float)
                                - np.asarray(result.z_l, dtype=float)])
            return Answer(claim, raw, np.array(result.x, dtype=float), y,
                          iterations=iterations, time_s=elapsed)
        return Answer(claim, raw, iterations=iterations, time_s=elapsed,
                      message=None if claim != "error" else f"PIQP stopped with {raw}")
