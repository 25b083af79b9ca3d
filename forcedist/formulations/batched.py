"""A batch of stances through one program, on shared working sets.

The engine is :mod:`forcedist.solvers.native.batch`.

:func:`solve_program_batch` solves one program (a formulation's main problem,
or its tie-break) for every stance of a batch: the stances' parameter vectors
at once, the dense data at once, then, in the batch's order: *solve one
stance on the back-end (a seed), then the stances after it on the seed's
working set, in one batched KKT solve per window of 1, 2, 4, 8... stances,
until one fails its certificate*; that one seeds the next run.  Consecutive
instants of a walk share working sets for tens of stances (measured: runs of
about 64 on the ASV's walk sampled every 2 ms), so most stances cost a share of
a batched linear solve; a stance whose certificate fails is solved on the
back-end, as it would be alone.  Every returned answer carries forcedist's
certificate.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from forcedist.formulations.program import Program
from forcedist.solvers import get_route
from forcedist.solvers.native.batch import BatchData, batch_data, solve_on_working_set, working_set
from forcedist.solvers.profiles import settings_for


@dataclass
class BatchAnswer:
    """Canonical answers of a program for a batch: x (N, n), which are certified, by what."""

    x: NDArray[np.float64]
    done: NDArray[np.bool_]
    seed: NDArray[np.int64]
    objective: NDArray[np.float64]
    data: BatchData


def _rows_of(data: BatchData, rows: NDArray[np.int64]) -> BatchData:
    return BatchData(data.A[rows], data.b[rows], data.c[rows], data.offset[rows],
                     None if data.P is None else data.P[rows], data.dims)


def parameter_vectors(program: Program, values: dict[int, NDArray[np.float64]],
                      count: int) -> NDArray[np.float64]:
    """(N, width) parameter vectors of a compiled program from per-stance values (N, *shape).

    cvxpy stacks each parameter column-major: a value (N, r, c) goes in as its
    per-stance transpose, flattened.
    """
    entry = program.compiled
    assert entry is not None
    native = entry.native
    vectors = np.zeros((count, native.width))
    if native.constant_column is not None:
        vectors[:, native.constant_column] = 1.0
    for param, col, size in native.columns:
        value = np.asarray(values[param.id], dtype=float)
        if value.ndim == 3:
            value = np.transpose(value, (0, 2, 1))
        vectors[:, col:col + size] = value.reshape(count, size)
    return vectors


#: After this many seeds, the batch goes on only if each seed's working set solved at least
#: :data:`MIN_SHARED` other stances on average: a seed costs a simplex solve (about twice
#: the default route's), a failed window a KKT solve.  Consecutive instants of a walk
#: share tens; independently perturbed stances share none (286 distinct optimal vertices
#: among 300 perturbed six-contact stances), and the one-by-one default route is 4.5x
#: faster for them.  Three seeds decide it: on 699 instants of a rough-terrain walk, 418
#: were solved on shared working sets with three as with eight, and solve_many on the
#: bench's 60 perturbed stances went from 213 to 158 us a stance (measured).
PROBE_SEEDS = 3
MIN_SHARED = 2


def solve_program_batch(program: Program, values: dict[int, NDArray[np.float64]],
                        set_row: Any, route: str, problem_class: str, profile: str,
                        count: int) -> BatchAnswer | None:
    """Solve ``program`` for ``count`` stances (see the module docstring).

    Parameters
    ----------
    values
        Parameter id -> (N, *shape) values of every stance.
    set_row
        ``set_row(i)`` puts stance i's values into the program's value dict (for the
        stances solved on the back-end).
    route
        A native route taking ``problem_class``.

    Returns ``None`` when the program has no native form or its cone is not linear.
    """
    info = get_route(route)
    entry = program.compiled
    if entry is None or not info.native or not entry.native.dims.linear:
        return None
    native = entry.native
    _, gates = settings_for(info.profile_key, profile, {})
    tol = gates["certificate_tol"]
    data = batch_data(native, parameter_vectors(program, values, count))
    x = np.full((count, native.n), np.nan)
    done = np.zeros(count, dtype=bool)
    seed = np.full(count, -1, dtype=np.int64)
    position = seeds = shared = 0
    while position < count:
        if seeds >= PROBE_SEEDS and shared < MIN_SHARED * seeds:
            break  # the stances share too few working sets: the rest go one by one
        first = position
        seeds += 1
        set_row(first)
        run = program.solve(route, problem_class, profile)
        position += 1
        if run.status != "optimal" or not run.native or run._x is None or run._y is None:
            continue  # this stance goes one by one; the next one seeds
        x[first], done[first], seed[first] = run._x, True, first
        assert run._data is not None
        rows = working_set(run._data, run._x, run._y)
        if rows is None:
            continue
        window = 1
        while position < count:  # the following stances, in growing windows, until one fails
            chunk = np.arange(position, min(position + window, count))
            xs, _, ok = solve_on_working_set(_rows_of(data, chunk), rows, tol)
            if not ok.any():
                break
            stop = int(np.argmin(ok)) if not ok.all() else len(ok)
            x[chunk[:stop]] = xs[:stop]
            done[chunk[:stop]] = True
            seed[chunk[:stop]] = first
            position += stop
            shared += stop
            if stop < len(ok):
                break
            window *= 2
    linear = np.einsum("bn,bn->b", data.c, np.where(done[:, None], x, 0.0)) + data.offset
    if data.P is not None:
        x0 = np.where(done[:, None], x, 0.0)
        linear += 0.5 * np.einsum("bi,bij,bj->b", x0, data.P, x0)
    objective = np.where(done, linear if native.minimize else -linear, np.nan)
    return BatchAnswer(x, done, seed, objective, data)
