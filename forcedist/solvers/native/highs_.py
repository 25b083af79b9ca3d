"""``native:highs``: HiGHS through highspy, one model kept per problem.

Each solve passes the new data (``passModel`` with the column-wise matrix in the
problem's fixed structure) and restarts the simplex from the previous solve's
basis (``setBasis``): on a sequence of similar stances a handful of pivots
instead of a cold start (measured 72 us against 684 us on the six-contact LP).
Rows are L <= A x <= U (equalities L = U).  HiGHS's duals satisfy
c - A' row_dual - col_dual = 0, so the conic dual is y = -row_dual (the columns
are free, their duals zero).  With ``infeasible`` HiGHS can give a dual ray
(``getDualRay``): its negative is the Farkas certificate.

The first ``highspy.Highs()`` of a process prints a banner:
:func:`forcedist.solvers.highs_.silence_banner` makes it quietly first.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from forcedist.solvers.highs_ import silence_banner
from forcedist.solvers.native.compiler import ConicData
from forcedist.solvers.native.session import Answer, LinearForm, Session, triu_map

RAW_OPTIMAL = "Optimal"


class HighsSession(Session):
    """HiGHS (dual simplex by default) on a linear conic structure."""

    classes: ClassVar[frozenset[str]] = frozenset({"LP", "QP"})
    module = "highspy"

    def __init__(self, data: ConicData, options: dict[str, Any]) -> None:
        silence_banner()
        import highspy

        super().__init__(data, options)
        self.highspy = highspy
        self.form = LinearForm(data)
        n, m = data.n, data.m
        self.n, self.m = n, m
        inf = highspy.kHighsInf
        self.col_lower = np.full(n, -inf)
        self.col_upper = np.full(n, inf)
        self.row_lower = np.full(m, -inf)
        self.row_upper = np.zeros(m)
        self.start = data.A.indptr.astype(np.int32)
        self.index = data.A.indices.astype(np.int32)
        self.integrality = np.zeros(n, dtype=np.int32)
        self.quadratic = data.P is not None
        if self.quadratic:
            assert data.P is not None
            upper, self.p_index = triu_map(data.P)
            self.q_start = upper.indptr.astype(np.int32)
            self.q_index = upper.indices.astype(np.int32)
        self.h = highspy.Highs()
        self.basis: Any = None
        self._apply_options()

    def _apply_options(self) -> None:
        h = self.h
        h.setOptionValue("output_flag", False)
        for key, value in self.options.items():
            if key == "output_flag":
                continue
            h.setOptionValue(key, value)

    def configure(self, options: dict[str, Any]) -> None:
        super().configure(options)
        self.h.resetOptions()
        self._apply_options()

    def solve(self, data: ConicData) -> Answer:
        h, highspy = self.h, self.highspy
        z = self.form.zero
        self.row_lower[:z] = data.b[:z]
        self.row_upper[:] = data.b
        start = self.timed()
        h.passModel(self.n, self.m, len(self.index), 1, 1, data.offset, data.c,
                    self.col_lower, self.col_upper, self.row_lower, self.row_upper,
                    self.start, self.index, data.A.data, self.integrality)
        if self.quadratic:
            assert data.P is not None
            h.passHessian(self.n, len(self.q_index), 1, self.q_start, self.q_index,
                          data.P.data[self.p_index])
        elif self.basis is not None:
            h.setBasis(self.basis)
        h.run()
        elapsed = self.timed() - start
        model_status = h.getModelStatus()
        raw = h.modelStatusToString(model_status)
        info = h.getInfo()
        iterations = int(info.simplex_iteration_count)
        S = highspy.HighsModelStatus
        if model_status == S.kOptimal:
            solution = h.getSolution()
            if not self.quadratic:
                basis = h.getBasis()
                self.basis = basis if basis.valid else None
            x = np.array(solution.col_value, dtype=float)
            y = -np.array(solution.row_dual, dtype=float)
            return Answer("optimal", raw, x, y, iterations=iterations, time_s=elapsed)
        self.basis = None
        if model_status == S.kInfeasible:
            ray = None
            try:
                has, values = h.getDualRay()  # type: ignore[attr-defined]
                if has:
                    ray = -np.asarray(values, dtype=float)
            except Exception:  # no ray from this HiGHS build: the claim is confirmed instead
                ray = None
            return Answer("infeasible", raw, ray=ray, iterations=iterations, time_s=elapsed)
        if model_status in (S.kUnbounded, S.kUnboundedOrInfeasible):
            status = "unbounded" if model_status == S.kUnbounded else "infeasible"
            ray = None
            if status == "unbounded":
                try:
                    has, values = h.getPrimalRay()  # type: ignore[attr-defined]
                    if has:
                        ray = np.asarray(values, dtype=float)
                except Exception:
                    ray = None
            return Answer(status, raw, ray=ray, iterations=iterations, time_s=elapsed)
        if model_status in (S.kTimeLimit, S.kIterationLimit):
            solution = h.getSolution()
            if solution.value_valid:
                return Answer("inaccurate", raw, np.array(solution.col_value, dtype=float),
                              -np.array(solution.row_dual, dtype=float) if solution.dual_valid
                              else None, iterations=iterations, time_s=elapsed)
            return Answer("inaccurate", raw, iterations=iterations, time_s=elapsed)
        return Answer("error", raw, iterations=iterations, time_s=elapsed,
                      message=f"HiGHS stopped with {raw}")
