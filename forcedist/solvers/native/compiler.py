"""The native compiler: a parametrised cvxpy problem in, a parameter-to-data map out.

cvxpy compiles a DPP problem once into a parametrised cone program
(``ParamConeProg``): a sparse tensor that maps the stacked parameter vector p
(with a constant 1) to the nonzeros of the conic data

    minimise  1/2 x'P x + c'x + d   subject to   A x + s = b,  s in K,

with K = {0}^zero x R+^nonneg x SOC(q_1) x ... x SOC(q_k) (Clarabel's form).
:func:`compile_problem` keeps that tensor and what turns the answer back into
the problem's variables and constraints, so that a re-solve needs no cvxpy
call: the parameter vector (:meth:`NativeProblem.parameter_vector`), one sparse
product (:meth:`NativeProblem.data`), a back-end, and index maps
(:meth:`NativeProblem.variable_value`, :meth:`NativeProblem.dual_value`).

The index maps are found once, by *probing* cvxpy's own inversion: an answer
x = (1, 2, ..., n) and y = (1, 2, ..., m) is passed back through the chain's
reductions; each variable's value (each constraint's dual) then reads off the
canonical indices and signs it is made of.  A second, random probe checks
that the inversion is that signed selection and nothing else; a problem
whose inversion is not (none of forcedist's) is refused with
:class:`NotNative`, and its routes go through cvxpy instead.

The compiler knows no stance: it serves any DPP problem (formulations,
tie-breaks, margins, support regions).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import cvxpy.settings as cps
import numpy as np
import scipy.sparse as sp
from cvxpy.lin_ops import lin_op
from cvxpy.reductions.dcp2cone.cone_matrix_stuffing import ParamConeProg
from cvxpy.reductions.solution import Solution as CvxpySolution
from numpy.typing import NDArray

import forcedist.kernel as kernel

log = logging.getLogger(__name__)

__all__ = ["ConicData", "Dims", "NativeProblem", "NotNative", "compile_problem", "dense_positions"]


class NotNative(Exception):
    """The problem cannot be compiled for the native path (its routes use cvxpy)."""


@dataclass(frozen=True)
class Dims:
    """The cone K: ``zero`` equality rows, ``nonneg`` inequality rows, then second-order cones.

    Attributes
    ----------
    zero, nonneg
        Row counts of the zero cone and the non-negative orthant.
    soc
        Dimension of each second-order cone, in row order ({(t, u): ||u|| <= t}).
    """

    zero: int
    nonneg: int
    soc: tuple[int, ...] = ()

    @property
    def rows(self) -> int:
        """Total number of rows m."""
        return self.zero + self.nonneg + sum(self.soc)

    @property
    def linear(self) -> bool:
        """True without second-order cones (an LP or QP)."""
        return not self.soc


#: Problems with at most this many entries in A also keep A dense (products on small
#: matrices cost less dense than through scipy.sparse's dispatch).
DENSE_ENTRIES = 20_000
#: The constant column's source in :meth:`NativeProblem.data_of`'s gather.
_ONE = np.ones(1)


@dataclass
class ConicData:
    """One instance of the conic data (see the module docstring); arrays are reused.

    Attributes
    ----------
    P
        Quadratic objective (n, n) CSC, full symmetric; ``None`` for a linear objective.
    c, offset
        Linear objective and its constant.
    A, b
        Constraint matrix (m, n) CSC and right-hand side (m,).
    dims
        The cone.
    dense
        The same A as a dense C-ordered (m, n) array for small problems
        (:data:`DENSE_ENTRIES`), else ``None``.
    AT
        A's transpose as a CSR array sharing A's data (for A'y), ``None`` when
        ``dense`` is kept.
    dense_P
        The same P as a dense (n, n) array for small problems, else ``None``.
    """

    P: sp.csc_array | None
    c: NDArray[np.float64]
    offset: float
    A: sp.csc_array
    b: NDArray[np.float64]
    dims: Dims
    dense: NDArray[np.float64] | None = None
    AT: sp.csr_array | None = None
    dense_P: NDArray[np.float64] | None = None

    def pmatvec(self, x: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """P x, or ``None`` for a linear objective."""
        if self.dense_P is not None:
            return self.dense_P @ x
        return None if self.P is None else self.P @ x

    def matvec(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """A x."""
        return self.dense @ x if self.dense is not None else self.A @ x

    def rmatvec(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """A' y."""
        if self.dense is not None:
            return y @ self.dense
        assert self.AT is not None
        return self.AT @ y

    @property
    def n(self) -> int:
        """Number of (canonical) variables."""
        return int(self.A.shape[1])

    @property
    def m(self) -> int:
        """Number of rows."""
        return int(self.A.shape[0])

    def objective(self, x: NDArray[np.float64]) -> float:
        """1/2 x'P x + c'x + offset (NaN for an x past 1e100: a diverged back-end's)."""
        if not float(np.abs(x).max(initial=0.0)) < 1e100:
            return math.nan
        value = float(self.c @ x) + self.offset
        Px = self.pmatvec(x)
        if Px is not None:
            value += 0.5 * float(x @ Px)
        return value


def dense_positions(M: sp.csc_array) -> NDArray[np.int64]:
    """Where each nonzero of a CSC matrix goes in its C-ordered dense matrix, flattened."""
    cols = np.repeat(np.arange(M.shape[1]), np.diff(M.indptr))
    return np.asarray(M.indices, dtype=np.int64) * M.shape[1] + cols


class TensorMap:
    """A parameter-to-data tensor (rows, width) applied to parameter vectors.

    cvxpy's tensors for forcedist's problems have at most one nonzero a row (each
    data entry is one parameter entry times a constant, or a constant): the product
    is then a gather and a scale (``coef * vec[col]``), about a microsecond, where
    scipy.sparse's product dispatch costs several.  Any other tensor keeps the
    sparse product.
    """

    def __init__(self, tensor: sp.csr_array) -> None:
        self.tensor = tensor
        rows = int(tensor.shape[0])
        counts = np.diff(tensor.indptr)
        self.gather = bool(counts.max(initial=0) <= 1)
        self.col = np.zeros(rows, dtype=np.intp)
        self.coef = np.zeros(rows)
        if self.gather:
            filled = np.flatnonzero(counts)
            self.col[filled] = tensor.indices[tensor.indptr[filled]]
            self.coef[filled] = tensor.data[tensor.indptr[filled]]

    def apply(self, vec: NDArray[np.float64]) -> NDArray[np.float64]:
        """tensor @ vec for one vector (width,) or a stack of them (width, N)."""
        if not self.gather:
            return np.asarray(self.tensor @ vec)
        if vec.ndim == 1:
            return self.coef * vec[self.col]
        return self.coef[:, None] * vec[self.col]


@dataclass(frozen=True)
class _Selection:
    """A signed selection of a canonical vector: value = sign * vector[index], reshaped."""

    index: NDArray[np.int64]
    sign: NDArray[np.float64]
    shape: tuple[int, ...]
    #: (start, stop) when the selection is vector[start:stop] itself (consecutive
    #: entries, every sign +1, a flat shape), else ``None``
    span: tuple[int, int] | None = None

    def take(self, vector: NDArray[np.float64]) -> NDArray[np.float64]:
        if self.span is not None:
            return vector[self.span[0]: self.span[1]].copy()
        out = self.sign * vector[self.index]
        return out.reshape(self.shape, order="F")


def _probe_selection(values: Any, probe: NDArray[np.float64], shape: tuple[int, ...]
                     ) -> _Selection:
    """Read a signed selection off the values a probe vector (1, 2, ...) produced."""
    flat = np.concatenate([np.ravel(np.asarray(v, dtype=float), order="F")
                           for v in (values if isinstance(values, list) else [values])])
    index = np.rint(np.abs(flat)).astype(np.int64) - 1
    if (np.any(np.abs(np.abs(flat) - (index + 1)) > 1e-9) or np.any(index < 0)
            or np.any(index >= len(probe))):
        raise NotNative("an inversion step is not a signed selection")
    sign = np.sign(flat)
    span = None
    if (len(shape) == 1 and len(index) == shape[0] and (sign > 0).all()
            and (index == np.arange(index[0], index[0] + len(index))).all()):
        span = (int(index[0]), int(index[0]) + len(index))
    return _Selection(index, sign, shape, span)


@dataclass(frozen=True, eq=False)
class GatherPlan:
    """:meth:`NativeProblem.data_of`'s and :meth:`NativeProblem.data`'s compiled gathers
    (``forcedist._kernel.Gather``, their plans checked once): every data entry's source (a
    parameter's C-ordered value or the constant; or the parameter vector's column), its
    coefficient and its target."""

    #: the parameters' ids, in the sources' order (the constant 1 after them)
    ids: list[int]
    from_values: Any
    from_vector: Any
    targets: tuple[NDArray[np.float64], ...]
    #: what each target is: ``A`` (A's nonzeros), ``b``, ``c``, ``offset``, ``dense`` (A
    #: dense), ``P`` (P's nonzeros), ``dense_P``
    roles: tuple[str, ...] = ()


class NativeProblem:
    """A compiled DPP problem: parameter vector -> conic data -> answer (see the module docstring).

    Parameters
    ----------
    problem
        A DPP cvxpy problem whose parameters all have values (the first compile
        needs them; later solves only change them).

    Raises
    ------
    NotNative
        When the problem is not DPP, not a cone program cvxpy can stuff
        (LP, QP, SOCP), or its inversion is not a signed selection.
    """

    dims: Dims
    _A_tensor: Any
    _A_nnz: int
    _A: sp.csc_array
    _b: NDArray[np.float64]
    _b_rows: NDArray[np.int64]
    _q_tensor: Any
    _P_tensor: Any
    _P: sp.csc_array | None
    A_positions: NDArray[np.int64]
    P_positions: NDArray[np.int64] | None
    _A_map: TensorMap
    _q_map: TensorMap
    data_view: ConicData
    _plan_made: bool = False
    _plan: GatherPlan | None = None
    _offset: NDArray[np.float64]

    def __init__(self, problem: cp.Problem) -> None:
        if not problem.is_dpp():
            raise NotNative("the problem is not DPP")
        self.problem = problem
        try:
            _, chain, inverse = problem.get_problem_data(cp.CLARABEL, enforce_dpp=True)
        except Exception as exn:  # cvxpy's own errors: the cvxpy routes will report them
            raise NotNative(f"cvxpy cannot compile it for a cone solver: {exn}") from exn
        pp = problem._cache.param_prog
        if not isinstance(pp, ParamConeProg) or not pp.formatted:
            raise NotNative("no formatted parametrised cone program")
        if pp.lb_tensor is not None or pp.ub_tensor is not None:
            raise NotNative("parametric variable bounds")
        dims = pp.cone_dims
        if dims.exp or dims.psd or dims.p3d or getattr(dims, "pnd", None):
            raise NotNative("cones other than zero, non-negative and second-order")
        self.dims = Dims(int(dims.zero), int(dims.nonneg), tuple(int(q) for q in dims.soc))
        #: Dense batch arrays kept between batches (forcedist.solvers.native.batch)
        self.batch_buffers: dict[str, NDArray[np.float64]] = {}
        self.minimize: bool = isinstance(problem.objective, cp.Minimize)
        self._setup_tensors(pp)
        self._setup_parameters(pp)
        self._setup_maps(problem, chain, list(inverse[:-1]), pp)
        log.debug("compiled %d variables, %d rows (%s) for the native path", self.n,
                  self.dims.rows, self.dims)

    # ----- compile time ------------------------------------------------------
    def _setup_tensors(self, pp: ParamConeProg) -> None:
        # The reduced tensor has a row per entry that any parameter value can make
        # nonzero: one sparsity structure for every stance.
        pp.reduced_A.cache(False)
        index = pp.reduced_A.problem_data_index
        if index is None:
            raise NotNative("cvxpy's reduced tensor has no fixed structure")
        indices, indptr, shape = index
        m, width = int(shape[0]), int(shape[1])
        n = width - 1
        if n != pp.x.size or m != self.dims.rows:
            raise NotNative("unexpected tensor shape")
        self.n: int = n
        self.m: int = m
        nnz = int(indptr[n])
        self._A_tensor = sp.csr_array(pp.reduced_A.reduced_mat)
        self._A_map = TensorMap(self._A_tensor)
        self._A_nnz = nnz
        self._b_rows = np.asarray(indices[nnz:], dtype=np.int64)
        self._A = sp.csc_array((np.zeros(nnz), np.asarray(indices[:nnz], dtype=np.int32),
                                np.asarray(indptr[: n + 1], dtype=np.int32)), shape=(m, n))
        self._b = np.zeros(m)
        q = sp.csr_array(pp.q)
        if q.shape[0] != n + 1:
            raise NotNative("unexpected objective tensor")
        self._q_tensor = q
        self._q_map = TensorMap(q)
        self._P = None
        self._P_map: TensorMap | None = None
        self._P_tensor = None
        if pp.P is not None:
            pp.reduced_P.cache(False)
            pindex = pp.reduced_P.problem_data_index
            if pindex is None:
                raise NotNative("cvxpy's quadratic tensor has no fixed structure")
            pind, pptr, pshape = pindex
            self._P_tensor = sp.csr_array(pp.reduced_P.reduced_mat)
            self._P_map = TensorMap(self._P_tensor)
            self._P = sp.csc_array((np.zeros(len(pind)), np.asarray(pind, dtype=np.int32),
                                    np.asarray(pptr, dtype=np.int32)), shape=pshape)
        self.data_view = ConicData(self._P, np.zeros(n), 0.0, self._A, self._b, self.dims)
        #: Where A's (and P's) nonzeros go in the dense matrices (the kept dense copies,
        #: the dense data of a batch)
        self.A_positions = dense_positions(self._A)
        self.P_positions = None if self._P is None else dense_positions(self._P)
        self._P_dense: NDArray[np.float64] | None = None
        if self._P is not None and n * n <= DENSE_ENTRIES:
            self._P_dense = np.zeros((n, n))
            self.data_view.dense_P = self._P_dense
        if m * n <= DENSE_ENTRIES:
            self._dense: NDArray[np.float64] | None = np.zeros((m, n))
            self.data_view.dense = self._dense
        else:
            self._dense = None
            self.data_view.AT = sp.csr_array((self._A.data, self._A.indices, self._A.indptr),
                                             shape=(n, m))

    def _setup_parameters(self, pp: ParamConeProg) -> None:
        self.width = int(pp.total_param_size) + 1
        self.constant_column: int | None = None
        #: (parameter, first column, size) of each parameter in the parameter vector.
        self.columns: list[tuple[cp.Parameter, int, int]] = []
        for pid, col in pp.param_id_to_col.items():
            if pid == lin_op.CONSTANT_ID:
                self.constant_column = int(col)
            else:
                self.columns.append((pp.id_to_param[pid], int(col),
                                     int(pp.param_id_to_size[pid])))
        self.slots = {param.id: (col, size) for param, col, size in self.columns}

    def _setup_maps(self, problem: cp.Problem, chain: Any, inverse: list[Any],
                    pp: ParamConeProg) -> None:
        reductions = chain.reductions[:-1]
        if len(reductions) != len(inverse):
            raise NotNative("unexpected solving chain")

        def invert(x: NDArray[np.float64], y: NDArray[np.float64]) -> CvxpySolution:
            duals: dict[int, Any] = {}
            offset = 0
            for con in pp.constraints:
                duals[con.id] = y[offset: offset + con.size]
                offset += con.size
            solution = CvxpySolution(cps.OPTIMAL, 0.0, {pp.x.id: x}, duals, {})
            for reduction, data in reversed(list(zip(reductions, inverse, strict=True))):
                solution = reduction.invert(solution, data)
            return solution

        px, py = np.arange(1.0, self.n + 1), np.arange(1.0, self.m + 1)
        first = invert(px, py)
        self.variables: dict[int, _Selection] = {}
        for var in problem.variables():
            if var.id not in first.primal_vars:
                raise NotNative(f"variable {var.name()} is not in the canonical answer")
            self.variables[var.id] = _probe_selection(first.primal_vars[var.id], px, var.shape)
        self.duals: dict[int, _Selection] = {}
        for con in problem.constraints:
            if con.id in first.dual_vars:
                self.duals[con.id] = _probe_selection(first.dual_vars[con.id], py, (-1,))
        # a second, random probe: the inversion must be exactly these signed selections
        rng = np.random.default_rng(0)
        rx, ry = rng.normal(size=self.n), rng.normal(size=self.m)
        second = invert(rx, ry)
        for var in problem.variables():
            got = np.ravel(np.asarray(second.primal_vars[var.id], dtype=float), order="F")
            if not np.allclose(got, np.ravel(self.variables[var.id].take(rx), order="F")):
                raise NotNative(f"variable {var.name()} is not a selection of x")
        for con in problem.constraints:
            if con.id in self.duals:
                value = second.dual_vars[con.id]
                parts = value if isinstance(value, list) else [value]
                got = np.concatenate([np.ravel(np.asarray(v, dtype=float), order="F")
                                      for v in parts])
                if not np.allclose(got, self.duals[con.id].take(ry).ravel()):
                    raise NotNative("a dual is not a selection of y")
        self._constraints = {con.id: con for con in problem.constraints}
        self._variables = {var.id: var for var in problem.variables()}

    # ----- per solve -------------------------------------------------------------
    def parameter_vector(self, out: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """The parameter vector from the cvxpy parameters' current values."""
        vec = np.zeros(self.width) if out is None else out
        if self.constant_column is not None:
            vec[self.constant_column] = 1.0
        for param, col, size in self.columns:
            value = param.value
            if value is None:
                raise ValueError(f"parameter {param.name()} has no value")
            vec[col: col + size] = np.ravel(value, order="F")
        return vec

    def new_parameter_vector(self) -> NDArray[np.float64]:
        """A zero parameter vector with the constant column set (fill the slots yourself)."""
        vec = np.zeros(self.width)
        if self.constant_column is not None:
            vec[self.constant_column] = 1.0
        return vec

    def slot(self, vec: NDArray[np.float64], param: cp.Parameter) -> NDArray[np.float64]:
        """A writable view of ``param``'s values inside ``vec``, in the parameter's shape.

        cvxpy stacks a parameter column-major: the view is the transposed C-ordered
        block, so ``slot(vec, p)[...] = value`` writes the value in place.
        """
        col, size = self.slots[param.id]
        block = vec[col: col + size]
        shape = param.shape
        if len(shape) == 2:
            return block.reshape(shape[1], shape[0]).T
        return block.reshape(shape) if shape else block

    def data(self, vec: NDArray[np.float64]) -> ConicData:
        """The conic data for a parameter vector (written into kept arrays; one map each,
        or one compiled gather from the vector where the kernel is built)."""
        plan = self.gather_plan() if kernel.compiled is not None else None
        if plan is not None:
            try:
                plan.from_vector((vec,), plan.targets)
            except (TypeError, ValueError, BufferError):  # not a float64 vector of width
                pass
            else:
                view = self.data_view
                view.offset = float(self._offset[0])
                return view
        flat = self._A_map.apply(vec)
        np.negative(flat[: self._A_nnz], out=self._A.data)
        if self._dense is not None:
            self._dense.ravel()[self.A_positions] = self._A.data
        self._b[self._b_rows] = flat[self._A_nnz:]
        cd = self._q_map.apply(vec)
        view = self.data_view
        view.c[...] = cd[:-1]  # in place, as A and b (and data_of's gather)
        view.offset = float(cd[-1])
        if self._P is not None and self._P_map is not None:
            self._P.data[:] = self._P_map.apply(vec)
            if self._P_dense is not None and self.P_positions is not None:
                self._P_dense.ravel()[self.P_positions] = self._P.data
        return view

    def data_of(self, values: dict[int, Any]) -> ConicData | None:
        """:meth:`data` of the vector of ``values`` (parameter id -> value), straight from
        the values' arrays in one compiled gather (:mod:`forcedist.kernel`); ``None`` where
        that cannot be (no kernel, a map that is not a gather, a value that is not a
        float64 array of its parameter's size): the caller then fills the vector."""
        plan = self.gather_plan() if kernel.compiled is not None else None
        if plan is None:
            return None
        try:
            plan.from_values(self.sources(values), plan.targets)
        except (TypeError, ValueError, BufferError, KeyError):
            return None
        return self.gathered()

    def sources(self, values: dict[int, Any]) -> tuple[Any, ...]:
        """The gather's sources (:meth:`gather_plan`): the parameters' values, then 1."""
        plan = self._plan
        assert plan is not None
        return tuple([values[pid] for pid in plan.ids]) + (_ONE,)

    def batch_sources(self, values: dict[int, NDArray[np.float64]], count: int
                      ) -> tuple[NDArray[np.float64], ...] | None:
        """:meth:`sources` of ``count`` instances, N rows each (``lp_gathered``'s): every
        parameter's (N, *shape) values, each instance's C-ordered, then N ones; ``None``
        without a gather plan.  The gather then reads no (N, width) parameter vectors
        (1.4 us a stance to make)."""
        plan = self.gather_plan() if kernel.compiled is not None else None
        if plan is None:
            return None
        rows = [np.ascontiguousarray(values[pid], dtype=float).reshape(count, -1)
                for pid in plan.ids]
        return (*rows, np.ones(count))

    def gathered(self) -> ConicData:
        """:attr:`data_view` after a gather into its arrays (the offset read out)."""
        view = self.data_view
        view.offset = float(self._offset[0])
        return view

    def gather_plan(self) -> GatherPlan | None:
        """:meth:`data_of`'s plan (made at the first call): every data entry's source, a
        parameter's C-ordered value or the constant, its coefficient and its target."""
        if self._plan_made:
            return self._plan
        self._plan_made = True
        maps = [self._A_map, self._q_map] + ([self._P_map] if self._P_map is not None else [])
        if not all(m.gather for m in maps):
            return None
        ids = [param.id for param, _, _ in self.columns]
        constant = len(ids)
        # vector column -> (source, C-ordered index): cvxpy stacks a parameter column-major
        source = np.full(self.width, constant, dtype=np.int64)
        index = np.zeros(self.width, dtype=np.int64)
        for k, (param, col, size) in enumerate(self.columns):
            f = np.arange(size)
            source[col: col + size] = k
            if len(param.shape) == 2:
                r, c = param.shape
                index[col: col + size] = (f % r) * c + f // r
            else:
                index[col: col + size] = f
        if self.constant_column is not None:
            source[self.constant_column], index[self.constant_column] = constant, 0
        self._offset = np.zeros(1)
        view = self.data_view
        targets: list[NDArray[np.float64]] = [self._A.data, self._b, view.c, self._offset]
        roles = ["A", "b", "c", "offset"]
        if self._dense is not None:
            targets.append(self._dense)
            roles.append("dense")
        if self._P is not None:
            targets.append(self._P.data)
            roles.append("P")
            if self._P_dense is not None:
                targets.append(self._P_dense)
                roles.append("dense_P")
        parts: list[tuple[TensorMap, float, int, NDArray[np.int64], NDArray[np.int64]]] = []
        nnz, m_b = self._A_nnz, len(self._b_rows)
        A, q = self._A_map, self._q_map
        parts.append((A, -1.0, 0, np.arange(nnz), np.arange(nnz)))
        parts.append((A, 1.0, 1, np.arange(nnz, nnz + m_b), self._b_rows))
        parts.append((q, 1.0, 2, np.arange(self.n), np.arange(self.n)))
        parts.append((q, 1.0, 3, np.array([self.n]), np.array([0])))
        if self._dense is not None:
            parts.append((A, -1.0, 4, np.arange(nnz), self.A_positions))
        if self._P is not None and self._P_map is not None:
            at = 5 if self._dense is not None else 4
            count = len(self._P.data)
            parts.append((self._P_map, 1.0, at, np.arange(count), np.arange(count)))
            if self._P_dense is not None and self.P_positions is not None:
                parts.append((self._P_map, 1.0, at + 1, np.arange(count), self.P_positions))
        rows = np.concatenate([np.column_stack([source[m.col[k]], index[m.col[k]],
                                                np.full(len(k), t, dtype=np.int64), dst])
                               for m, _, t, k, dst in parts]).astype(np.int64)
        # the same plan from the parameter vector itself (data(vec)): one source, its columns
        vector_rows = np.ascontiguousarray(np.column_stack([
            np.zeros(len(rows), dtype=np.int64),
            np.concatenate([m.col[k] for m, _, _, k, _ in parts]).astype(np.int64),
            rows[:, 2], rows[:, 3]]))
        coef = np.concatenate([sign * m.coef[k] for m, sign, _, k, _ in parts])
        sizes = [size for _, _, size in self.columns] + [1]
        counts = [t.size for t in targets]
        compiled = kernel.compiled
        assert compiled is not None
        self._plan = GatherPlan(ids, compiled.Gather(sizes, np.ascontiguousarray(rows), coef,
                                                     counts),
                                compiled.Gather([self.width], vector_rows, coef, counts),
                                tuple(targets), tuple(roles))
        return self._plan

    def data_batch(self, vecs: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """Conic data of many parameter vectors (width, N) at once: (A values, b, c, offset, P).

        A values are (nnz, N) in the structure of :attr:`data_view`'s A; P values
        are (nnz_P, N) or an empty array for a linear objective.
        """
        flat = self._A_map.apply(vecs)
        A_values = -flat[: self._A_nnz]
        b = np.zeros((self.m, vecs.shape[1]))
        b[self._b_rows] = flat[self._A_nnz:]
        cd = self._q_map.apply(vecs)
        P_values = (self._P_map.apply(vecs) if self._P_map is not None
                    else np.zeros((0, vecs.shape[1])))
        return A_values, b, cd[:-1], cd[-1], P_values

    def objective_value(self, data: ConicData, x: NDArray[np.float64]) -> float:
        """The problem's objective (its own sense: a maximum is positive) at canonical x."""
        value = data.objective(x)
        return value if self.minimize else -value

    def variable_value(self, var: cp.Variable, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """A variable's value in the canonical answer x (its own shape)."""
        return self.variables[var.id].take(x)

    def dual_value(self, con: cp.Constraint, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """A constraint's dual value in the canonical dual y, as cvxpy reports it (flat)."""
        return self.duals[con.id].take(y)

    def write_back(self, x: NDArray[np.float64] | None, y: NDArray[np.float64] | None,
                   status: str, value: float | None) -> None:
        """Fill the cvxpy problem's variables, duals, status and value, as ``problem.solve`` would.

        ``x`` or ``y`` ``None`` clears them (no answer).
        """
        for vid, var in self._variables.items():
            if x is None:
                var.save_value(None)
            else:
                var.save_value(self.variables[vid].take(x))
        for cid, con in self._constraints.items():
            if cid not in self.duals:
                continue
            if y is None:  # SOC.save_dual_value cannot take None: clear its parts
                for dual_var in con.dual_variables:
                    dual_var.save_value(None)
            else:
                dual = self.duals[cid].take(y)
                con.save_dual_value(dual.reshape(con.shape, order="F")
                                    if not isinstance(con, cp.constraints.SOC) else dual)
        problem: Any = self.problem
        problem._status = status
        problem._value = value


def compile_problem(problem: cp.Problem) -> NativeProblem:
    """Compile ``problem`` for the native path (see :class:`NativeProblem`)."""
    return NativeProblem(problem)
