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
(gather, back-end, certificate: ``_kernel.LPLane`` on the simplex, ``_kernel.DaqpLane``
on DAQP; on another back-end the compiled gather, the session's solve and the compiled
certificate), the tie-break's the same way where the options ask for it, the forces
sliced and scaled and their verification (``_kernel.check``:
:func:`forcedist.model.solution.verify`'s compiled checks and verdict, in one call), and
the :class:`Solution` with the records the short path keeps.  Where the main step has a
lane, its first three calls are one (``_kernel.Express``, :attr:`Express.fused`: the same
functions called one after another in C), and without a tie-break that call builds the
answer too (:meth:`Express.answer_spec`: the records and the :class:`Solution` that
:meth:`Express.__call__` makes, field by field; the verdict's lane's for a stable stance),
or gives back its results for the steps here to decide where it builds none.  It is
made only where that is the whole short path: a formulation whose short path and
parameters are the base's, no normal-force limits or linear constraints, dense data for
the certificate, and the route's session (after a first solve).  Anything it cannot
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
from forcedist.solvers.native.certify import within
from forcedist.solvers.native.session import Changes

if TYPE_CHECKING:
    from forcedist.formulations.convex import StanceProblem
    from forcedist.formulations.parametrised import ConvexFormulation, Hot
    from forcedist.formulations.program import HotRoute

#: The gather's constant source.
_ONE = np.ones(1)
#: The objective's unit (:attr:`ConvexFormulation.objective_unit`) -> its power of the
#: force unit (:meth:`ConvexFormulation.objective_scale`).
POWERS = {"N": 1, "N^2": 2, "1": 0}
#: The tie-break keeps the first objective within this (relative, solver units) of its optimum.
TIE_BREAK_TOL = 1e-7


def bound_of(optimum: float, minimise: bool) -> float:
    """The tie-break's bound on the first objective (solver units): within
    :data:`TIE_BREAK_TOL` of its optimum."""
    slack = TIE_BREAK_TOL * (1.0 + abs(optimum))
    return optimum + slack if minimise else optimum - slack


class Step:
    """One program's certified native answer from the stance's kept parameter arrays: the
    lane's one call, or the compiled gather, the session's solve and the compiled
    certificate (what :meth:`HotRoute.certified` does, without its records).

    ``sources`` is the gather's sources with the frames' slots (``frame_slots``) set per
    stance and a slot for the tie-break's bound (``bound_slot``, or -1)."""

    def __init__(self, route: HotRoute, entry: Any, session: Any, lane: Any,
                 sources: list[Any], frame_slots: list[int], bound_slot: int,
                 start: int) -> None:
        self.route = route.route
        self.tol = route.chosen[2]
        self.native = native = entry.native
        self.minimise = native.minimize
        self.session: Any = session
        self.lane: Any = lane
        self.sessions, self.key = entry.sessions, route.chosen[0]
        self.plan = native.gather_plan()
        self.sources = sources
        self.frame_slots = frame_slots
        self.bound_slot = bound_slot
        #: where the forces start in x
        self.start = start
        self.info = np.zeros(7)
        self.x: Any = None
        dims = native.data_view.dims
        self.dims = (dims.zero, dims.nonneg, tuple(dims.soc))

    @classmethod
    def make(cls, route: HotRoute, sp: StanceProblem, bound_id: int | None
             ) -> Step | bool | None:
        """The step of ``route``'s program: ``None`` until it is compiled and its session
        exists, ``False`` for good (no gather plan, no span of the forces, a parameter of
        the formulation's own, data the compiled certificate cannot read)."""
        program = route.program
        entry = program._compiled  # (compiled by the program's first native solve)
        if entry is None:
            return False if program._tried else None
        session = route.session_of(entry)
        if session is None:
            return None
        native = entry.native
        plan = native.gather_plan()
        select = native.variables.get(sp.q.id)
        view = native.data_view
        if (plan is None or select is None or select.span is None or view.dense is None
                or (view.P is not None and view.dense_P is None) or sp._kept is None):
            return False
        G, w, a, b = sp._kept[:4]
        shared: dict[int, Any] = {sp.G.id: G, sp.w.id: w}
        if sp.rows is not None:
            shared[sp.rows.id] = a
        else:
            assert sp.mu_normal is not None and sp.cone_root is not None
            shared[sp.mu_normal.id], shared[sp.cone_root.id] = a, b
        sources: list[Any] = []
        frames: list[int] = []
        bound = -1
        for k, pid in enumerate(plan.ids):
            if pid == sp.frames.id:
                frames.append(k)
            elif pid == bound_id:
                bound = k
            elif pid not in shared:
                return False  # a parameter of the formulation's own
            sources.append(shared.get(pid))
        sources.append(_ONE)
        return cls(route, entry, session, session.lane(native), sources, frames, bound,
                   select.span[0])

    @property
    def current(self) -> bool:
        """True while its session is the program's and has the lane it was made with (a
        cold start forgets sessions, a change of settings makes another lane)."""
        session: Any = self.session
        if self.sessions.get(self.key) is not session:
            return False
        return self.lane is None or session.lane(self.native) is self.lane

    def solve(self, frames: Any, bound: Any = None
              ) -> tuple[float, float, float, float, float, float] | None:
        """(primal, dual, gap, objective, dual objective, seconds) of the certified answer
        (x in :attr:`x`; the objectives in solver units, the objective in the problem's
        sense, the dual one the certificate's with the offset), or ``None``: no certified
        optimum here (the short path decides)."""
        compiled = kernel.compiled
        assert compiled is not None
        sources = self.sources
        for k in self.frame_slots:
            sources[k] = frames
        if self.bound_slot >= 0:
            sources[self.bound_slot] = bound
        info = self.info
        start = time.perf_counter()
        lane = self.lane
        try:
            if lane is not None:
                if lane(tuple(sources), info) != 0 or info[0] != 1.0:
                    return None
                self.x = self.session.x
                found: Any = info[1:6].tolist()
            else:
                plan = self.plan
                plan.from_values(tuple(sources), plan.targets)
                data = self.native.gathered()
                answer = self.session.solve(data)
                if answer.status not in ("optimal", "inaccurate") or answer.y is None:
                    return None
                self.x = x = answer.x
                zero, nonneg, soc = self.dims
                found = compiled.certify(data.dense, data.b, data.c, data.dense_P, x,
                                         answer.y, zero, nonneg, soc)
                if found is None:
                    return None
        except (TypeError, ValueError, BufferError):
            return None
        elapsed = time.perf_counter() - start
        primal, dual, gap, pobj, dobj = found
        tol = self.tol
        if not within(tol, primal, dual, gap):
            return None
        offset = float(self.native._offset[0])
        value = pobj + offset
        return primal, dual, gap, value if self.minimise else -value, dobj + offset, elapsed


class Express:
    """One :class:`Hot` memo's short path with its lookups done (see the module docstring).

    Made by :meth:`make`; called with a stance of the memo's structure and the
    tolerances, it returns the short path's :class:`Solution` or ``None``.
    """

    def __init__(self, formulation: ConvexFormulation, hot: Hot, friction: FrictionModel,
                 main: Step, tie: Step | None) -> None:
        sp = hot.built.sp
        self.name, self.friction_name = formulation.name, friction.name
        self.route = main.route
        self.certified_by = f"{self.route} (duals)"
        self.power = POWERS[formulation.objective_unit]
        self.main, self.tie = main, tie
        #: :class:`Changes`'s count when :attr:`current` last found the steps current
        self._checked_at = -1
        self.minimise = hot.built.minimise
        self.n = sp.n
        form = friction.kernel_form
        assert form is not None
        self.form = form
        kept = sp._kept
        assert kept is not None
        self.G, self.w, self.a, self.b, self.directions, self.mu_scale = kept
        #: the first step's calls fused (``_kernel.Express``: the stance's values, the main
        #: step's lane and the check, one call), where the main step has a lane
        self.fused: Any = None
        #: whether the fused call builds the whole answer (:meth:`answer_spec`): its
        #: Solution from the kernel, made as :meth:`__call__` makes it
        answer = self.answer_spec(hot, main, tie)
        self.answers = answer is not None
        compiled = kernel.compiled
        if compiled is not None and main.lane is not None and main.bound_slot < 0:
            try:
                self.fused = compiled.Express(
                    (self.G, self.w, self.a, self.b), self.directions, float(self.mu_scale),
                    main.lane, tuple(main.sources), tuple(main.frame_slots), main.info,
                    main.native._offset, float(main.tol), main.session.x, main.start,
                    form[0], float(form[1]), form[2], LOADED_FRACTION, answer=answer)
            except (TypeError, ValueError, BufferError):
                self.fused = None
        if self.fused is None:
            self.answers = False

    def answer_spec(self, hot: Hot, main: Step, tie: Step | None) -> tuple[Any, ...] | None:
        """What the fused call needs to build the answer itself (``_kernel.Express``'s
        ``answer``): the Solution type, the names, the certificate's record, the
        objective's power of the load scale and the main step's sense; ``None`` where the
        answer takes more than the main step (a tie-break) or is another lane's."""
        if tie is not None or type(self).__call__ is not Express.__call__:
            return None
        return (Solution, self.name, self.friction_name, self.route, self.certified_by,
                self.power, main.minimise)

    @staticmethod
    def takes(formulation: ConvexFormulation) -> bool:
        """Whether the formulation's short path is the one this lane is the express of
        (the base's: its one solve, the tie-break)."""
        from forcedist.formulations.parametrised import ConvexFormulation

        return type(formulation).short_path is ConvexFormulation.short_path

    @classmethod
    def possible(cls, formulation: ConvexFormulation, hot: Hot,
                 friction: FrictionModel) -> bool:
        """Whether ``hot`` can have an express lane at all (see the module docstring): what
        its formulation, options and structure are, whatever the sessions."""
        from forcedist.formulations.parametrised import ConvexFormulation

        kind = type(formulation)
        if (hot.main is None or kernel.compiled is None or not cls.takes(formulation)
                or kind.fast_finish is not ConvexFormulation.fast_finish
                or kind.set_parameters is not ConvexFormulation.set_parameters
                or kind.objective_scale is not ConvexFormulation.objective_scale
                or formulation.objective_unit not in POWERS
                or (hot.opts.get("tie_break") and hot.tie is None)):
            return False
        sp = hot.built.sp
        # (verify's compiled checks, which check() makes, take these)
        return (sp.limit_values is None and sp.A is None and friction.kernel_form is not None
                and sp.n <= KERNEL_CONTACTS)

    @classmethod
    def make(cls, formulation: ConvexFormulation, hot: Hot,
             friction: FrictionModel) -> Express | None:
        """The express lane of a ``hot`` memo that can have one (:meth:`possible`), or
        ``None``: until its routes' sessions exist (a first solve makes them), or for
        good where a program cannot have a :class:`Step` (``hot.express_possible`` is
        then False)."""
        assert hot.main is not None
        sp = hot.built.sp
        main = Step.make(hot.main, sp, None)
        tie: Step | bool | None = None
        if hot.tie is not None and main:
            bound = hot.built.extra["objective_bound"]
            tie = Step.make(hot.tie, sp, bound.id)
            if isinstance(tie, Step) and tie.bound_slot < 0:
                tie = False
        if main is False or tie is False:
            hot.express_possible = False
            return None
        if not isinstance(main, Step) or (hot.tie is not None and not isinstance(tie, Step)):
            return None
        return cls(formulation, hot, friction, main, tie if isinstance(tie, Step) else None)

    @property
    def current(self) -> bool:
        """True while every step's session is its program's (:attr:`Step.current`), checked
        again only after kept sessions changed somewhere (:class:`Changes`)."""
        count = Changes.count
        if self._checked_at == count:
            return True
        ok = self.main.current and (self.tie is None or self.tie.current)
        if ok:
            self._checked_at = count
        return ok

    def set_stance(self, stance: Stance) -> tuple[float, float, Any] | None:
        """The stance's parameter values into the kept arrays (one compiled call):
        (load scale F, length scale L, the foot frames (3n, 3)), or ``None`` for a
        stance of another size or arrays the kernel cannot read."""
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
        return F, L, R_T.reshape(3 * n, 3)

    def first(self, stance: Stance, tolerances: Tolerances, checked: bool
              ) -> tuple[float, float, Any, tuple[float, float, float, float, float, float],
                         tuple[bool, dict[str, float], dict[str, float | None], Any] | None
                         ] | None:
        """The main step's certified answer for ``stance`` and, with ``checked``, its forces
        verified: (F, L, frames, the step's (primal, dual, gap, objective, dual objective,
        seconds), :meth:`check`'s answer or ``None``), or ``None`` (what :meth:`set_stance`,
        :meth:`Step.solve` and :meth:`check` give way on).  One kernel call where the
        lane is fused (:attr:`fused`), the same arithmetic in the same order."""
        fused = self.fused
        if fused is None:
            scaled = self.set_stance(stance)
            if scaled is None:
                return None
            F, L, frames = scaled
            found = self.main.solve(frames)
            if found is None:
                return None
            verdict = self.check(stance, self.main, F, L, tolerances) if checked else None
            if checked and verdict is None:
                return None
            return F, L, frames, found, verdict
        if stance.n != self.n:
            return None
        forces = np.empty((self.n, 3)) if checked else None
        try:
            got = fused(stance.moment_rows, stance.size, stance.centroid_wrench,
                        stance.load_scale, stance.axes, stance.normals, stance.mus,
                        stance.verification_matrix, forces, tolerances.residual,
                        tolerances.force)
        except (TypeError, ValueError, BufferError):
            return None
        return None if got is None else self.unpacked(stance, got, forces)

    def answered(self, stance: Stance, tolerances: Tolerances, *more: Any
                 ) -> tuple[Solution | None, Any]:
        """The fused call asked for the answer (:attr:`answers`; ``more``: the stance's
        arrays the lane's answer reads besides the first step's): (its Solution, None);
        (None, :meth:`first`'s tuple) where it built none (the lane then decides, from the
        same results); (None, None) where :meth:`first` gives none."""
        forces = np.empty((self.n, 3))
        try:  # (a stance of another size: the kernel's size checks raise ValueError)
            got = self.fused(stance.moment_rows, stance.size, stance.centroid_wrench,
                             stance.load_scale, stance.axes, stance.normals, stance.mus,
                             stance.verification_matrix, forces, tolerances.residual,
                             tolerances.force, *more)
        except (TypeError, ValueError, BufferError):
            return None, None
        if got is None:
            return None, None
        if got.__class__ is Solution:
            return got, None
        return None, self.unpacked(stance, got, forces)

    def unpacked(self, stance: Stance, got: tuple[Any, ...], forces: Any
                 ) -> tuple[float, float, Any, tuple[float, float, float, float, float, float],
                            tuple[bool, dict[str, float], dict[str, float | None], Any] | None]:
        """:meth:`first`'s answer from the fused call's tuple (and the forces it wrote)."""
        primal, dual, gap, pobj, dobj, elapsed, verdict = got
        main = self.main
        main.x = main.session.x
        L = stance.size
        if L < 1e-12:
            L = 1e-12
        found = (primal, dual, gap, pobj if main.minimise else -pobj, dobj, elapsed)
        if verdict is None:
            return stance.load_scale, L, stance.axes, found, None
        verified, violations, metrics = verdict
        return stance.load_scale, L, stance.axes, found, (verified, violations, metrics, forces)

    def tie_break(self, frames: Any, optimum: float, extras: dict[str, Any]) -> bool:
        """The tie-break's certified answer (its step's x), recorded in ``extras``; False
        without one."""
        tie = self.tie
        assert tie is not None
        second = tie.solve(frames, np.array(bound_of(optimum, self.minimise)))
        if second is None:
            return False
        extras["tie_break"] = {"status": "optimal", "solver": tie.route,
                               "solve_time_s": second[5]}
        return True

    def check(self, stance: Stance, step: Step, F: float, L: float, tolerances: Tolerances
              ) -> tuple[bool, dict[str, float], dict[str, float | None], Any] | None:
        """A step's forces (n, 3) (its x from its start, times F) and verify's verdict and
        dicts of them, by one compiled call (``_kernel.check``): (verified, violations,
        metrics, forces), or ``None`` for arrays the kernel cannot read."""
        compiled = kernel.compiled
        assert compiled is not None
        forces = np.empty((self.n, 3))
        form = self.form
        try:
            verified, violations, metrics = compiled.check(
                stance.verification_matrix, step.x, step.start, F, forces,
                stance.centroid_wrench, stance.mus, form[0], form[1], form[2],
                LOADED_FRACTION * F, None, F, L, tolerances.residual, tolerances.force)
        except (TypeError, ValueError, BufferError):
            return None
        return verified, violations, metrics, forces

    def __call__(self, stance: Stance, tolerances: Tolerances) -> Solution | None:
        begun: Any
        if self.answers and self.fused is not None:  # the kernel's Solution, where all holds
            answer, begun = self.answered(stance, tolerances, stance.centroid)
            if answer is not None:
                return answer
        else:
            begun = self.first(stance, tolerances, self.tie is None)
        if begun is None:
            return None
        F, L, frames, found, checked = begun
        main = self.main
        primal, dual, gap, optimum, _, elapsed = found
        objective = optimum * F**self.power
        if not math.isfinite(objective):
            return None
        extras: dict[str, Any] = {
            "kkt": {"kind": "optimal", "certified": True, "primal": primal, "dual": dual,
                    "gap": gap, "tol": main.tol, "by": "duals"},
            "certified_by": self.certified_by}
        if self.tie is not None:
            if not self.tie_break(frames, optimum, extras):
                return None
            checked = self.check(stance, self.tie, F, L, tolerances)
        if checked is None or not checked[0]:
            return None
        _, violations, metrics, forces = checked
        extras["scale"] = {"force_N": F, "length_m": L, "origin_m": stance.centroid.tolist()}
        extras["cached"] = True
        return Solution(self.name, self.friction_name, self.route, "optimal", forces, objective,
                        metrics, True, violations, elapsed, 0.0, extras, None)

