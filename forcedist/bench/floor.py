"""The floor: each back-end called directly on matrices prebuilt for every stance.

For a formulation and friction model, :func:`instances` compiles the stances'
conic data once (the same matrices forcedist's native routes solve), and
:func:`direct_calls` returns, per back-end that takes the problem class, a
function that does nothing but the back-end's own call on one prebuilt
instance, with the settings of forcedist's default profile: what the back-end
costs without any of forcedist around it.  The fastest is the floor the
targets are ratios to.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from forcedist.formulations.base import get_formulation
from forcedist.formulations.convex import Scaling
from forcedist.formulations.parametrised import ConvexFormulation
from forcedist.model.friction import get_friction
from forcedist.model.stance import Stance
from forcedist.solvers.native.session import triu_map

BIG = 1e20


@dataclass(frozen=True)
class Instance:
    """One stance's conic data, copied (see :class:`forcedist.solvers.native.ConicData`)."""

    P: sp.csc_array | None
    c: np.ndarray
    A: sp.csc_array
    b: np.ndarray
    zero: int
    nonneg: int
    soc: tuple[int, ...]

    @property
    def dense(self) -> np.ndarray:
        return np.asarray(self.A.toarray())


def instances(stances: Sequence[Stance], method: str, friction: str,
              **options: Any) -> list[Instance]:
    """The compiled data of each stance under one formulation (its main problem)."""
    formulation = get_formulation(method)
    assert isinstance(formulation, ConvexFormulation)
    model = get_friction(friction)
    opts = formulation.resolve(model, dict(options))
    out = []
    for stance in stances:
        built, _ = formulation.built_for(stance, model, opts)
        scale = Scaling.of(stance)
        built.sp.set_stance(stance, scale)
        formulation.set_parameters(built, stance, scale, opts)
        data = built.program().native_data()
        out.append(Instance(None if data.P is None else data.P.copy(), data.c.copy(),
                            data.A.copy(), data.b.copy(), data.dims.zero, data.dims.nonneg,
                            data.dims.soc))
    return out


def _daqp(items: Sequence[Instance], tuned: bool = False) -> Callable[[int], Any]:
    """DAQP's own call with the default profile's tolerance; ``tuned``: with the settings
    forcedist's session passes for each structure too (``structure_settings``)."""
    import daqp

    from forcedist.solvers.native.daqp_ import structure_settings

    prepared = []
    for it in items:
        m = it.zero + it.nonneg
        lower = np.concatenate([it.b[: it.zero], np.full(it.nonneg, -BIG)])
        sense = np.zeros(m, dtype=np.int32)
        sense[: it.zero] = 5
        H = None if it.P is None else np.asarray(it.P.toarray())
        settings: dict[str, Any] = {"primal_tol": 1e-9}
        if tuned:
            settings = structure_settings(settings, it.P, it.A.shape[1])
        prepared.append(((H, it.c, it.dense, it.b, lower, sense), settings))
    return lambda i: daqp.solve(*prepared[i][0], **prepared[i][1])


def daqp_tuned(items: Sequence[Instance]) -> Callable[[int], Any]:
    """DAQP's direct call with forcedist's settings for the structure (:func:`_daqp`)."""
    return _daqp(items, tuned=True)


def _highs(items: Sequence[Instance]) -> Callable[[int], Any]:
    from forcedist.solvers.highs_ import silence_banner

    silence_banner()
    import highspy

    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    inf = highspy.kHighsInf
    prepared = []
    for it in items:
        n, m = it.A.shape[1], it.A.shape[0]
        lower = np.concatenate([it.b[: it.zero], np.full(it.nonneg, -inf)])
        prepared.append((n, m, it.A.nnz, 1, 1, 0.0, it.c, np.full(n, -inf), np.full(n, inf),
                         lower, it.b, it.A.indptr.astype(np.int32),
                         it.A.indices.astype(np.int32), it.A.data, np.zeros(n, dtype=np.int32)))

    def call(i: int) -> Any:
        h.passModel(*prepared[i])
        return h.run()

    return call


def _clarabel(items: Sequence[Instance]) -> Callable[[int], Any]:
    import clarabel

    settings = clarabel.DefaultSettings()
    settings.verbose = False
    prepared = []
    for it in items:
        cones: list[Any] = []
        if it.zero:
            cones.append(clarabel.ZeroConeT(it.zero))
        if it.nonneg:
            cones.append(clarabel.NonnegativeConeT(it.nonneg))
        cones += [clarabel.SecondOrderConeT(q) for q in it.soc]
        n = it.A.shape[1]
        P = triu_map(it.P)[0] if it.P is not None else sp.csc_array((n, n))
        prepared.append((P, it.c, it.A, it.b, cones))
    return lambda i: clarabel.DefaultSolver(*prepared[i], settings).solve()


def _piqp(items: Sequence[Instance]) -> Callable[[int], Any]:
    import piqp

    prepared = []
    for it in items:
        A = it.dense
        n = A.shape[1]
        P = np.zeros((n, n)) if it.P is None else np.asarray(it.P.toarray())
        prepared.append((np.asfortranarray(P), it.c, np.asfortranarray(A[: it.zero]),
                         it.b[: it.zero].copy(), np.asfortranarray(A[it.zero:]),
                         np.full(it.nonneg, -np.inf), it.b[it.zero:].copy()))

    def call(i: int) -> Any:
        solver = piqp.DenseSolver()
        solver.settings.verbose = False
        solver.setup(*prepared[i])
        return solver.solve()

    return call


def _quadprog(items: Sequence[Instance]) -> Callable[[int], Any]:
    import quadprog

    prepared = []
    for it in items:
        A = it.dense
        sign = np.ones(A.shape[0])
        sign[it.zero:] = -1.0
        assert it.P is not None
        prepared.append((np.asarray(it.P.toarray()), -it.c, (A * sign[:, None]).T, it.b * sign,
                         it.zero))

    def call(i: int) -> Any:
        try:
            return quadprog.solve_qp(*prepared[i])
        except ValueError:  # quadprog's word for an infeasible instance: timed alike
            return None

    return call


def _simplex(items: Sequence[Instance]) -> Callable[[int], Any]:
    import forcedist._kernel as _kernel

    prepared = []
    for it in items:
        m, n = it.A.shape
        prepared.append((np.ascontiguousarray(it.dense), np.ascontiguousarray(it.b),
                         np.ascontiguousarray(it.c), m, n, it.zero, np.zeros(n), np.zeros(m),
                         np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64), 0))
    return lambda i: _kernel.lp_solve(*prepared[i])


#: back-end -> (classes it takes, builder of its direct call)
DIRECT: dict[str, tuple[frozenset[str], Callable[[Sequence[Instance]], Callable[[int], Any]]]] = {
    "daqp": (frozenset({"LP", "QP"}), _daqp),
    "highs": (frozenset({"LP"}), _highs),
    "clarabel": (frozenset({"LP", "QP", "SOCP"}), _clarabel),
    "piqp": (frozenset({"LP", "QP"}), _piqp),
    "quadprog": (frozenset({"QP"}), _quadprog),
    "simplex": (frozenset({"LP"}), _simplex),  # forcedist's own (forcedist/_lp.c)
}


def direct_calls(items: Sequence[Instance], problem_class: str
                 ) -> dict[str, Callable[[int], Any]]:
    """Per back-end that takes ``problem_class`` (and is installed): its direct call on item i."""
    import importlib.util

    out = {}
    for name, (classes, build) in DIRECT.items():
        module = {"highs": "highspy", "simplex": "forcedist._kernel"}.get(name, name)
        if problem_class in classes and importlib.util.find_spec(module) is not None:
            out[name] = build(items)
    return out
