"""``native:daqp``: DAQP's dual active-set solver through its kept workspace (``daqp.Model``).

DAQP solves min 1/2 x'Hx + f'x s.t. blower <= A x <= bupper with dense data;
equalities have ``sense`` 5.  An LP is passed with H = 0 and DAQP's proximal
iterations (``eps_prox``) regularise it.  The workspace is set up once and
updated in place; the working set of the previous solve is its warm start.
Stationarity is H x + f + A' lam = 0 with lam > 0 on active upper bounds, so
the conic dual is lam itself.

Exit flags (DAQP's documentation): 1 optimal, 2 soft optimal, -1 infeasible,
-2 cycling, -3 unbounded, -4 iteration limit, -5 non-convex, -6 initial
working set overdetermined, -7 time limit.  DAQP gives no infeasibility ray:
its ``infeasible`` is confirmed by a reliable route.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from forcedist.solvers.native.compiler import ConicData
from forcedist.solvers.native.session import BIG, Answer, DenseP, LinearForm, Session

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
        self.form = form = LinearForm(data)
        m, n = form.zero + form.nonneg, form.n
        self.A = np.zeros((m, n))
        self.H = np.zeros((n, n))
        self.dense_P = DenseP(data)
        self.quadratic = data.P is not None
        self.bupper = np.zeros(m)
        self.blower = np.full(m, -BIG)
        self.sense = np.zeros(m, dtype=np.int32)
        self.sense[: form.zero] = 5
        self.model = daqp.Model()
        self.ready = False

    def _settings(self) -> dict[str, Any]:
        opts = dict(self.options)
        if "time_limit" in opts:
            opts["time_limit"] = float(opts["time_limit"])
        return opts

    def configure(self, options: dict[str, Any]) -> None:
        super().configure(options)
        if self.ready:
            self.model.settings = self._settings()

    def solve(self, data: ConicData) -> Answer:
        form = self.form
        self.A.ravel()[form.c_index] = data.A.data
        self.bupper[:] = data.b
        self.blower[: form.zero] = data.b[: form.zero]
        if self.quadratic:
            self.dense_P.write(data, self.H)
        start = self.timed()
        if not self.ready:
            self.model.settings = self._settings()  # before setup: eps_prox shapes it
            flag = self.model.setup(self.H, data.c, self.A, self.bupper, self.blower,
                                    self.sense)
            code = int(flag[0] if isinstance(flag, tuple) else flag)
            if code < 0:
                return Answer("error", f"setup exit flag {code}", time_s=self.timed() - start,
                              message=f"DAQP could not set the problem up (exit flag {code})")
            self.ready = True
        else:
            self.model.update(H=self.H if self.quadratic else None, f=data.c, A=self.A,
                              bupper=self.bupper, blower=self.blower)
        x, _, flag, info = self.model.solve()
        elapsed = self.timed() - start
        flag = int(flag)
        status = STATUS.get(flag, "error")
        raw = RAW.get(flag, f"exit flag {flag}")
        if status not in ("optimal", "inaccurate"):
            return Answer(status, raw, iterations=int(info.get("iterations", 0)),
                          time_s=elapsed)
        lam = np.asarray(info["lam"], dtype=float)
        return Answer(status, raw, np.array(x, dtype=float), lam.copy(),
                      iterations=int(info.get("iterations", 0)), time_s=elapsed)
