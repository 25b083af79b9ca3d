"""``native:quadprog``: the Goldfarb-Idnani dual active-set method (quadprog), QPs only.

quadprog solves min 1/2 x'Gx - a'x s.t. C'x >= b, the first ``meq``
constraints equalities, with G positive definite (so no LP: P = 0 is
refused by quadprog itself).  Rows A x <= b become -A x >= -b; the equality
rows A_eq x = b_eq are passed as they are.  Its ``lagrangian`` λ satisfies
G x - a = C λ, so with a = -c the conic dual is y = λ on the inequalities
and -λ on the equalities.  No warm start, no time limit.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from forcedist.solvers.native.compiler import ConicData
from forcedist.solvers.native.session import Answer, DenseP, LinearForm, Session


class QuadprogSession(Session):
    """quadprog on a linear conic structure with a positive-definite quadratic objective."""

    classes: ClassVar[frozenset[str]] = frozenset({"QP"})
    module = "quadprog"

    def __init__(self, data: ConicData, options: dict[str, Any]) -> None:
        super().__init__(data, options)
        self.form = form = LinearForm(data)
        n, m = data.n, data.m
        self.G = np.zeros((n, n))
        self.dense_P = DenseP(data)
        self.A = np.zeros((m, n))
        self.sign = np.ones(m)
        self.sign[form.zero:] = -1.0  # inequalities are flipped: -A x >= -b

    def solve(self, data: ConicData) -> Answer:
        import quadprog

        form = self.form
        form.dense(data.A.data, self.A)
        self.dense_P.write(data, self.G)
        C = (self.A * self.sign[:, None]).T
        rhs = data.b * self.sign
        start = self.timed()
        try:
            x, _, _, iterations, lagrangian, _ = quadprog.solve_qp(
                self.G, -data.c, C, rhs, form.zero)
        except ValueError as exn:  # "constraints are inconsistent" or "G not positive definite"
            text = str(exn)
            if "inconsistent" not in text:
                raise  # the solver layer reports it as the back-end's error
            return Answer("infeasible", text, time_s=self.timed() - start)
        elapsed = self.timed() - start
        y = np.array(lagrangian, dtype=float)
        y[: form.zero] *= -1.0
        return Answer("optimal", "optimal", np.array(x, dtype=float), y,
                      iterations=int(iterations[0]), time_s=elapsed)
