"""A batch of stances through one program: data for all at once, the back-end per stance.

The engine is :mod:`forcedist.solvers.native.batch`.

:func:`solve_program_batch` solves one program (a formulation's main problem,
or its tie-break) for every stance of a batch: the stances' parameter vectors
at once, then each stance's data from its vector and the default route's kept
session on it, one stance after another (a back-end with a batch call, forcedist's
own simplex, and DAQP through its C entry point, take the whole dense batch in one
call), and forcedist's certificate over the
whole batch at once (:func:`forcedist.solvers.native.batch.certify_batch`).
An answer that fails the certificate is certified another way where it can be,
as it would be alone (:func:`forcedist.solvers.native.rescue`: the polished dual,
the working set's refinement).  A stance the back-end does not call optimal, or
whose answer still fails, is left to the one-by-one path, which solves it as it
would be alone (confirmation, the reliable route).

An earlier version shared working sets between consecutive stances (a seed
solved by the simplex, the following stances by batched KKT solves on its
working set until one failed).  It was slower than this direct loop on every
batch measured: 99-113 against 64-65 us a stance on 1,551 instants of a
rough-terrain walk sampled every 2 ms (79 % of them shared a working set),
116-121 against 56-68 on one sampled every 10 ms, and 320 against 184 on 60
independently perturbed stances (which share none): each break of a run cost
a simplex solve.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from forcedist.formulations.program import Program, route_settings
from forcedist.solvers import get_route
from forcedist.solvers.native import rescue
from forcedist.solvers.native.batch import (
    BatchCertificate,
    BatchData,
    batch_data,
    certificate_from,
    certify_batch,
)


@dataclass
class BatchAnswer:
    """Canonical answers of a program for a batch: x (N, n) and which are certified."""

    x: NDArray[np.float64]
    done: NDArray[np.bool_]
    objective: NDArray[np.float64]
    data: BatchData
    certificate: BatchCertificate
    #: Where each certified answer's dual came from (``duals``, ``polish``, ``working set``).
    by: NDArray[np.object_]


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


def solve_program_batch(program: Program, values: dict[int, NDArray[np.float64]],
                        route: str, problem_class: str, profile: str, count: int
                        ) -> BatchAnswer | None:
    """Solve ``program`` for ``count`` stances on ``route`` (see the module docstring).

    Parameters
    ----------
    values
        Parameter id -> (N, *shape) values of every stance.
    route
        A native route taking ``problem_class``.

    Returns ``None`` when the program has no native form or the route is not
    native, installed and capable.
    """
    info = get_route(route)
    if not info.native or problem_class not in info.classes or not info.installed:
        return None
    entry = program.compiled
    if entry is None:
        return None
    native = entry.native
    made: list[NDArray[np.float64]] = []

    def vectors() -> NDArray[np.float64]:
        """The (N, width) parameter vectors, made when a path needs them."""
        if not made:
            made.append(parameter_vectors(program, values, count))
        return made[0]

    key, options, tol = route_settings(route, profile, {})
    m, n = native.m, native.n
    x, y = np.full((count, n), np.nan), np.zeros((count, m))
    claimed = np.zeros(count, dtype=bool)
    data: BatchData | None = None
    certificate: BatchCertificate | None = None
    try:
        first = (None if key in entry.sessions else native.data(
            parameter_vectors(program, {pid: v[:1] for pid, v in values.items()}, 1)[0]))
        session = entry.session(key, first, options)
        gathered = getattr(session, "solve_gathered", None)
        sources = (native.batch_sources(values, count)
                   if gathered is not None and native.dims.linear else None)
        got = (gathered(native, sources) if gathered is not None and sources is not None
               else None)
        if got is not None:  # forcedist's simplex: made, solved and certified in one call
            claimed, y = got.claimed, got.y
            x = np.where(claimed[:, None], got.x, np.nan)
            data = BatchData(None, got.b, got.c, got.offset, None, native.dims)
            certificate = certificate_from(got.certificate, got.offset, tol)
        else:
            data = batch_data(native, vectors())
            assert data.A is not None
            whole = (session.solve_batch(data.A, data.b, data.c, data.P) if data.dims.linear
                     else None)
            if whole is not None:  # the back-end's batch call (DAQP's C)
                claimed, x, y = whole
                x = np.where(claimed[:, None], x, np.nan)
            else:
                for i in range(count):
                    answer = session.solve(native.data(vectors()[i]))
                    if (answer.status == "optimal" and answer.x is not None
                            and answer.y is not None):
                        x[i], y[i], claimed[i] = answer.x, answer.y, True
    except Exception:  # a back-end's own error: the one-by-one path reports it
        claimed = np.zeros(count, dtype=bool)
        certificate = None
    if certificate is None:
        if data is None or data.A is None:
            data = batch_data(native, vectors())
        with np.errstate(all="ignore"):
            certificate = certify_batch(data, x, y, tol)
    done = claimed & certificate.certified
    by = np.full(count, "duals", dtype=object)
    for i in np.flatnonzero(claimed & ~done).tolist():  # certified another way, as alone
        cert, x_i, y_i = rescue(native.data(vectors()[i]), x[i].copy(), y[i].copy(), None, tol)
        if cert is not None and cert.certified:
            x[i], y[i], done[i], by[i] = x_i, y_i, True, cert.by
            certificate.take(i, cert)
    x[~done] = np.nan
    # the certificate's primal objective: 1/2 x'Px + c'x + offset, in the problem's sense
    value = certificate.primal_objective
    objective = np.where(done, value if native.minimize else -value, np.nan)
    assert data is not None
    return BatchAnswer(x, done, objective, data, certificate, by)
