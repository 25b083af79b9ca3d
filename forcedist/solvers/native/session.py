"""A back-end kept for one compiled problem: its own data preallocated, re-solved in place.

A :class:`Session` is made once per (problem, back-end) from the first
instance of the conic data; :meth:`Session.solve` then writes each new
instance into the back-end's own arrays (through index maps computed here
from the fixed sparsity) and calls the back-end's Python API directly.  It
returns an :class:`Answer` in the conic convention of
:mod:`forcedist.solvers.native.compiler`: x, and y with P x + c + A'y = 0
and y in the dual cone, whatever the back-end's own sign conventions, so that
:mod:`forcedist.solvers.native.certify` can check it.

QP-form back-ends see the zero rows as equalities A_eq x = b_eq and the
non-negative rows as A_in x <= b_in (:class:`LinearForm`); they refuse second-order
cones.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from forcedist.solvers.native.compiler import ConicData, dense_positions

#: Bound used for "no bound" where a back-end wants a finite number.
BIG = 1e20


@dataclass
class Answer:
    """A back-end's answer in conic terms (unchecked).

    Attributes
    ----------
    status
        What the back-end claims, normalised: ``optimal``, ``inaccurate``
        (stopped short with an iterate), ``infeasible``, ``unbounded`` or ``error``.
    raw_status
        The back-end's own status word.
    x, y
        Primal and dual (conic convention), ``None`` when absent.
    ray
        An infeasibility ray (a y) or an unboundedness ray (an x), when the
        back-end gives one with its ``infeasible`` / ``unbounded``.
    iterations
        The back-end's iteration count, when it reports one.
    time_s
        Wall time of the back-end's own calls (data update and solve).
    """

    status: str
    raw_status: str
    x: NDArray[np.float64] | None = None
    y: NDArray[np.float64] | None = None
    ray: NDArray[np.float64] | None = None
    iterations: int | None = None
    time_s: float = 0.0
    message: str | None = None


class Changes:
    """How many times a kept session was made, configured or dropped, anywhere (:func:`changed`):
    what reads a session's lane can skip its checks while the count stands (the express
    lane's ``current``)."""

    count = 0


def changed() -> None:
    """Count a change of kept sessions (:class:`Changes`)."""
    Changes.count += 1


class Session(ABC):
    """One back-end for one compiled problem (see the module docstring).

    Parameters
    ----------
    data
        The first instance of the problem's conic data (its structure is kept).
    options
        The back-end's own options by their own names; ``time_limit`` in seconds.
    """

    #: Problem classes the back-end takes.
    classes: ClassVar[frozenset[str]]
    #: Python module that must import.
    module: ClassVar[str]

    def __init__(self, data: ConicData, options: dict[str, Any]) -> None:
        self.options = dict(options)
        changed()

    def configure(self, options: dict[str, Any]) -> None:
        """Apply new options (a profile change) before the next solve."""
        self.options = dict(options)
        changed()

    @abstractmethod
    def solve(self, data: ConicData) -> Answer:
        """Solve one instance (written into the back-end's kept data)."""

    def solve_batch(self, A: NDArray[np.float64], b: NDArray[np.float64],
                    c: NDArray[np.float64], P: NDArray[np.float64] | None = None
                    ) -> tuple[NDArray[np.bool_], NDArray[np.float64],
                               NDArray[np.float64]] | None:
        """Solve N dense instances of the structure in one call, where the back-end can.

        ``A`` (N, m, n), ``b`` (N, m), ``c`` (N, n), ``P`` (N, n, n) or ``None`` (a
        linear objective), C-ordered, a linear cone (zero and non-negative rows).
        Returns which the back-end calls optimal and their x (N, n) and y (N, m) (the
        conic convention), or ``None``: the back-end has no batch call (the caller
        solves one instance after another).
        """
        return None

    def lane(self, native: Any) -> Any:
        """The whole solve of this session's structure in one compiled call, where the
        back-end has one: an object ``lane(sources, info) -> status`` that gathers the
        parameters' arrays (``sources``, :class:`forcedist.solvers.native.compiler.GatherPlan`'s
        order) into ``native``'s data, solves, writes this session's answer and, on an
        optimum, forcedist's certificate into ``info`` (``forcedist._kernel.LPLane``);
        ``None`` here (the caller solves through :meth:`solve`)."""
        return None

    @staticmethod
    def timed() -> float:
        return time.perf_counter()


class LinearForm:
    """The zero and non-negative rows of a linear conic structure, as dense blocks.

    Attributes
    ----------
    zero, nonneg
        Row counts (equalities, inequalities).
    n
        Variables.
    """

    def __init__(self, data: ConicData) -> None:
        if not data.dims.linear:
            raise ValueError("second-order cones are not in this back-end's problem form")
        self.zero, self.nonneg, self.n = data.dims.zero, data.dims.nonneg, data.n
        A = data.A
        cols = np.repeat(np.arange(A.shape[1]), np.diff(A.indptr))
        rows = A.indices.astype(np.int64)
        self.rows, self.cols = rows, cols
        m = self.zero + self.nonneg
        #: Position of each nonzero in a C-ordered dense (m, n) matrix.
        self.c_index = rows * self.n + cols
        #: Position of each nonzero in an F-ordered dense (m, n) matrix.
        self.f_index = cols * m + rows
        eq = rows < self.zero
        #: For separate F-ordered blocks A_eq (zero, n) and A_in (nonneg, n).
        self.eq_mask = eq
        self.eq_f_index = cols[eq] * self.zero + rows[eq]
        self.in_f_index = cols[~eq] * self.nonneg + (rows[~eq] - self.zero)

    def dense(self, values: NDArray[np.float64], out: NDArray[np.float64],
              order: str = "C") -> NDArray[np.float64]:
        """Write the nonzeros into a preallocated dense (m, n) matrix of that order."""
        out.ravel(order="K")[self.c_index if order == "C" else self.f_index] = values
        return out

    def dense_of(self, data: ConicData, out: NDArray[np.float64]) -> NDArray[np.float64]:
        """A of ``data`` as a C-ordered dense (m, n) matrix: the compiled problem's kept
        dense copy where it has one, else written into ``out``."""
        return data.dense if data.dense is not None else self.dense(data.A.data, out)

    def blocks(self, values: NDArray[np.float64], eq_out: NDArray[np.float64],
               in_out: NDArray[np.float64]) -> None:
        """Write the nonzeros into F-ordered A_eq and A_in blocks."""
        eq_out.ravel(order="K")[self.eq_f_index] = values[self.eq_mask]
        in_out.ravel(order="K")[self.in_f_index] = values[~self.eq_mask]


def triu_map(P: sp.csc_array) -> tuple[sp.csc_array, NDArray[np.int64]]:
    """The upper triangle of a full symmetric CSC structure, and where its nonzeros come from."""
    cols = np.repeat(np.arange(P.shape[1]), np.diff(P.indptr))
    keep = P.indices <= cols
    index = np.flatnonzero(keep)
    indptr = np.concatenate([[0], np.cumsum(np.bincount(cols[keep], minlength=P.shape[1]))])
    upper = sp.csc_array((P.data[index].copy(), P.indices[index].copy(), indptr), shape=P.shape)
    return upper, index


class DenseP:
    """Index map of the quadratic objective's nonzeros into a dense (n, n) matrix."""

    def __init__(self, data: ConicData) -> None:
        self.n = data.n
        P = data.P
        self.index = np.zeros(0, dtype=np.int64) if P is None else dense_positions(P)

    def write(self, data: ConicData, out: NDArray[np.float64]) -> NDArray[np.float64]:
        """Write P's values into ``out`` (n, n); zeros stay zero (the structure is fixed)."""
        if data.P is not None:
            out.ravel(order="K")[self.index] = data.P.data
        return out
