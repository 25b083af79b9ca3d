"""Can this stance hold its load?  Method (e) of Kumar & Waldron (1990), decided by a signed margin.

The paper runs Phase I of the simplex method: any force set meeting
equilibrium and the friction constraints, "the vehicle is stable if and only
if a feasible ... solution can be found".  A feasibility problem's status
word is a poor verdict near the limit (solvers accept forces that break
friction by less than their tolerance), so the verdict here comes from the
stance's signed stability margin, in newtons, and one solve gives both: the
margin problem of :mod:`forcedist.formulations.max_margin`, max t s.t. G q = w
and every force at least t inside its friction set (the Euclidean distance to
its pyramid's side planes, or to the cone's surface), the stance's
``max_normal_force`` limits and ``linear_constraints`` kept hard.

- ``extras["margin_N"]`` is the margin (N) and ``extras["margin"]`` the same
  over the load |f|; ``extras["verdict"]`` is ``stable``, ``unstable`` or
  ``marginal`` (only where |margin_N| <= 1e-9 |f| after certification).
- ``status`` is ``optimal`` only for a stable stance, with its certificate: the
  returned forces, balanced exactly, are inside every friction set by more
  than the tolerance; ``infeasible`` only for an unstable one, with its
  certificate: a dual bound below zero (the Farkas ray, with ``margin=True``);
  ``inaccurate`` (verdict ``marginal``) otherwise.
- Under force closure the margin is unbounded: ``margin_N`` is ``null`` with
  ``force_closure`` true, verdict ``stable``, and the forces of the margin
  problem capped at t = |f|.

With ``margin=True`` the answer also carries the Farkas certificate of an
unstable stance: the dual vector y of the equilibrium rows, y·w < 0 while
y·G q >= 0 for every force set inside the friction sets (minus the terms of
any active limit, whose multipliers are reported).  y = (v, ω) is a twist
about the centroid: the motion along which the load does work that no valid
contact force can resist, i.e. the axis the vehicle would tip or slide about.
forcedist checks the ray itself (:func:`forcedist.model.certificates.check_farkas`).
"""

from __future__ import annotations

import math
import time
from typing import Any, ClassVar

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

import forcedist.kernel as kernel
from forcedist.errors import OptionError
from forcedist.formulations.base import BatchResult, Result, register
from forcedist.formulations.batched import BatchAnswer
from forcedist.formulations.convex import Scaling
from forcedist.formulations.express import Express
from forcedist.formulations.max_margin import MARGINAL_TOL, MarginFormulation, MarginVerdict
from forcedist.formulations.parametrised import (
    PROFILE_OPTION,
    TIE_BREAK_OPTION,
    Ask,
    Built,
    ConvexFormulation,
    Hot,
)
from forcedist.formulations.program import Run, dual_bound_error
from forcedist.model.certificates import KERNEL_CONTACTS as PROOF_CONTACTS
from forcedist.model.certificates import balanced_margins_batch, check_farkas
from forcedist.model.friction import FrictionModel
from forcedist.model.solution import Solution, Tolerances
from forcedist.model.stance import Stance
from forcedist.model.stance_batch import StanceBatch

#: |ω| below this (solver units) makes the certificate a pure sliding motion.
PURE_TRANSLATION_TOL = 1e-9
#: Under force closure the forces come from the margin problem capped at t = this (|f| units).
FORCE_CLOSURE_CAP = 1.0


def twist_of(y: NDArray[np.float64], scale: Scaling) -> dict[str, Any]:
    """The twist (v, ω) of a Farkas vector y (solver units, about the centroid) in SI units.

    Returns the angular velocity ω (rad per unit motion), the velocity of the
    centroid v, and, for |ω| > 0, the axis direction, a world point on it and
    the pitch (m): the screw the vehicle would move along.
    """
    v, omega = y[:3], y[3:] / scale.length
    out: dict[str, Any] = {"linear": v.tolist(), "angular": omega.tolist()}
    w2 = float(omega @ omega)
    if np.sqrt(w2) * scale.length <= PURE_TRANSLATION_TOL * max(float(np.linalg.norm(y)), 1e-300):
        out.update(kind="slide", direction=(v / np.linalg.norm(v)).tolist())
        return out
    out.update(kind="tip", direction=(omega / np.sqrt(w2)).tolist(),
               point=(scale.origin + np.cross(omega, v) / w2).tolist(),
               pitch=float(omega @ v / w2))
    return out


class VerdictExpress(Express):
    """:meth:`Feasibility.short_path` with its lookups done (the express lane,
    :mod:`forcedist.formulations.express`): the margin problem's certified answer from one
    step, the primal proof of its forces (``_kernel.margin``) and the dual bound, decided
    as :func:`forcedist.formulations.max_margin.margin_verdict` decides a certified native
    answer; a stable stance's forces (the tie-break's where asked) verified by
    ``_kernel.check``, an unstable one's answer without forces (``margin=True`` asks for
    the Farkas ray: the short path's).  Marginal stances, and whatever cannot be
    certified or verified, give ``None``."""

    @staticmethod
    def takes(formulation: ConvexFormulation) -> bool:
        if not isinstance(formulation, Feasibility):
            return False
        kind = type(formulation)
        return (kind.short_path is Feasibility.short_path
                and kind.fast_verdict is MarginFormulation.fast_verdict
                and kind.fast_unstable is MarginFormulation.fast_unstable)

    @classmethod
    def possible(cls, formulation: ConvexFormulation, hot: Hot,
                 friction: FrictionModel) -> bool:
        return (super().possible(formulation, hot, friction)
                and hot.built.sp.n <= PROOF_CONTACTS)

    def __init__(self, formulation: ConvexFormulation, hot: Hot, friction: FrictionModel,
                 main: Any, tie: Any) -> None:
        super().__init__(formulation, hot, friction, main, tie)
        self.margin = bool(hot.opts.get("margin"))
        self.program_minimise = hot.built.program().minimise

    def answer_spec(self, hot: Hot, main: Any, tie: Any) -> tuple[Any, ...] | None:
        """The base's, with what the kernel needs to decide a stable stance itself
        (:data:`MARGINAL_TOL`, the program's sense for the dual bound): an unstable or
        marginal stance, or a tie-break, is decided here."""
        if tie is not None:
            return None
        return (Solution, self.name, self.friction_name, self.route, self.certified_by,
                self.power, main.minimise, MARGINAL_TOL, hot.built.program().minimise)

    def __call__(self, stance: Stance, tolerances: Tolerances) -> Solution | None:
        begun: Any
        if self.answers and self.fused is not None:  # a stable stance's Solution, the kernel's
            answer, begun = self.answered(stance, tolerances, stance.centroid,
                                          stance.grasp_pinv)
            if answer is not None:
                return answer
        else:
            begun = self.first(stance, tolerances, True)
        if begun is None:
            return None
        compiled = kernel.compiled
        assert compiled is not None
        F, L, frames, found, checked = begun
        assert checked is not None
        main = self.main
        primal, dual, gap, optimum, dual_objective, elapsed = found
        x = main.x
        verified, violations, metrics, forces = checked
        try:
            lower = compiled.margin(stance.verification_matrix, forces.reshape(-1),
                                    stance.centroid_wrench, stance.grasp_pinv, stance.mus,
                                    *self.form)[0]
        except (TypeError, ValueError, BufferError):
            return None
        # margin_verdict on a certified native answer (its primal proof and dual bound)
        tol = MARGINAL_TOL * F
        upper = (dual_objective if self.program_minimise else -dual_objective) * F
        margin_N = optimum * F
        if lower > tol:
            verdict, proof = "stable", "primal"
        else:
            error = dual_bound_error(dual, float(np.abs(main.native.data_view.c).max(
                initial=0.0)), float(np.abs(x).sum()))
            if not upper + error * F < -tol or self.margin:
                return None  # marginal (the general path), or the Farkas ray asked for
            verdict, proof = "unstable", "dual"
        extras: dict[str, Any] = {
            "kkt": {"kind": "optimal", "certified": True, "primal": primal, "dual": dual,
                    "gap": gap, "tol": main.tol, "by": "duals"},
            "certified_by": self.certified_by,
            "verdict": verdict, "margin_N": margin_N, "force_closure": False,
            "margin_bounds_N": [lower, upper], "verdict_proof": proof,
            "margin": margin_N / F}
        if verdict == "unstable":
            extras["scale"] = {"force_N": F, "length_m": L,
                               "origin_m": stance.centroid.tolist()}
            extras["cached"] = True
            return Solution(self.name, self.friction_name, self.route, "infeasible", None,
                            None, {}, False, {}, elapsed, 0.0, extras, None)
        if self.tie is not None:
            if not self.tie_break(frames, optimum, extras):
                return None
            checked = self.check(stance, self.tie, F, L, tolerances)
            if checked is None:
                return None
            verified, violations, metrics, forces = checked
        if not verified or not math.isfinite(margin_N):
            return None
        extras["scale"] = {"force_N": F, "length_m": L, "origin_m": stance.centroid.tolist()}
        extras["cached"] = True
        return Solution(self.name, self.friction_name, self.route, "optimal", forces, 0.0,
                        metrics, True, violations, elapsed, 0.0, extras, None)


class VerdictRecords:
    """``MarginVerdict(...).to_extras()`` of a batch's decided rows, row k's made by
    ``records(k)`` (:class:`forcedist.formulations.parametrised.BatchRecords` merges
    them in when the row's extras are read)."""

    def __init__(self, stable: bool, lower: NDArray[np.float64], upper: NDArray[np.float64],
                 margin_N: NDArray[np.float64], F: NDArray[np.float64]) -> None:
        self.word, self.proof = ("stable", "primal") if stable else ("unstable", "dual")
        self.lower, self.upper, self.margin_N, self.F = lower, upper, margin_N, F

    def __call__(self, k: int) -> dict[str, Any]:
        value = float(self.margin_N[k])
        return {"verdict": self.word, "margin_N": value, "force_closure": False,
                "margin_bounds_N": [float(self.lower[k]), float(self.upper[k])],
                "verdict_proof": self.proof, "margin": value / float(self.F[k])}


@register
class Feasibility(MarginFormulation):
    """Stability verdict by signed margin: any force set that balances the load (method e)."""

    name = "feasibility"
    paper = "Kumar & Waldron (1990), method (e), Phase I of the simplex method"
    problem_class = "LP"
    express_lane: ClassVar[type[Express]] = VerdictExpress
    options = {
        "margin": "true: also report the Farkas certificate (a twist) of an unstable "
                  "stance; default false (the margin itself is always reported)",
        **TIE_BREAK_OPTION,
        **PROFILE_OPTION,
    }

    def resolve(self, friction: FrictionModel, options: dict[str, Any]) -> dict[str, Any]:
        opts = super().resolve(friction, options)
        opts.setdefault("margin", False)
        if not isinstance(opts["margin"], bool):
            raise OptionError(f"margin must be true or false, got {opts['margin']!r}")
        return opts

    def evaluate(self, stance: Stance, friction: FrictionModel, forces: NDArray[np.float64],
                 **options: Any) -> float:
        return 0.0

    def run(self, built: Built, stance: Stance, scale: Scaling, ask: Ask,
            problem_class: str, opts: dict[str, Any], settings: dict[str, Any]) -> Result:
        run, result, verdict = self.solve_margin(built, stance, scale, ask, problem_class,
                                                 opts, settings)
        extras = verdict.to_extras()
        extras["margin"] = None if verdict.margin_N is None else verdict.margin_N / scale.force
        result.extras.update(extras)
        result.objective = None if result.forces is None else 0.0
        if verdict.force_closure:
            self.force_closure_forces(built, scale, result, ask, problem_class, opts,
                                      settings)
            return result
        if verdict.verdict == "unstable":
            result.status, result.forces, result.objective = "infeasible", None, None
            result.message = result.message if run.status == "infeasible" else None
            if opts["margin"]:
                result.extras["certificate"] = self.farkas(built, stance, scale, run)
            return result
        if verdict.verdict == "marginal":
            if result.forces is not None:
                result.status = "inaccurate"
            result.message = (result.message or
                              "marginal: the margin is zero to the tolerance (1e-9 |f|)")
            return result
        result.status = "optimal"  # the forces prove it
        if opts.get("tie_break") and run.objective is not None:
            self.break_tie(built, scale, result, run.objective, ask, problem_class, opts,
                           settings)
            result.objective = 0.0  # Phase I: any feasible force set; no objective
        return result

    def short_path(self, hot: Hot, stance: Stance, friction: FrictionModel,
                   tolerances: Tolerances) -> Solution | None:
        """The verdict by the short path (:meth:`MarginFormulation.fast_verdict`): a stance
        that the certified answer of its margin problem proves stable or unstable, decided
        and recorded as :meth:`run` decides and records it; the others (marginal stances,
        force closure, the Farkas ray of ``margin=True``, an uncertified answer) take the
        general path."""
        found = self.fast_verdict(hot, stance)
        if found is None:
            return None
        scale, run, verdict, extras = found
        extras["margin"] = None if verdict.margin_N is None else verdict.margin_N / scale.force
        if verdict.verdict == "stable":
            return self.fast_finish(hot, stance, friction, scale, run, extras, 0.0, tolerances)
        if hot.opts["margin"]:
            return None  # the Farkas ray: the general path
        return self.fast_unstable(friction, scale, run, extras, None)

    def batchable(self, friction: FrictionModel, count: int) -> bool:
        """A batch of two stances or more goes through :meth:`solve_batched`."""
        return count >= 2

    def batch_decide(self, built: Built, batch: StanceBatch,
                     values: dict[int, NDArray[np.float64]], out: BatchResult,
                     opts: dict[str, Any], problem_class: str, first: BatchAnswer, route: str,
                     start: float) -> NDArray[np.bool_]:
        """The verdicts of a batch: the margin problem of every stance on the route's kept
        session (:meth:`solve_batched`), the stability proofs over the whole batch at once.

        A stance is decided here as :meth:`run` decides it alone, with the same
        proofs: ``stable`` (status ``optimal``) when its forces, balanced exactly,
        keep every contact more than the tolerance inside friction
        (:func:`forcedist.model.certificates.balanced_margins_batch`), ``unstable``
        (``infeasible``) when the certified dual bound, less its error, lies below
        -tolerance (without ``margin=True``, whose Farkas ray is checked one stance
        at a time).  The others (uncertified answers, marginal stances, collinear
        contacts, force closure) are left to the one-by-one path.
        """
        done = first.done
        F = batch.load_scale
        x0 = np.where(done[:, None], first.x, 0.0)
        forces = self.batch_forces(built, batch, x0)
        lower, decidable, hard = balanced_margins_batch(batch, built.sp.structure.friction,
                                                        forces)
        cert = first.certificate
        # Run.dual_bound and Run.dual_bound_error of each answer, in newtons
        upper = (cert.dual_objective if built.minimise else -cert.dual_objective) * F
        error = dual_bound_error(cert.dual, np.abs(first.data.c).max(axis=1, initial=0.0),
                                 np.abs(x0).sum(axis=1)) * F
        margin_N = first.objective * F
        tol = MARGINAL_TOL * F
        decidable &= hard <= tol  # the balanced forces keep the limits: the margin is a proof
        stable = done & decidable & (lower > tol)
        unstable = done & decidable & ~stable & (upper + error < -tol)
        if opts["margin"]:
            unstable[:] = False  # the Farkas ray: one stance at a time
        tie_route = None
        x = first.x
        if opts.get("tie_break") and stable.any():
            x, tie_route = self.batch_tie_break(built, batch, values, first, stable,
                                                problem_class, opts)
            forces = self.batch_forces(built, batch, np.where(stable[:, None], x, 0.0))
        decided = stable | unstable
        elapsed = (time.perf_counter() - start) / max(int(decided.sum()), 1)
        for mask, route_of_tie in ((stable, tie_route), (unstable, None)):
            rows = np.flatnonzero(mask)
            is_stable = mask is stable
            out.status[rows] = "optimal" if is_stable else "infeasible"
            if is_stable:
                out.forces[rows] = forces[rows]
                out.objective[rows] = 0.0
            records = VerdictRecords(is_stable, lower[rows], upper[rows], margin_N[rows],
                                     F[rows])
            self.batch_records(batch, out, rows, route, route_of_tie, elapsed, first.by[rows],
                               records)
        return decided

    def force_closure_forces(self, built: Built, scale: Scaling, result: Result, ask: Ask,
                             problem_class: str, opts: dict[str, Any],
                             settings: dict[str, Any]) -> None:
        """Forces of the margin problem capped at t = |f| (the margin is unbounded)."""
        program = built.programs.get("capped")
        if program is None:
            t = built.objective
            capped = cp.Problem(cp.Maximize(t), [*built.problem.constraints,
                                                 t <= FORCE_CLOSURE_CAP])
            program = built.program("capped", capped)
        run = self._solve(program, ask, problem_class, opts, settings)
        result.solve_time_s += run.solve_time_s
        forces = built.sp.forces_of(run, scale)
        if run.status == "optimal" and forces is not None:
            result.status, result.forces, result.objective = "optimal", forces, 0.0
            result.message = None
        else:
            result.status, result.forces, result.objective = "inaccurate", forces, None
            result.message = f"force closure, but the capped margin problem gave {run.status}"

    def farkas(self, built: Built, stance: Stance, scale: Scaling, run: Run
               ) -> dict[str, Any]:
        """The Farkas certificate of an unstable stance (see the module docstring)."""
        sp = built.sp
        dual = run.dual(sp.equilibrium)
        if dual is None:
            return {"farkas": None, "note": "the route gave no dual"}
        y = np.asarray(dual, dtype=float)
        w = np.asarray(sp.values[sp.w.id], dtype=float)
        if float(y @ w) > 0:
            y = -y
        twist = twist_of(y, scale)
        check = check_farkas(stance, sp.structure.friction,
                             np.concatenate([twist["linear"], twist["angular"]]))
        return {"farkas": y.tolist(), "twist": twist, "multipliers": sp.limit_multipliers(run),
                "check": check}


_ = MarginVerdict  # re-exported for callers of the verdict

