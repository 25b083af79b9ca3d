"""Minimise the largest friction ratio (maximise the smallest cos φ): Table 1 of Kumar & Waldron.

Table 1's first objective, -min_i F_i·n_i / |F_i|, is quasi-convex.  The
ratio minimised is max_i r_i over loaded contacts, with r_i the friction
model's own measure (:meth:`forcedist.model.friction.FrictionModel.ratio`):
the largest foot-frame facet component over the normal, max_j u_j·ζ_t / ζ_z,
under pyramid and polyhedral friction (for the pyramid, the largest of
|ζ_x|, |ζ_y| over ζ_z), and ||ζ_t|| / ζ_z = tan φ under the cone.

Solved on one cached, parametrised problem by a search on r: for a bound r,
the largest uniform slack s on the unit rows u_j·ζ_t <= min(r, mu'_i) ζ_z
(cone: ||ζ_t|| + s <= min(r, mu_i) ζ_z), with equilibrium and limits, s <= 1
(the load).  r is feasible iff s* >= 0.  The slack form is always feasible,
so every step is a well-posed LP (SOCP) with an optimum instead of a
near-degenerate feasibility problem whose status solvers get wrong close to
the boundary.  The caps min(r, mu'_i) include the friction constraints.
r * n_i would be a product of parameters (not DPP), so the derived rows
U T_i - r n_i (cone: r n_i) are the parameters.

The bracket starts at [0, max_i mu'_i].  A feasible step's forces set the
upper end to their own largest ratio (at most the bound they were solved for:
forces that exceed it by more than 1e-5 make the answer ``inaccurate``); an
infeasible step sets the lower end.  The next bound is the secant root of s*(r)
(it grows with r) between the last infeasible and feasible steps, with the
Illinois correction, kept inside the middle 90 % of the bracket; about 11 solves
close it to ``tol`` (default 1e-7, relative: hi - lo <= tol hi; an upper end below
1e-6 is a zero ratio and stops the search), where plain bisection would take 22.  An
unproved negative slack (its optimum is exactly 0 over a range of bounds when every
best distribution unloads a contact) is judged by the step's forces.  The objective
is the upper end: the largest ratio of
the returned forces.

The bracket is certified: its upper end by the returned forces themselves
(verified, their largest ratio is the objective), its lower end by a dual
bound, with its own error, showing that the slack problem at r = lo has a
negative optimum.  Close to the optimum that slack is too small to prove
(about 1e-8 under the cone), so the certified bracket ``extras["bracket"]``
may be wider than the search's: it must be within 1e-5 (relative) of the
objective, else one more solve on the reliable native route at
r = hi (1 - 1e-5), at its high-accuracy profile, must prove it.
``extras["bracket_certified"]`` says so; an uncertified bracket makes the answer
``inaccurate``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from forcedist.errors import OptionError
from forcedist.formulations.base import Result, option_float, register
from forcedist.formulations.convex import Scaling, StanceProblem
from forcedist.formulations.parametrised import PROFILE_OPTION, Ask, Built, ConvexFormulation
from forcedist.formulations.program import Run
from forcedist.model.friction import FrictionModel, Polyhedral
from forcedist.model.metrics import LOADED_FRACTION
from forcedist.model.stance import Stance
from forcedist.solvers import reliable_solver

DEFAULT_TOL = 1e-7
#: How far a step's forces may exceed the ratio bound they were solved for (relative)
#: before that step's "optimal" is refused: a contact loaded with 1e-3 of the load
#: turns the solver's 1e-9 on the cone into 1e-6 on its ratio.
CAP_TOL = 1e-5
#: The certified bracket (its lower end proved by a dual bound) is at most this wide,
#: relative, or ``tol`` when wider: closer to the optimum the cone's slack (-1e-8) is
#: not told from zero by the dual bound's error.
CERTIFY_TOL = 1e-5
#: A ratio this small is zero (no tangential force needed): the search stops once its
#: upper end is below it.  A ratio is not told more finely than this: the solvers'
#: 1e-9 of the load on a contact carrying 1e-3 of it is 1e-6 on its ratio; and a
#: bound r weighs the normal force by r in its rows (two opposite rows of one
#: contact make a wedge as thin as r, and a working set with both is as
#: ill-conditioned as 1/r).
ZERO_RATIO = 1e-6
#: How far (relative) the forces of a step with an unproved negative slack may exceed
#: its bound and still prove it feasible: rounding only (a vertex's ratio is exact to
#: about 1e-15; an interior point's forces just below the optimum exceed it by 1e-8).
ROUNDING = 1e-9
#: Solves of one bracket at most (the secant closes a 1e-7 bracket in 10-16).
MAX_SOLVES = 60


def negative_slack(run: Run) -> bool:
    """Whether ``run`` proves the slack problem's optimum negative (its certified dual
    bound, with the bound's own error, below zero)."""
    bound = run.dual_bound
    return bound is not None and bound + run.dual_bound_error < 0.0


@dataclass
class Step:
    """One solve of the slack problem at ratio bound ``r``.

    ``feasible``: the slack is >= 0 and the forces keep every ratio within the bound
    (``value``, their largest ratio, certifies an upper end); ``False``: a negative
    slack (a lower end, certified by the run's dual bound); ``None``: no answer to
    use.
    """

    r: float
    run: Run
    feasible: bool | None
    slack: float | None
    forces: NDArray[np.float64] | None
    value: float = math.inf


@register
class MinFrictionAngle(ConvexFormulation):
    """Minimise the largest tangential-to-normal force ratio (bisection on cached problems)."""

    name = "min-friction-angle"
    paper = "Kumar & Waldron (1990), Table 1 (maximise min F_i·n_i/|F_i|)"
    problem_class = "LP"
    objective_unit = "1"
    single_solve = False
    options = {"tol": "relative width of the certified bracket on the ratio, "
                      f"(hi - lo) <= tol hi; ratios below 1e-6 are zero (default {DEFAULT_TOL:g})",
               **PROFILE_OPTION}

    def resolve(self, friction: FrictionModel, options: dict[str, Any]) -> dict[str, Any]:
        opts = super().resolve(friction, options)
        tol = option_float(opts.get("tol", DEFAULT_TOL), "tol")
        if not 1e-10 <= tol <= 0.1:
            raise OptionError(f"tol must lie in [1e-10, 0.1], got {tol}")
        opts["tol"] = tol
        return opts

    def declare(self, sp: StanceProblem, opts: dict[str, Any]) -> Built:
        slack = cp.Variable(name="slack")
        # unilateral contacts stated outright: the ratio rows weigh the normal force by
        # the bound r, so near r = 0 they alone let a solver's tolerance pull
        normal = cp.hstack([sp.frames[3 * i + 2, :] @ sp.force(i) for i in range(sp.n)])
        cons = [sp.equilibrium, *sp.limits, slack <= 1, normal >= 0]
        if sp.linear:
            k = sp.k
            ratio = cp.Parameter((k * sp.n, 3), name="P")
            lhs = cp.hstack([ratio[k * i : k * (i + 1), :] @ sp.force(i) for i in range(sp.n)])
            cons.append(lhs + slack <= 0)
        else:
            ratio = cp.Parameter((sp.n, 3), name="rn")
            cons += [cp.SOC(ratio[i, :] @ sp.force(i) - slack, sp.tangent(i) @ sp.force(i))
                     for i in range(sp.n)]
        problem = cp.Problem(cp.Maximize(slack), cons)
        return Built(sp, problem, slack, minimise=False, build_time_s=0.0,
                     extra={"ratio": ratio})

    def set_ratio(self, built: Built, stance: Stance, r: float) -> None:
        """Set the ratio rows for a bound r (capped by each contact's coefficient)."""
        friction = built.sp.structure.friction
        caps = np.minimum(r, friction.coefficient(stance.mus))
        if isinstance(friction, Polyhedral):
            T = built.sp.R_T[:, :2, :]  # (n, 2, 3) foot x, y axes
            rows = np.matmul(friction.directions, T)
            rows -= caps[:, None, None] * stance.normals[:, None, :]
            rows /= np.sqrt(1.0 + caps * caps)[:, None, None]  # unit rows (orthonormal axes)
            built.sp.assign(built.extra["ratio"], rows.reshape(-1, 3))
        else:
            built.sp.assign(built.extra["ratio"], caps[:, None] * stance.normals)

    def step(self, built: Built, stance: Stance, scale: Scaling, r: float, ask: Ask,
             problem_class: str, opts: dict[str, Any], settings: dict[str, Any]
             ) -> Step:
        """One solve of the slack problem at ratio bound ``r`` (see :class:`Step`)."""
        self.set_ratio(built, stance, r)
        run = self._solve(built.program(), ask, problem_class, opts, settings)
        slack = run.objective
        if run.status != "optimal" or slack is None:
            return Step(r, run, None, None, None)
        if slack < 0.0 and negative_slack(run):
            return Step(r, run, False, slack, None)
        forces = built.sp.forces_of(run, scale)
        friction = built.sp.structure.friction
        if slack < 0.0:
            # a negative slack its dual bound cannot prove: the slack's optimum is 0 on
            # a whole interval of bounds when every best distribution unloads a contact
            # (its rows cap the uniform slack at 0), and a solver's vertex there has
            # either sign.  The forces decide: within the bound and pulling nowhere,
            # they are the upper end's certificate.
            if forces is not None and not self.pulls(stance, forces):
                value = self.evaluate(stance, friction, forces)
                if value <= r * (1.0 + ROUNDING):
                    return Step(r, run, True, slack, forces, value)
            return Step(r, run, False, slack, None)
        if forces is None:
            return Step(r, run, None, slack, None)
        value = self.evaluate(stance, friction, forces)
        if value > r * (1.0 + CAP_TOL) + ZERO_RATIO:
            # the route's forces break the very bound they were solved for: its
            # "optimal" is off by more than the bracket can use
            run.message = (f"{run.solver}'s forces at ratio bound {r:.9g} have ratio "
                           f"{value:.9g}: not within {CAP_TOL:g} of the bound")
            return Step(r, run, None, slack, None)
        return Step(r, run, True, slack, forces, value)

    @staticmethod
    def pulls(stance: Stance, forces: NDArray[np.float64]) -> bool:
        """Whether a contact of ``forces`` pulls (a normal component below -1e-6 of the
        load): such forces prove no bound feasible."""
        normal = np.einsum("ij,ij->i", stance.normals, forces)
        return bool(normal.min() < -LOADED_FRACTION * stance.load_scale)

    def run(self, built: Built, stance: Stance, scale: Scaling, ask: Ask,
            problem_class: str, opts: dict[str, Any], settings: dict[str, Any]) -> Result:
        friction = built.sp.structure.friction
        args = (ask, problem_class, opts, settings)
        first = self.step(built, stance, scale, float(np.max(friction.coefficient(
            stance.mus))), *args)
        total, solves = first.run.solve_time_s, 1
        if not first.feasible or first.forces is None:
            run = first.run
            status = "infeasible" if first.feasible is False else run.status
            forces = built.sp.forces_of(run, scale) if status == "inaccurate" else None
            if status == "optimal" or (status == "inaccurate" and forces is None):
                status = "inaccurate" if forces is not None else "error"
            value = None if forces is None else self.evaluate(stance, friction, forces)
            return Result(status, forces, value, solver=run.solver, solve_time_s=total,
                          message=run.message)
        best, hi = first.forces, first.value  # hi: certified by the forces themselves
        top = min(first.r, hi)        # the search's upper end: the least feasible bound
        status, message, asked = "optimal", None, first.run.asked
        lo = proved = 0.0             # 0 needs no proof (a ratio is never negative)
        below: Step | None = None     # the last infeasible step (negative slack)
        above: Step = first           # the last feasible step (its slack >= 0)
        side = 0                      # Illinois: which end the last two steps replaced
        tol = opts["tol"]
        while top - lo > tol * top and top > ZERO_RATIO:
            r = self.next_ratio(lo, top, below, above, side)
            step = self.step(built, stance, scale, r, *args)
            total += step.run.solve_time_s
            solves += 1
            if step.run.asked:  # another route supplied this step's answer: say so
                asked, message = step.run.asked, step.run.message
            if step.feasible and step.forces is not None:
                if step.value < hi:
                    hi, best = step.value, step.forces
                top = min(top, r, step.value)
                above, side = step, (side - 1 if side <= 0 else -1)
            elif step.feasible is False:
                lo = r
                if negative_slack(step.run):
                    proved = r
                below, side = step, (side + 1 if side >= 0 else 1)
            else:
                status = "inaccurate"
                message = step.run.message or (f"bisection stopped: solver status "
                                               f"{step.run.status} at ratio {r:.9g}")
                break
            if solves >= MAX_SOLVES:
                status = "inaccurate"
                message = (f"the bracket [{lo:.9g}, {top:.9g}] did not close to {tol:g} "
                           f"(relative) in {MAX_SOLVES} solves")
                break
        # a search stopped at a zero ratio: its forces may exceed the bound they were
        # solved for by ZERO_RATIO, so the objective is within twice that of zero
        certified = hi - proved <= max(tol, CERTIFY_TOL) * hi or hi <= 2.0 * ZERO_RATIO
        if not certified and status == "optimal":
            # the last infeasible bounds were too close to the optimum for their dual
            # bounds to prove a negative slack: one proof a little further below
            r = hi * (1.0 - CERTIFY_TOL)
            self.set_ratio(built, stance, r)
            # at the reliable route's tightest profile: its dual residual decides whether
            # a slack of -1e-8 is told from zero
            check = built.program().solve(reliable_solver(problem_class), problem_class,
                                          "high_accuracy", settings)
            total += check.solve_time_s
            solves += 1
            certified = check.status == "optimal" and negative_slack(check)
            if certified:
                proved = r
            else:
                status = "inaccurate"
                message = (f"no ratio bound below {hi:.9g} by {CERTIFY_TOL:g} (relative) "
                           "could be proved infeasible")
        extras: dict[str, Any] = {"bracket": [proved, hi], "tol": tol, "solves": solves,
                                  "bracket_certified": certified,
                                  "min_cos_friction_angle": float(1.0 / np.sqrt(1.0 + hi**2))}
        if asked:
            extras["asked"] = asked
        return Result(status, best, hi, above.run.solver, solve_time_s=total,
                      message=message, extras=extras)

    @staticmethod
    def next_ratio(lo: float, hi: float, below: Step | None, above: Step, side: int
                   ) -> float:
        """The next ratio bound: the secant root of the slack between the last infeasible
        and feasible steps (the slack grows with the bound), with the Illinois halving
        of an end kept twice, safeguarded into the middle 90 % of [lo, hi]; bisection
        until an infeasible step is known."""
        width = hi - lo
        if below is None or below.slack is None or above.slack is None:
            return lo + 0.5 * width
        s_lo, s_hi = below.slack, above.slack
        if side >= 2:
            s_hi *= 0.5 ** (side - 1)
        elif side <= -2:
            s_lo *= 0.5 ** (-side - 1)
        r = below.r - s_lo * (above.r - below.r) / (s_hi - s_lo) if s_hi > s_lo else hi
        return float(min(max(r, lo + 0.05 * width), hi - 0.05 * width))

    def evaluate(self, stance: Stance, friction: FrictionModel, forces: NDArray[np.float64],
                 **options: Any) -> float:
        zeta = np.matmul(stance.axes, np.asarray(forces, dtype=float)[:, :, None])[:, :, 0]
        loaded = zeta[:, 2] > LOADED_FRACTION * stance.load_scale
        ratios = friction.ratio(zeta)[loaded]
        return float(ratios.max()) if ratios.size else 0.0
