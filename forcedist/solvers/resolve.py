"""A faster re-solve of a compiled DPP problem through cvxpy's conic interfaces.

``problem.solve`` on a DPP problem it has compiled before skips the reduction
chain, but still rebuilds the solver's data from the cached parameter tensors
with about fifteen scipy sparse constructors
(``ParamConeProg.apply_parameters``), which costs more than Clarabel's own
solve on forcedist's small problems.  :func:`solve_problem` does what cvxpy's
cached path does with the sparsity structure kept from the first solve: the
parameter vector times the same reduced tensor gives the new nonzeros, written
into a kept :class:`scipy.sparse.csc_array`; then cvxpy's own
``SolvingChain.solve_via_data`` and ``Problem.unpack_results`` run the solver
and fill the variables, the constraints' dual values, the status and the
solver statistics, exactly as ``problem.solve`` would.

The fast path is set up after a first, ordinary ``problem.solve``, and only
when the chain ends in an interface that uses :class:`ConicSolver`'s own
``apply`` (Clarabel does) and the data it would compute for the first solve's
parameter values equal, bit for bit, what cvxpy computed; any other case
(another interface, cvxpy-level keywords such as ``ignore_dpp``, a changed
cvxpy cache, a parameter without a value) goes through ``problem.solve``.
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import cvxpy.settings as cps
import numpy as np
import scipy.sparse as sp
from cvxpy.lin_ops import lin_op
from cvxpy.reductions.dcp2cone.cone_matrix_stuffing import ParamConeProg
from cvxpy.reductions.solvers.conic_solvers.conic_solver import ConicSolver
from cvxpy.reductions.solvers.solver_inverse_data import SolverInverseData
from cvxpy.reductions.solvers.solving_chain import SolvingChain
from numpy.typing import NDArray

__all__ = ["CVXPY_KEYWORDS", "FAST_PATH", "clear", "solve_problem", "uses_fast_path"]

#: Set to False to send every solve through ``problem.solve`` (for comparisons).
FAST_PATH = True

#: ``problem.solve`` keywords that are cvxpy's, not the back-end's: any of them
#: sends the solve through ``problem.solve``.
CVXPY_KEYWORDS = frozenset({
    "method", "solver_path", "warm_start", "verbose", "solver_verbose", "bibtex", "gp", "qcp",
    "requires_grad", "enforce_dpp", "ignore_dpp", "canon_backend", "nlp", "use_quad_obj",
})


@dataclass
class _Compiled:
    """What a re-solve of one problem needs, kept from its first solve.

    Attributes
    ----------
    solver
        cvxpy's solver name, as in the problem's cache key.
    chain, param_prog, inverse_data
        cvxpy's solving chain, formatted parametrised cone program and the
        reductions' inverse data (all but the solver's), as cvxpy caches them.
    parameters
        The problem's own parameters (each must have a value).
    columns
        (parameter of ``param_prog``, first column, size) for the parameter vector.
    constant_column
        Column of the constant 1 in the parameter vector (``None`` when absent).
    width
        Length of the parameter vector.
    A_tensor
        The reduced tensor whose product with the parameter vector gives the
        nonzeros of [A b] in CSC order.
    A_nnz
        How many of those nonzeros belong to A (the rest are b's).
    A
        The solver's -A, with the structure kept; its ``data`` is overwritten.
    b_rows
        Rows of b's nonzeros.
    q_tensor
        The objective tensor (CSR), whose product with the parameter vector gives
        [c d]; each of its rows has at most two nonzeros, so a dense product
        rounds as cvxpy's sparse one does.
    P_tensor, P_index
        The reduced quadratic-objective tensor and (indices, indptr, shape) of P,
        ``None`` for a linear objective.
    inverse_template
        The solver's inverse data but the objective offset.
    """

    solver: str
    chain: SolvingChain
    param_prog: ParamConeProg
    inverse_data: list[Any]
    parameters: list[cp.Parameter]
    columns: list[tuple[cp.Parameter, int, int]]
    constant_column: int | None
    width: int
    A_tensor: Any
    A_nnz: int
    A: sp.csc_array
    b_rows: NDArray[np.int64]
    q_tensor: Any
    P_tensor: Any
    P_index: tuple[Any, Any, tuple[int, int]] | None
    inverse_template: dict[str, Any]


#: Per problem: the solver name last tried and its kept data (``None``: does not qualify).
_COMPILED: weakref.WeakKeyDictionary[cp.Problem, tuple[str, _Compiled | None]] = (
    weakref.WeakKeyDictionary())


def clear() -> None:
    """Forget every problem's kept data (the next solve of each goes through cvxpy)."""
    _COMPILED.clear()


def uses_fast_path(problem: cp.Problem) -> bool:
    """True when the next re-solve of ``problem`` can take the fast path."""
    entry = _COMPILED.get(problem)
    return entry is not None and entry[1] is not None


def solve_problem(problem: cp.Problem, solver: str, settings: dict[str, Any]) -> None:
    """``problem.solve(solver=solver, **settings)``, faster on a re-solve where it can be.

    Parameters
    ----------
    problem
        A cvxpy problem with every parameter set.
    solver
        cvxpy's solver name (``"CLARABEL"``).
    settings
        Back-end options, passed to the solver as ``problem.solve`` would.

    Raises
    ------
    Whatever ``problem.solve`` raises (cvxpy's ``SolverError`` when the back-end
    fails, ``ParameterError`` for a parameter without a value ...).
    """
    name = solver.upper()
    if not FAST_PATH or CVXPY_KEYWORDS.intersection(settings):
        problem.solve(solver=solver, **settings)
        return
    entry = _COMPILED.get(problem)
    if entry is not None and entry[1] is not None and _current(problem, entry[1], name):
        _resolve(problem, entry[1], settings)
        return
    problem.solve(solver=solver, **settings)
    if entry is None or entry[0] != name or entry[1] is not None:
        # a first solve, or cvxpy compiled the problem anew: keep what it made now
        # (a problem known not to qualify for this solver is not tried again)
        _COMPILED[problem] = (name, _compile(problem, name))


def _current(problem: cp.Problem, compiled: _Compiled, name: str) -> bool:
    """True when cvxpy's cache still holds what ``compiled`` was made from."""
    cache = problem._cache
    return (compiled.solver == name and cache.key == (name, False, False, None)
            and cache.param_prog is compiled.param_prog
            and cache.solving_chain is compiled.chain
            and all(p.value is not None for p in compiled.parameters))


def _parameter_vector(compiled: _Compiled) -> NDArray[np.float64]:
    """``canonInterface.get_parameter_vector`` for ``compiled``'s parameters."""
    vec = np.zeros(compiled.width)
    if compiled.constant_column is not None:
        vec[compiled.constant_column] = 1.0
    for param, col, size in compiled.columns:
        vec[col:col + size] = np.asarray(param.value).flatten(order="F")
    return vec


def _data(compiled: _Compiled) -> tuple[dict[str, Any], Any]:
    """The solver data and objective offset, as ``ConicSolver.apply`` computes them."""
    pp = compiled.param_prog
    vec = _parameter_vector(compiled)
    flat = compiled.A_tensor @ vec
    A = compiled.A
    np.negative(flat[:compiled.A_nnz], out=A.data)
    b = np.zeros(A.shape[0])
    b[compiled.b_rows] = flat[compiled.A_nnz:]
    cd = compiled.q_tensor @ vec
    data: dict[str, Any] = {
        cps.PARAM_PROB: pp, ConicSolver.DIMS: pp.cone_dims, cps.C: cd[:-1],
        cps.A: A, cps.B: b, cps.LOWER_BOUNDS: pp.lower_bounds,
        cps.UPPER_BOUNDS: pp.upper_bounds,
    }
    if compiled.P_tensor is not None and compiled.P_index is not None:
        indices, indptr, shape = compiled.P_index
        data[cps.P] = sp.csc_array((compiled.P_tensor @ vec, indices, indptr), shape=shape)
    return data, np.squeeze(cd[-1:])


def _resolve(problem: cp.Problem, compiled: _Compiled, settings: dict[str, Any]) -> None:
    """cvxpy's cached re-solve (``Problem._solve``) with the data step above."""
    start = time.time()
    chain = compiled.chain
    for reduction in chain.reductions:
        reduction.update_parameters(problem)
    data, offset = _data(compiled)
    inverse = dict(compiled.inverse_template)
    inverse[cps.OFFSET] = offset
    opts = dict(settings)
    inverse_data = [*compiled.inverse_data, SolverInverseData(inverse, chain.solver, opts)]
    problem._compilation_time = time.time() - start
    start = time.time()
    solution = chain.solve_via_data(problem, data, True, False, opts)
    problem._solve_time = time.time() - start
    problem.unpack_results(solution, chain, inverse_data)


def _compile(problem: cp.Problem, name: str) -> _Compiled | None:
    """Keep what a re-solve needs from cvxpy's cache, or ``None`` when it does not qualify.

    It qualifies when the chain ends in an interface with :class:`ConicSolver`'s
    own ``apply``, the program has no parametric variable bounds, and the data
    computed here for the current parameter values equal cvxpy's exactly.
    """
    cache = problem._cache
    chain, pp = cache.solving_chain, cache.param_prog
    if (cache.key != (name, False, False, None) or chain is None
            or not isinstance(pp, ParamConeProg) or not pp.formatted
            or cache.inverse_data is None):
        return None
    solver = chain.solver
    kind = type(solver)
    if (not isinstance(solver, ConicSolver) or kind.apply is not ConicSolver.apply
            or kind._prepare_data_and_inv_data is not ConicSolver._prepare_data_and_inv_data
            or pp.lb_tensor is not None or pp.ub_tensor is not None
            or pp.total_param_size == 0 or pp.reduced_A.mapping_nonzero is not None
            or pp.reduced_A.problem_data_index is None):
        return None
    try:
        return _build(problem, name, chain, pp, list(cache.inverse_data))
    except Exception:  # anything unexpected in cvxpy's internals: the ordinary path
        return None


def _build(problem: cp.Problem, name: str, chain: SolvingChain, pp: ParamConeProg,
           inverse_data: list[Any]) -> _Compiled | None:
    index: Any = pp.reduced_A.problem_data_index
    indices, indptr, shape = index
    m, width = int(shape[0]), int(shape[1])
    n = width - 1
    if n != pp.x.size or not _canonical(indices, indptr):
        return None
    q_tensor = sp.csr_array(pp.q)
    if q_tensor.shape != ((n + 1), pp.total_param_size + 1) or (
            np.diff(q_tensor.indptr).max(initial=0) > 2):
        return None
    A_nnz = int(indptr[n])
    A = sp.csc_array((np.zeros(A_nnz), np.array(indices[:A_nnz]), np.array(indptr[:n + 1])),
                     shape=(m, n))
    P_tensor, P_index = None, None
    if pp.P is not None:
        pp.reduced_P.cache(False)
        if pp.reduced_P.problem_data_index is None or pp.reduced_P.mapping_nonzero is not None:
            return None
        P_tensor, P_index = pp.reduced_P.reduced_mat, pp.reduced_P.problem_data_index
    columns, constant = [], None
    for pid, col in pp.param_id_to_col.items():
        if pid == lin_op.CONSTANT_ID:
            constant = int(col)
        else:
            columns.append((pp.id_to_param[pid], int(col), int(pp.param_id_to_size[pid])))
    compiled = _Compiled(
        name, chain, pp, inverse_data, list(problem.parameters()), columns, constant,
        pp.total_param_size + 1, pp.reduced_A.reduced_mat, A_nnz, A,
        np.array(indices[A_nnz:], dtype=np.int64), q_tensor, P_tensor, P_index, {})
    reference, reference_inverse = chain.solver.apply(pp)
    data, offset = _data(compiled)
    if not _same_data(data, offset, reference, reference_inverse[cps.OFFSET]):
        return None
    compiled.inverse_template = {k: v for k, v in reference_inverse.items() if k != cps.OFFSET}
    return compiled


def _canonical(indices: NDArray[Any], indptr: NDArray[Any]) -> bool:
    """True when no column of a CSC structure repeats a row (so b's rows are unique)."""
    return all(len(np.unique(indices[indptr[j]:indptr[j + 1]])) == indptr[j + 1] - indptr[j]
               for j in range(len(indptr) - 1))


def _same_data(data: dict[str, Any], offset: Any, reference: dict[str, Any],
               reference_offset: Any) -> bool:
    """True when two sets of solver data agree exactly (values, structure, dtypes)."""
    if set(data) != set(reference) or not _equal(offset, reference_offset):
        return False
    for key, value in data.items():
        other: Any = reference[key]
        if key in (cps.PARAM_PROB, ConicSolver.DIMS, cps.LOWER_BOUNDS, cps.UPPER_BOUNDS):
            if value is not other:
                return False
        elif isinstance(value, sp.csc_array):
            if not (isinstance(other, sp.csc_array) and value.shape == other.shape
                    and all(_equal(getattr(value, part), getattr(other, part))
                            for part in ("data", "indices", "indptr"))):
                return False
        elif not _equal(value, other):
            return False
    return True


def _equal(a: Any, b: Any) -> bool:
    """Exact equality of two arrays, signs of zeros included."""
    a, b = np.asarray(a), np.asarray(b)
    return bool(a.shape == b.shape and a.dtype.kind == b.dtype.kind
                and np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b)))
