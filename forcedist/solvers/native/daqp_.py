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

import functools
from importlib import metadata
from types import ModuleType
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

import forcedist.kernel as kernel
from forcedist.solvers.native.compiler import ConicData
from forcedist.solvers.native.session import BIG, Answer, DenseP, LinearForm, Session

#: DAQP's proximal-point parameter for a QP with a semidefinite P (unless the options set
#: one): its iterations converge to the QP's own optimum.  On the tie-break QPs of LP (c)
#: as they were declared then, with t (P = 2 I on the forces, 0 on the epigraph variables;
#: 60 perturbed six-contact stances; min-max-force's tie-break is now over the forces alone)
#: DAQP without it cycled or stopped short on 5-6 (certified elsewhere: Clarabel, about
#: 570 us), with 0.1 on none, and the certified solve took 67-68 against 117-124 us
#: (1e-3: 81-113 us, 1e-2: 111, 1: 75; measured 2026-12-18).
SEMIDEFINITE_PROX = 0.1

#: Up to this many variables a strictly convex QP runs without DAQP's elimination of the
#: equality rows (``eq_reduction=-1``, unless the options set it).  On min-norm-friction
#: QPs (whose optimum keeps few friction rows active) DAQP's automatic elimination cost
#: more than it saved: ``daqp.solve`` took 0.72-0.81 of its default time off at 4 to 8
#: contacts (the quadruped, asv-walk-four, asv-six, rings), 0.90-0.93 at 12 and 16
#: (48 variables), 0.98-1.00 at 3, 20 and 24 and 1.14 at 32, with the same iterations
#: (interleaved, fastest of 12 passes, 2026-12-22).  On DAQP's LPs it was slower, and
#: the semidefinite QPs' proximal iterations do not use it.
NO_ELIMINATION_VARIABLES = 48

STATUS = {1: "optimal", 2: "optimal", -1: "infeasible", -2: "error", -3: "unbounded",
          -4: "inaccurate", -5: "error", -6: "error", -7: "inaccurate"}
RAW = {1: "optimal", 2: "soft optimal", -1: "infeasible", -2: "cycling", -3: "unbounded",
       -4: "iteration limit", -5: "nonconvex", -6: "overdetermined initial working set",
       -7: "time limit"}


#: DAQP versions whose ``DAQPProblem``, ``DAQPSettings`` and ``DAQPResult`` (api.h,
#: types.h) have the layout that forcedist's kernel declares for its lane.
C_API_VERSIONS = frozenset({"0.11.0"})


@functools.cache
def c_entry() -> tuple[int, int] | None:
    """The addresses of ``daqp_quadprog`` and ``daqp_default_settings`` in the loaded
    daqp module, or ``None``: a DAQP version not in :data:`C_API_VERSIONS`, or symbols
    not exported."""
    try:
        version = metadata.version("daqp")
    except metadata.PackageNotFoundError:
        return None
    if version not in C_API_VERSIONS:
        return None
    import ctypes

    import daqp

    try:
        lib = ctypes.CDLL(daqp.__file__)
        quadprog = ctypes.cast(lib.daqp_quadprog, ctypes.c_void_p).value
        defaults = ctypes.cast(lib.daqp_default_settings, ctypes.c_void_p).value
    except (OSError, AttributeError):
        return None
    if not quadprog or not defaults:
        return None
    return int(quadprog), int(defaults)


def c_path() -> tuple[ModuleType, int, int] | None:
    """The kernel and :func:`c_entry`'s addresses, or ``None``: no kernel (or
    ``FORCEDIST_KERNEL=0``), or no entry (the lane's and the batch call's one check)."""
    compiled = kernel.compiled
    entry = c_entry() if compiled is not None else None
    return None if compiled is None or entry is None else (compiled, *entry)


def leaves_out_variables(P: Any) -> bool:
    """Whether a quadratic objective's P (CSC, or ``None``) leaves some variable out (a
    column without nonzeros): a semidefinite QP, such as the tie-break's."""
    return P is not None and bool((np.diff(P.indptr) == 0).any())


def structure_settings(options: dict[str, Any], P: Any, n: int) -> dict[str, Any]:
    """DAQP's settings for a structure (P its quadratic objective, CSC or ``None``; n
    variables): the options (``time_limit`` a float) with :data:`SEMIDEFINITE_PROX` on a
    semidefinite QP (:func:`leaves_out_variables`) and the equality elimination off on a
    strictly convex QP of up to :data:`NO_ELIMINATION_VARIABLES` variables, unless the
    options set them (what a session passes to DAQP; ``forcedist bench`` times DAQP's
    direct call with them too)."""
    settings = {k: float(v) if k == "time_limit" else v for k, v in options.items()}
    if leaves_out_variables(P):
        settings.setdefault("eps_prox", SEMIDEFINITE_PROX)
    elif P is not None and n <= NO_ELIMINATION_VARIABLES:
        settings.setdefault("eq_reduction", -1)
    return settings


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
        #: The lane's answer (:meth:`lane`)
        self.x = np.zeros(n)
        self.y = np.zeros(m)
        #: A QP whose P leaves some variable out: semidefinite (its settings differ)
        self.semidefinite = leaves_out_variables(data.P)
        self._P = data.P
        self.configure(options)

    def configure(self, options: dict[str, Any]) -> None:
        super().configure(options)
        self._lane: tuple[Any, Any] | None = None
        self.settings = structure_settings(options, self._P, self.form.n)

    def lane(self, native: Any) -> Any:
        """DAQP with the gather before it and the certificate after it, in one kernel call
        on this session's arrays (``_kernel.DaqpLane``, see the module docstring); ``None``
        without the kernel or a DAQP of :data:`C_API_VERSIONS`, or where the compiled
        problem has no gather plan or no dense A (and P)."""
        kept = self._lane
        if kept is not None and kept[0] is native:
            return kept[1]
        lane = None
        path = c_path()
        plan = native.gather_plan() if path is not None else None
        view = native.data_view
        dense, P = view.dense, view.dense_P if self.quadratic else None
        if (path is not None and plan is not None and dense is not None
                and any(t is dense for t in plan.targets)
                and (not self.quadratic or (P is not None
                                            and any(t is P for t in plan.targets)))):
            try:
                compiled, quadprog, defaults = path
                lane = compiled.DaqpLane(plan.from_values, plan.targets, dense, view.b, view.c,
                                         P, self.form.zero + self.form.nonneg, self.form.n,
                                         self.form.zero, self.x, self.y, quadprog, defaults,
                                         self.settings)
            except (TypeError, ValueError, OverflowError):  # a setting it cannot take
                lane = None
        self._lane = (native, lane)
        return lane

    def solve_batch(self, A: NDArray[np.float64], b: NDArray[np.float64],
                    c: NDArray[np.float64], P: NDArray[np.float64] | None = None
                    ) -> tuple[NDArray[np.bool_], NDArray[np.float64],
                               NDArray[np.float64]] | None:
        """Every instance through DAQP's C entry point in one kernel call
        (``_kernel.daqp_batch``, the settings and answers of :meth:`solve`, the GIL
        released for all of them); ``None`` where the session has no lane (no
        :func:`c_path`)."""
        path = c_path()
        if path is None or (P is None) == self.quadratic:
            return None
        compiled, quadprog, defaults = path
        count, m = b.shape
        x, y = np.zeros((count, self.form.n)), np.zeros((count, m))
        flags = np.zeros(count, dtype=np.int64)
        iterations = np.zeros(count, dtype=np.int64)
        compiled.daqp_batch(quadprog, defaults, self.settings, A, b, c, P, self.form.zero, x,
                            y, flags, iterations)
        return (flags == 1) | (flags == 2), x, y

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
