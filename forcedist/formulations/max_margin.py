"""Maximise the smallest distance from the friction side constraints: method (d).

Kumar & Waldron (1990), section 5: "4n slack variables (one for each of the
inequalities in (10) ...) and maximizing the smallest of the variables".  The
side rows are scaled to unit length, so each slack is the Euclidean distance
(N) of a force from one side plane of its pyramid (or k-facet cone); one
common lower bound t on all slacks is the standard epigraph form of "the
smallest of the variables".  Under the cone the slack is the Euclidean
distance to the cone's surface, (mu_i F_n - ||F_t||) / sqrt(1 + mu_i^2).

The same problem, max t s.t. G q = w, every friction slack >= t, the stance's
limits hard, is the stability margin of :mod:`forcedist.formulations.feasibility`:
its optimum t* is the stance's signed margin (:mod:`forcedist.model.certificates`).
:func:`margin_verdict` turns a solve of it into a verdict that needs a proof
either way: ``stable`` when the returned forces, balanced exactly, keep every
contact more than :data:`MARGINAL_TOL` |f| inside its friction set;
``unstable`` when the certified dual bound puts t* below -:data:`MARGINAL_TOL` |f|
(or the hard limits alone cannot balance the load); ``marginal`` otherwise.
Method (d) then reports ``optimal`` for stable stances, ``infeasible`` (the
margin in extras) for unstable ones and ``inaccurate`` for marginal ones.

The problem is bounded unless internal forces can lie strictly inside every
friction set at once (force closure: steep, opposing contacts, a grasp); that
is reported ``unbounded``.  The stance's ``max_normal_force`` limits bound it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from forcedist.formulations.base import Result, register
from forcedist.formulations.convex import Scaling, StanceProblem
from forcedist.formulations.parametrised import (
    PROFILE_OPTION,
    TIE_BREAK_OPTION,
    Ask,
    Built,
    ConvexFormulation,
    Hot,
)
from forcedist.formulations.program import Run
from forcedist.model.certificates import friction_margins, primal_proof
from forcedist.model.friction import FrictionModel
from forcedist.model.solution import Solution, Tolerances
from forcedist.model.stance import Stance
from forcedist.solvers import reliable_solver

#: A stance whose margin lies within this fraction of |f| of zero is ``marginal``.
MARGINAL_TOL = 1e-9


def friction_slacks(stance: Stance, friction: FrictionModel,
                    forces: NDArray[np.float64]) -> NDArray[np.float64]:
    """Smallest slack of each contact's friction rows (N), shape (n,); negative outside."""
    return friction_margins(stance, friction, forces)


def declare_margin(sp: StanceProblem) -> Built:
    """max t s.t. equilibrium, friction slacks >= t (solver units), limits hard."""
    t = cp.Variable(name="margin")
    problem = cp.Problem(cp.Maximize(t), sp.constraints(margin=t))
    return Built(sp, problem, t, minimise=False, build_time_s=0.0)


@dataclass
class MarginVerdict:
    """A stability verdict and what proves it (see the module docstring).

    Attributes
    ----------
    verdict
        ``stable``, ``unstable`` or ``marginal``.
    margin_N
        The margin (N): the certified optimum, or ``None`` (force closure, or
        when the hard limits alone cannot balance the load).
    lower_N, upper_N
        What the proofs give: the balanced forces' smallest margin and the dual
        bound (``None`` where absent).
    force_closure
        True when the margin is unbounded.
    proof
        How the verdict is proved (``"primal"``, ``"dual"``, ``"ray"``...).
    """

    verdict: str
    margin_N: float | None
    lower_N: float | None = None
    upper_N: float | None = None
    force_closure: bool = False
    proof: str | None = None
    notes: dict[str, Any] = field(default_factory=dict)

    def to_extras(self) -> dict[str, Any]:
        out: dict[str, Any] = {"verdict": self.verdict, "margin_N": self.margin_N,
                               "force_closure": self.force_closure,
                               "margin_bounds_N": [self.lower_N, self.upper_N],
                               "verdict_proof": self.proof}
        out.update(self.notes)
        return out


def margin_verdict(stance: Stance, friction: FrictionModel, run: Run,
                   forces: NDArray[np.float64] | None, scale: Scaling,
                   reference: Run | None = None) -> MarginVerdict:
    """Decide a stance's stability from a solve of the margin problem.

    ``reference``, a certified native solve of the same problem, supplies the
    dual bound when ``run``'s (another route's, or a loose one) cannot decide.
    ``unstable`` needs the bound to stay below -tol after its own error
    (:attr:`forcedist.formulations.program.Run.dual_bound_error`).
    """
    tol = MARGINAL_TOL * stance.load_scale
    if run.status == "unbounded":
        return MarginVerdict("stable", None, force_closure=True,
                             proof="ray" if run.proved else "confirmed")
    if run.status == "infeasible":
        # t is free: only the hard limits with equilibrium can be infeasible
        return MarginVerdict("unstable", None, proof="ray" if run.proved else "confirmed",
                             notes={"hard_limits_infeasible": True})
    lower = None
    if forces is not None:
        proof = primal_proof(stance, friction, forces)
        lower = proof.margin_N if proof.hard_violation_N <= tol else None
    # the dual bound: with two, the tightest once its error is added; the error itself
    # only where a verdict needs it (a stable stance's proof is primal)
    sources = [s for s in (run, reference) if s is not None and s.dual_bound is not None]
    best = (min(sources, key=lambda s: (s.dual_bound or 0.0) + s.dual_bound_error)
            if len(sources) > 1 else sources[0] if sources else None)
    upper = None if best is None or best.dual_bound is None else best.dual_bound * scale.force
    optimum = run.objective if run.status == "optimal" else (
        reference.objective if reference is not None and reference.status == "optimal"
        else run.objective)
    margin_N = None if optimum is None else optimum * scale.force
    if run.status == "optimal" and not run.native and lower is not None:
        margin_N = lower  # a route without a certificate: its forces' own margin
    if lower is not None and lower > tol:
        return MarginVerdict("stable", margin_N, lower, upper, proof="primal")
    if (upper is not None and best is not None
            and upper + best.dual_bound_error * scale.force < -tol):
        return MarginVerdict("unstable", margin_N, lower, upper, proof="dual")
    return MarginVerdict("marginal", margin_N, lower, upper)


class MarginFormulation(ConvexFormulation):
    """The margin problem's solve and verdict, shared by methods (d) and (e)."""

    problem_class = "LP"

    def declare(self, sp: StanceProblem, opts: dict[str, Any]) -> Built:
        return declare_margin(sp)

    def takes_short_path(self) -> bool:
        return True

    def fast_verdict(self, hot: Hot, stance: Stance
                     ) -> tuple[Scaling, Run, MarginVerdict, dict[str, Any]] | None:
        """The short path's verdict (:meth:`ConvexFormulation.short_path`): the certified
        margin answer, its verdict by :func:`margin_verdict` and the records
        :meth:`solve_margin` keeps of it; ``None`` without a certified answer or for a
        stance it leaves undecided (marginal, force closure): the general path's."""
        begun = self.fast_start(hot, stance)
        if begun is None:
            return None
        scale, run = begun
        built = hot.built
        verdict = margin_verdict(stance, built.sp.structure.friction, run,
                                 built.sp.forces_of(run, scale), scale)
        if verdict.verdict == "marginal" or verdict.force_closure:
            return None
        extras = self.certificate_extras(run)
        extras.update(verdict.to_extras())
        return scale, run, verdict, extras

    def fast_unstable(self, friction: FrictionModel, scale: Scaling, run: Run,
                      extras: dict[str, Any], message: str | None) -> Solution:
        """An unstable stance's answer on the short path: ``infeasible``, no forces."""
        extras["scale"] = scale.to_dict()
        extras["cached"] = True
        return Solution(self.name, friction.name, run.solver, "infeasible", None, None, {},
                        False, {}, run.solve_time_s, 0.0, extras, message)

    def solve_margin(self, built: Built, stance: Stance, scale: Scaling, ask: Ask,
                     problem_class: str, opts: dict[str, Any], settings: dict[str, Any]
                     ) -> tuple[Run, Result, MarginVerdict]:
        """Solve the margin problem and decide the verdict (a reliable native solve
        supplies the dual bound when the route asked gives none)."""
        run = self._solve(built.program(), ask, problem_class, opts, settings)
        result = self.result_from(built, scale, run)
        reference = None
        friction = built.sp.structure.friction
        verdict = margin_verdict(stance, friction, run, result.forces, scale)
        reliable = reliable_solver(problem_class)
        if verdict.verdict == "marginal" and run.solver != reliable:
            reference = built.program().solve(reliable, problem_class,
                                              opts.get("profile", "default"), settings)
            verdict = margin_verdict(stance, friction, run, result.forces, scale, reference)
            if verdict.verdict != "marginal":
                result.extras["certified_by"] = f"{reliable} (dual bound)"
        return run, result, verdict


@register
class MaxMargin(MarginFormulation):
    """Maximise the smallest distance of the forces from the friction side constraints."""

    name = "max-margin"
    paper = "Kumar & Waldron (1990), method (d), section 5"
    problem_class = "LP"
    options = {**TIE_BREAK_OPTION, **PROFILE_OPTION}

    def run(self, built: Built, stance: Stance, scale: Scaling, ask: Ask,
            problem_class: str, opts: dict[str, Any], settings: dict[str, Any]) -> Result:
        run, result, verdict = self.solve_margin(built, stance, scale, ask, problem_class,
                                                 opts, settings)
        result.extras.update(verdict.to_extras())
        if run.status == "unbounded":
            result.status, result.forces, result.objective = "unbounded", None, None
            return result
        if verdict.verdict == "unstable":
            result.status, result.forces, result.objective = "infeasible", None, None
            result.message = (f"unstable: the margin is {verdict.margin_N:.6g} N"
                              if verdict.margin_N is not None else "unstable")
            return result
        if verdict.verdict == "marginal":
            result.status = "inaccurate" if result.forces is not None else result.status
            result.message = result.message or "marginal: the margin is zero to the tolerance"
            return result
        optimum = run.objective
        if result.status == "optimal" and not run.native:
            optimum = self.certify(built, stance, scale, run, result, problem_class, opts,
                                   settings)
        if result.status == "optimal" and opts.get("tie_break") and optimum is not None:
            self.break_tie(built, scale, result, optimum, ask, problem_class, opts, settings)
        if result.status == "optimal" and result.objective is not None:
            result.extras["margin_N"] = result.objective  # the certified value
        return result

    def short_path(self, hot: Hot, stance: Stance, friction: FrictionModel,
                   tolerances: Tolerances) -> Solution | None:
        """Method (d) by the short path (:meth:`MarginFormulation.fast_verdict`): a stance
        the certified margin answer proves stable or unstable, decided and recorded as
        :meth:`run` does; the others take the general path."""
        found = self.fast_verdict(hot, stance)
        if found is None:
            return None
        scale, run, verdict, extras = found
        if verdict.verdict == "unstable":
            message = (f"unstable: the margin is {verdict.margin_N:.6g} N"
                       if verdict.margin_N is not None else "unstable")
            return self.fast_unstable(friction, scale, run, extras, message)
        assert run.objective is not None
        objective = run.objective * self.objective_scale(scale)
        extras["margin_N"] = objective  # the certified value
        return self.fast_finish(hot, stance, friction, scale, run, extras, objective,
                                tolerances)

    def evaluate(self, stance: Stance, friction: FrictionModel, forces: NDArray[np.float64],
                 **options: Any) -> float:
        return float(friction_slacks(stance, friction, forces).min())
