"""The express lane: the short path of a stance solved again and again, lookups done once.

:meth:`forcedist.formulations.parametrised.ConvexFormulation.short_path` answers a
stance of a structure solved before in a few steps: the shared parameters
(:meth:`forcedist.formulations.convex.StanceProblem.set_stance`),
the native route's certified answer, the forces and their verification.  Each step
looks up what it needs (the program, its compiled form, the session, the parameter
ids, the variable's span) and builds a record of what it found (``Run``,
``Certificate``); on a six-contact LP that bookkeeping is most of a solve.

:class:`Express` is the same sequence for one :class:`Hot` memo, with everything it
looks up found once, when it is made: per stance, the compiled kernel's parameter values
into the kept arrays (``_kernel.stance_values``), one call of the session's lane
(gather, simplex, certificate: ``_kernel.LPLane``), the forces sliced and scaled,
and their verification (``_kernel.check``: :func:`forcedist.model.solution.verify`'s
compiled checks and verdict, in one call), and the :class:`Solution` with the records the
short path keeps.  It is made only where that is the whole short path: a formulation
whose short path and parameters are the base's, no tie-break, no normal-force limits or
linear constraints, and a session with a lane (after a first solve).  Anything it cannot
certify or verify gives ``None``, and the short path (then the general one) decides.
The tests hold its answers to the short path's, field by field.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np

import forcedist.kernel as kernel
from forcedist.model.friction import FrictionModel
from forcedist.model.metrics import LOADED_FRACTION
from forcedist.model.solution import KERNEL_CONTACTS, Solution, Tolerances
from forcedist.model.stance import Stance
from forcedist.solvers.native import SESSIONS
from forcedist.solvers.native.session import Session

if TYPE_CHECKING:
    from forcedist.formulations.parametrised import ConvexFormulation, Hot

#: The gather's constant source.
_ONE = np.ones(1)
#: The objective's unit (:attr:`ConvexFormulation.objective_unit`) -> its power of the
#: force unit (:meth:`ConvexFormulation.objective_scale`).
POWERS = {"N": 1, "N^2": 2, "1": 0}


class Express:
    """One :class:`Hot` memo's short path with its lookups done (see the module docstring).

    Made by :meth:`make`; called with a stance of the memo's structure and the
    tolerances, it returns the short path's :class:`Solution` or ``None``.
    """

    def __init__(self, formulation: ConvexFormulation, hot: Hot, friction: FrictionModel,
                 session: Any, lane: Any, slots: list[int], arrays: list[Any]) -> None:
        assert hot.main is not None
        built = hot.built
        sp = built.sp
        entry = hot.main.program.compiled
        assert entry is not None
        native = entry.native
        self.name, self.friction_name = formulation.name, friction.name
        self.friction = friction
        self.route = hot.main.route
        self.certified_by = f"{self.route} (duals)"
        self.power = POWERS[formulation.objective_unit]
        self.tol = hot.main.chosen[2]
        self.minimise = native.minimize
        self.native = native
        self.session: Any = session
        self.lane: Any = lane
        self.sessions, self.key = entry.sessions, hot.main.chosen[0]
        self.n = sp.n
        span = native.variables[sp.q.id].span
        assert span is not None
        self.start = span[0]
        form = friction.kernel_form
        assert form is not None
        self.form = form
        self.sources = arrays  # the gather's sources; the frames' slot is set per stance
        self.frame_slots = slots
        kept = sp._kept
        assert kept is not None
        self.G, self.w, self.a, self.b, self.directions, self.mu_scale = kept
        self.info = np.zeros(7)

    @staticmethod
    def possible(formulation: ConvexFormulation, hot: Hot, friction: FrictionModel) -> bool:
        """Whether ``hot`` can have an express lane at all (see the module docstring): what
        its formulation, options, structure and route are, whatever the sessions."""
        from forcedist.formulations.parametrised import ConvexFormulation

        main = hot.main
        kind = type(formulation)
        if (main is None or hot.tie is not None or kernel.compiled is None
                or kind.short_path is not ConvexFormulation.short_path
                or kind.set_parameters is not ConvexFormulation.set_parameters
                or kind.objective_scale is not ConvexFormulation.objective_scale
                or formulation.objective_unit not in POWERS):
            return False
        session = SESSIONS.get(main.chosen[0])
        if session is None or session.lane is Session.lane:
            return False  # a back-end without a lane
        sp = hot.built.sp
        # (verify's compiled checks, which check() makes, take these)
        return (sp.limit_values is None and sp.A is None and friction.kernel_form is not None
                and sp.n <= KERNEL_CONTACTS)

    @classmethod
    def make(cls, formulation: ConvexFormulation, hot: Hot,
             friction: FrictionModel) -> Express | None:
        """The express lane of a ``hot`` memo that can have one (:meth:`possible`), or
        ``None``: until its route's session exists (a first solve makes it), or for good
        where the compiled problem has no gather plan, no span of the forces or a
        parameter of the formulation's own (``hot.express_possible`` is then False)."""
        main = hot.main
        sp = hot.built.sp
        if main is None or sp._kept is None:
            return None
        entry = main.program.compiled
        found = main._lane_of(entry) if entry is not None else None
        if entry is None or found is None:
            return None
        native = entry.native
        plan = native.gather_plan()
        select = native.variables.get(sp.q.id)
        if plan is None or select is None or select.span is None:
            hot.express_possible = False
            return None
        G, w, a, b = sp._kept[:4]
        shared: dict[int, Any] = {sp.G.id: G, sp.w.id: w}
        if sp.rows is not None:
            shared[sp.rows.id] = a
        else:
            assert sp.mu_normal is not None and sp.cone_root is not None
            shared[sp.mu_normal.id], shared[sp.cone_root.id] = a, b
        arrays: list[Any] = []
        slots: list[int] = []
        for k, pid in enumerate(plan.ids):
            if pid == sp.frames.id:
                slots.append(k)
                arrays.append(None)
            elif pid in shared:
                arrays.append(shared[pid])
            else:  # a parameter of the formulation's own
                hot.express_possible = False
                return None
        arrays.append(_ONE)
        return cls(formulation, hot, friction, found[0], found[1], slots, arrays)

    @property
    def current(self) -> bool:
        """True while the session it was made on is the program's (a cold start forgets
        sessions, a change of settings makes the session a new lane)."""
        lane = self.session.lane(self.native)
        return self.sessions.get(self.key) is self.session and lane is self.lane

    def __call__(self, stance: Stance, tolerances: Tolerances) -> Solution | None:
        compiled = kernel.compiled
        assert compiled is not None
        n = self.n
        if stance.n != n:
            return None
        F = stance.load_scale
        L = stance.size
        if L < 1e-12:
            L = 1e-12
        R_T = stance.axes
        try:
            compiled.stance_values(self.G, self.w, self.a, self.b, stance.moment_rows, L,
                                   stance.centroid_wrench, F, self.directions, R_T,
                                   stance.normals, stance.mus, self.mu_scale)
        except (TypeError, ValueError, BufferError):
            return None
        sources = self.sources
        frames = R_T.reshape(3 * n, 3)
        for k in self.frame_slots:
            sources[k] = frames
        info = self.info
        start = time.perf_counter()
        try:
            code = self.lane(tuple(sources), info)
        except (TypeError, ValueError, BufferError):
            return None
        elapsed = time.perf_counter() - start
        if code != 0 or info[0] != 1.0:
            return None
        primal, dual, gap, pobj, _, _ = info[1:].tolist()
        tol = self.tol
        if not (primal <= tol and dual <= tol and gap <= tol and math.isfinite(gap)):
            return None
        value = pobj + float(self.native._offset[0])
        objective = (value if self.minimise else -value) * F**self.power
        if not math.isfinite(objective):
            return None
        forces = np.empty((n, 3))
        try:
            verified, violations, metrics = compiled.check(
                stance.verification_matrix, self.session.x, self.start, F, forces,
                stance.centroid_wrench, stance.mus, self.form[0], self.form[1], self.form[2],
                LOADED_FRACTION * F, None, F, L, tolerances.residual, tolerances.force)
        except (TypeError, ValueError, BufferError):
            return None
        if not verified:
            return None
        extras = {"kkt": {"kind": "optimal", "certified": True, "primal": primal, "dual": dual,
                          "gap": gap, "tol": tol, "by": "duals"},
                  "certified_by": self.certified_by,
                  "scale": {"force_N": F, "length_m": L, "origin_m": stance.centroid.tolist()},
                  "cached": True}
        return Solution(self.name, self.friction_name, self.route, "optimal", forces, objective,
                        metrics, True, violations, elapsed, 0.0, extras, None)

