"""``native:daqp``: DAQP's dual active-set solver on kept dense arrays, warm-started.

DAQP solves min 1/2 x'Hx + f'x s.t. blower <= A x <= bupper with dense data;
equalities have ``sense`` 5.  An LP is passed with H = None (DAQP's LP mode:
proximal iterations ending on an exact vertex, so its multipliers are exact).
The dense arrays are kept and overwritten in place through the structure's
index map.  Each solve starts cold: warm-starting from the previous answer
(``primal_start``) saved nothing on stances 2 % apart (41.2 us against 39.6 us
for the six-contact LP (c), measured), and a cold start makes every answer
independent of the solves before it.

DAQP's ``daqp.Model`` workspace was tried and not used: it cannot take an LP
(H = None is refused, H = 0 is a singular QP) and, warm-started on H = 0, it
returned points 1.7e-7 outside the constraints (measured on the six-contact
LP (c)).

Stationarity is H x + f + A' lam = 0 with lam > 0 on active upper bounds, so
the conic dual is lam itself.  Exit flags (DAQP's documentation): 1 optimal,
2 soft optimal, -1 infeasible, -2 cycling, -3 unbounded, -4 iteration limit,
-5 non-convex, -6 initial working set overdetermined, -7 time limit.  DAQP
gives no infeasibility ray: its ``infeasible`` is confirmed by a reliable route.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from forcedist.solvers.native.compiler import ConicData
from forcedist.solvers.native.session import BIG, Answer, DenseP, LinearForm, Session

#: DAQP's proximal-point parameter for a QP with a semidefinite P (unless the options set
#: one): its iterations converge to the QP's own optimum.  On the tie-break QPs of LP (c)
#: (P = 2 I on the forces, 0 on the epigraph variables; 60 perturbed six-contact stances)
#: DAQP without it cycled or stopped short on 5-6 (certified elsewhere: Clarabel, about
#: 570 us), with 0.1 on none, and the certified solve took 67-68 against 117-124 us
#: (1e-3: 81-113 us, 1e-2: 111, 1: 75; measured 2026-12-18).
SEMIDEFINITE_PROX = 0.1

STATUS = {1: "optimal", 2: "optimal", -1: "infeasible", -2: "error", -3: "unbounded",
          -4: "inaccurate", -5: "error", -6: "error", -7: "inaccurate"}
RAW = {1: "optimal", 2: "soft optimal", -1: "infeasible", -2: "cycling", -3: "unbounded",
       -4: "iteration limit", -5: "nonconvex", -6: "overdetermined initial working set",
       -7: "time limit"}


class DaqpSession(Session):
    """DAQP on the dense form of a linear conic structure."""

    classes: ClassVar[frozenset[str]] = frozenset({"LP", "QP"})
    module = "daqp"

    def __init__(self, data: ConicData, options: dict[str, Any]) -> None:
        import daqp

        super().__init__(data, options)
        self.daqp_solve = daqp.solve
        self.form = form = LinearForm(data)
        m, n = form.zero + form.nonneg, form.n
        self.A = np.zeros((m, n))
        self.quadratic = data.P is not None
        self.H: NDArray[np.float64] | None = np.zeros((n, n)) if self.quadratic else None
        self.dense_P = DenseP(data)
        self.bupper = np.zeros(m)
        self.blower = np.full(m, -BIG)
        self.sense = np.zeros(m, dtype=np.int32)
        self.sense[: form.zero] = 5
        #: A QP whose P leaves some variable out (a column without nonzeros): semidefinite
        self.semidefinite = self.quadratic and bool(
            data.P is not None and (np.diff(data.P.indptr) == 0).any())
        self.configure(options)

    def configure(self, options: dict[str, Any]) -> None:
        super().configure(options)
        self.settings = {k: float(v) if k == "time_limit" else v for k, v in options.items()}
        if self.semidefinite:
            self.settings.setdefault("eps_prox", SEMIDEFINITE_PROX)

    def solve(self, data: ConicData) -> Answer:
        form = self.form
        A = form.dense_of(data, self.A)
        self.blower[: form.zero] = data.b[: form.zero]
        H = self.H
        if H is not None:
            H = data.dense_P if data.dense_P is not None else self.dense_P.write(data, H)
        start = self.timed()
        x, _, flag, info = self.daqp_solve(H, data.c, A, data.b, self.blower, self.sense,
                                           **self.settings)
        elapsed = self.timed() - start
        flag = int(flag)
        status = STATUS.get(flag, "error")
        raw = RAW.get(flag, f"exit flag {flag}")
        iterations = int(info.get("iterations", 0))
        if status not in ("optimal", "inaccurate"):
            return Answer(status, raw, iterations=iterations, time_s=elapsed)
        return Answer(status, raw, np.asarray(x, dtype=float),
                      np.asarray(info["lam"], dtype=float), iterations=iterations,
                      time_s=elapsed)
