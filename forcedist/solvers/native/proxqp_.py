"""``native:proxqp``: ProxQP (proxsuite), dense, updated in place and warm-started.

ProxQP solves min 1/2 x'Hx + g'x s.t. A x = b, l <= C x <= u.  Stationarity
is H x + g + A'y + C'z = 0 with z > 0 on active upper bounds, so the conic
dual is (y, z).  After the first solve it starts from the previous result
(``WARM_START_WITH_PREVIOUS_RESULT``).  Its "solved" can carry a large duality
gap unless asked to check it (``check_duality_gap``, on here); forcedist's
certificate checks the gap anyway.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from forcedist.solvers.native.compiler import ConicData
from forcedist.solvers.native.session import BIG, Answer, DenseP, LinearForm, Session

STATUS = {"PROXQP_SOLVED": "optimal", "PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE": "inaccurate",
          "PROXQP_MAX_ITER_REACHED": "inaccurate", "PROXQP_PRIMAL_INFEASIBLE": "infeasible",
          "PROXQP_DUAL_INFEASIBLE": "unbounded", "PROXQP_NOT_RUN": "error"}


class ProxqpSession(Session):
    """ProxQP (dense backend) on a linear conic structure."""

    classes: ClassVar[frozenset[str]] = frozenset({"LP", "QP"})
    module = "proxsuite"

    def __init__(self, data: ConicData, options: dict[str, Any]) -> None:
        import proxsuite

        super().__init__(data, options)
        self.proxsuite = proxsuite
        self.form = form = LinearForm(data)
        n = data.n
        self.H = np.zeros((n, n), order="F")
        self.dense_P = DenseP(data)
        self.A = np.zeros((form.zero, n), order="F")
        self.C = np.zeros((form.nonneg, n), order="F")
        self.l = np.full(form.nonneg, -BIG)
        self.qp: Any = None

    def configure(self, options: dict[str, Any]) -> None:
        super().configure(options)
        self.qp = None

    def solve(self, data: ConicData) -> Answer:
        form = self.form
        form.blocks(data.A.data, self.A, self.C)
        self.dense_P.write(data, self.H)
        z = form.zero
        b, u = data.b[:z].copy(), data.b[z:].copy()
        proxqp = self.proxsuite.proxqp
        start = self.timed()
        if self.qp is None:
            qp = proxqp.dense.QP(form.n, form.zero, form.nonneg)
            qp.settings.verbose = False
            qp.settings.check_duality_gap = True
            for key, value in self.options.items():
                setattr(qp.settings, key, value)
            qp.init(self.H, data.c, self.A, b, self.C, self.l, u)
            qp.solve()
            # Only now: warm-starting "with the previous result" before any result
            # crashes proxsuite 0.8 (a segmentation fault).
            qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            self.qp = qp
        else:
            self.qp.update(self.H, data.c, self.A, b, self.C, self.l, u)
            self.qp.solve()
        elapsed = self.timed() - start
        results = self.qp.results
        raw = str(results.info.status).split(".")[-1]
        claim = STATUS.get(raw, "error")
        iterations = int(results.info.iter)
        if claim in ("optimal", "inaccurate"):
            y = np.concatenate([np.asarray(results.y, dtype=float),
                                np.asarray(results.z, dtype=float)])
            return Answer(claim, raw, np.array(results.x, dtype=float), y,
                          iterations=iterations, time_s=elapsed)
        return Answer(claim, raw, iterations=iterations, time_s=elapsed,
                      message=None if claim != "error" else f"ProxQP stopped with {raw}")
