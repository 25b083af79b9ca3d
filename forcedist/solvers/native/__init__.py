"""The native path: a cvxpy declaration compiled once, then solved without cvxpy in the loop.

:func:`compile_problem` turns a DPP problem into a :class:`NativeProblem`
(the parameter-to-data map and index maps; :mod:`.compiler`).  A
:class:`Session` keeps one back-end's own data for it (:mod:`.session` and
one module per back-end).  :func:`solve_data` runs a session on one instance
of the data and decides the status from forcedist's own certificate
(:mod:`.certify`), never from the back-end's word: ``optimal`` only when the
primal-dual pair is certified (after a polish of the dual where the
back-end's was off), ``infeasible`` or ``unbounded`` as claimed, with
``certified`` telling whether the back-end's ray proved it (otherwise the
solver layer has a reliable route confirm it).

:func:`native_backend` serves the route registry: ``solve_cvxpy(problem,
"native:daqp", ...)`` compiles ``problem`` once (kept per problem object),
reads its parameters' values, solves natively and writes the answer back
into the cvxpy variables and constraints, as ``problem.solve`` would.
Formulations can skip even that (:mod:`forcedist.formulations.parametrised`).
"""

from __future__ import annotations

import logging
import weakref
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from forcedist.solvers.native.batch import refine_on_working_set
from forcedist.solvers.native.certify import (
    CERTIFICATE_TOL,
    Certificate,
    certify_infeasible,
    certify_optimal,
    certify_unbounded,
    polish_dual,
)
from forcedist.solvers.native.clarabel_ import ClarabelSession
from forcedist.solvers.native.compiler import (
    ConicData,
    Dims,
    NativeProblem,
    NotNative,
    compile_problem,
)
from forcedist.solvers.native.daqp_ import DaqpSession
from forcedist.solvers.native.highs_ import HighsSession
from forcedist.solvers.native.osqp_ import OsqpSession
from forcedist.solvers.native.piqp_ import PiqpSession
from forcedist.solvers.native.proxqp_ import ProxqpSession
from forcedist.solvers.native.quadprog_ import QuadprogSession
from forcedist.solvers.native.session import Answer, Session, changed
from forcedist.solvers.native.simplex_ import SimplexSession

log = logging.getLogger(__name__)

__all__ = [
    "SESSIONS",
    "Answer",
    "Certificate",
    "Compiled",
    "ConicData",
    "Dims",
    "NativeOutcome",
    "NativeProblem",
    "NotNative",
    "Session",
    "compile_problem",
    "compiled_for",
    "solve_data",
]

#: Back-end key (the part after ``native:``) -> its session class.
SESSIONS: dict[str, type[Session]] = {
    "clarabel": ClarabelSession,
    "daqp": DaqpSession,
    "highs": HighsSession,
    "osqp": OsqpSession,
    "piqp": PiqpSession,
    "proxqp": ProxqpSession,
    "quadprog": QuadprogSession,
    "simplex": SimplexSession,
}


@dataclass
class NativeOutcome:
    """A native solve, checked: the status forcedist decides and why.

    Attributes
    ----------
    status
        ``optimal`` (certified), ``inaccurate`` (an answer that fails the
        certificate), ``infeasible``, ``unbounded`` or ``error``.
    answer
        The back-end's raw answer (y replaced by the polished dual when that
        certified it).
    certificate
        The check that decided (``None`` for an error or an unproved claim).
    certified
        For ``infeasible``/``unbounded``: True when the back-end's ray proved it.
    message
        Why the status differs from the back-end's claim, when it does.
    """

    status: str
    answer: Answer
    certificate: Certificate | None
    certified: bool
    message: str | None = None


def rescue(data: ConicData, x: NDArray[np.float64], y: NDArray[np.float64] | None,
           cert: Certificate | None, tol: float = CERTIFICATE_TOL
           ) -> tuple[Certificate | None, NDArray[np.float64], NDArray[np.float64] | None]:
    """An answer whose pair failed its certificate (``cert``, ``None`` without a usable
    dual), certified another way where it can be: the dual polished from x's active
    set (:func:`~forcedist.solvers.native.certify.polish_dual`), then the pair refined
    on y's working set (:func:`~forcedist.solvers.native.batch.refine_on_working_set`).

    Returns the certificate that stands (the polished one also when there was none
    before) and the pair it is about.
    """
    y_out = y
    polished = polish_dual(data, x, y)
    if polished is not None:
        second = certify_optimal(data, x, polished, tol, by="polish")
        if second.certified or cert is None:
            cert, y_out = second, polished
    if (cert is None or not cert.certified) and y is not None:
        refined = refine_on_working_set(data, x, y)
        if refined is not None:
            third = certify_optimal(data, refined[0], refined[1], tol, by="working set")
            if third.certified:
                return third, refined[0], refined[1]
    return cert, x, y_out


def solve_data(session: Session, data: ConicData, tol: float = CERTIFICATE_TOL,
               polish: bool = True) -> NativeOutcome:
    """Solve one instance and decide its status by forcedist's own certificate."""
    answer = session.solve(data)
    claim = answer.status
    if claim in ("optimal", "inaccurate"):
        x, y = answer.x, answer.y
        cert = None
        if x is not None and y is not None:
            cert = certify_optimal(data, x, y, tol)
            if cert.certified:  # (a certified pair is finite: certify_optimal checks)
                return NativeOutcome("optimal", answer, cert, True)
            if cert.primal is None:  # a non-finite or diverged pair: none to certify with
                cert = None
        if x is None or not np.isfinite(x).all():  # NaN or inf in x
            return NativeOutcome("error", answer, None, False,
                                 f"the back-end said {answer.raw_status} but returned no "
                                 "finite solution")
        if (cert is None or not cert.certified) and polish:
            cert, answer.x, answer.y = rescue(data, x, y, cert, tol)
        if cert is not None and cert.certified:
            return NativeOutcome("optimal", answer, cert, True)
        if cert is None:
            detail = "no dual to certify it"
        elif cert.primal is None or cert.dual is None or cert.gap is None:
            detail = "an answer too large to certify (a diverged back-end)"
        else:
            detail = (f"not certified: primal {cert.primal:.2g}, dual {cert.dual:.2g}, "
                      f"gap {cert.gap:.2g} (tolerance {tol:g})")
        return NativeOutcome("inaccurate", answer, cert, False,
                             f"the back-end said {answer.raw_status}; {detail}")
    if claim == "infeasible":
        cert = certify_infeasible(data, answer.ray, tol) if answer.ray is not None else None
        return NativeOutcome("infeasible", answer, cert, bool(cert and cert.certified),
                             None if cert and cert.certified else
                             f"the back-end said {answer.raw_status} without a certified ray")
    if claim == "unbounded":
        cert = certify_unbounded(data, answer.ray, tol) if answer.ray is not None else None
        return NativeOutcome("unbounded", answer, cert, bool(cert and cert.certified),
                             None if cert and cert.certified else
                             f"the back-end said {answer.raw_status} without a certified ray")
    return NativeOutcome("error", answer, None, False,
                         answer.message or f"the back-end stopped: {answer.raw_status}")


@dataclass(eq=False)
class Compiled:
    """A problem's native form and the sessions kept for it.

    Attributes
    ----------
    native
        The compiled problem.
    vector
        A parameter vector kept for it (written in place each solve).
    sessions
        Back-end key -> its session, made at the first solve with that back-end.
    """

    native: NativeProblem
    vector: NDArray[np.float64]
    sessions: dict[str, Session] = field(default_factory=dict)
    options: dict[str, dict[str, Any]] = field(default_factory=dict)

    def session(self, key: str, data: ConicData | None, options: dict[str, Any]) -> Session:
        """The kept session of back-end ``key`` (made now when missing, from ``data``: it
        may be ``None`` only when the session is kept), with ``options``."""
        session = self.sessions.get(key)
        if session is None:
            if data is None:
                raise ValueError(f"no kept {key} session: a new one needs the problem's data")
            session = self.sessions[key] = SESSIONS[key](data, options)
            self.options[key] = options
        elif self.options.get(key) is not options and self.options.get(key) != options:
            session.configure(options)
            self.options[key] = options
        return session


#: Per cvxpy problem: its native form, or ``None`` when it cannot have one.
_COMPILED: weakref.WeakKeyDictionary[cp.Problem, Compiled | None] = weakref.WeakKeyDictionary()


def compiled_for(problem: cp.Problem) -> Compiled | None:
    """The kept native form of ``problem`` (compiled at the first call), ``None`` if not native."""
    if problem in _COMPILED:
        return _COMPILED[problem]
    try:
        native = compile_problem(problem)
        entry: Compiled | None = Compiled(native, native.new_parameter_vector())
    except NotNative as exn:
        log.info("not native: %s", exn)
        entry = None
    _COMPILED[problem] = entry
    return entry


def forget(problem: cp.Problem) -> None:
    """Drop ``problem``'s native form and sessions (recompiled at the next native solve)."""
    _COMPILED.pop(problem, None)
    changed()


def cold_start(problem: cp.Problem) -> None:
    """Drop ``problem``'s sessions, and with them their warm state (a simplex's working
    set, a kept solver's scaling), keeping its native form: its next native solve starts
    from nothing, its answer independent of the solves before it."""
    entry = _COMPILED.get(problem)
    if entry is not None:
        entry.sessions.clear()
        changed()
