"""Minimise the largest friction ratio (maximise the smallest cos φ): Table 1 of Kumar & Waldron.

Table 1's first objective, -min_i F_i·n_i / |F_i|, is quasi-convex.  The
ratio minimised is max_i r_i over loaded contacts, with r_i the friction
model's own measure (:meth:`forcedist.model.friction.FrictionModel.ratio`):
the largest foot-frame facet component over the normal, max_j u_j·ζ_t / ζ_z,
under pyramid and polyhedral friction (for the pyramid, the largest of
|ζ_x|, |ζ_y| over ζ_z), and ||ζ_t|| / ζ_z = tan φ under the cone.

Solved by bisection on r over one cached, parametrised problem: for a bound
r, the largest uniform slack s on the unit rows u_j·ζ_t <= min(r, mu'_i) ζ_z
(cone: ||ζ_t|| + s <= min(r, mu_i) ζ_z), with equilibrium and limits, s <= 1
(the load).  r is feasible iff s* >= 0.  The slack form is always feasible,
so every step is a well-posed LP (SOCP) with an optimum instead of a
near-degenerate feasibility problem whose status solvers get wrong close to
the boundary.  The caps min(r, mu'_i) include the friction constraints.
r * n_i would be a product of parameters (not DPP), so the derived rows
U T_i - r n_i (cone: r n_i) are the parameters.  The bracket starts at
[0, max_i mu'_i] and stops when its width is at most ``tol`` (default 1e-4,
absolute on the ratio): 12 steps after the first solve for mu = 0.4.  The
objective is the largest ratio of the returned forces, which lies in the
final bracket (up to the solver's tolerance).

The bracket is certified: its upper end by the returned forces themselves
(verified, their largest ratio is the objective), its lower end by a dual
bound showing that the slack problem at r = lo has a negative optimum (the
certificate of the step that set lo on a native route; otherwise one more
solve on the reliable native route).  ``extras["bracket_certified"]`` says so;
an uncertified lower end makes the answer ``inaccurate``.
"""

from __future__ import annotations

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

DEFAULT_TOL = 1e-4


@register
class MinFrictionAngle(ConvexFormulation):
    """Minimise the largest tangential-to-normal force ratio (bisection on cached problems)."""

    name = "min-friction-angle"
    paper = "Kumar & Waldron (1990), Table 1 (maximise min F_i·n_i/|F_i|)"
    problem_class = "LP"
    objective_unit = "1"
    single_solve = False
    options = {"tol": f"bisection bracket width on the ratio (default {DEFAULT_TOL})",
               **PROFILE_OPTION}

    def resolve(self, friction: FrictionModel, options: dict[str, Any]) -> dict[str, Any]:
        opts = super().resolve(friction, options)
        tol = option_float(opts.get("tol", DEFAULT_TOL), "tol")
        if not 1e-9 <= tol <= 0.1:
            raise OptionError(f"tol must lie in [1e-9, 0.1], got {tol}")
        opts["tol"] = tol
        return opts

    def declare(self, sp: StanceProblem, opts: dict[str, Any]) -> Built:
        slack = cp.Variable(name="slack")
        cons = [sp.equilibrium, *sp.limits, slack <= 1]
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
             ) -> tuple[Run, bool | None, NDArray[np.float64] | None]:
        """One bisection step: the solve, whether r is feasible (None: unknown), the forces."""
        self.set_ratio(built, stance, r)
        run = self._solve(built.program(), ask, problem_class, opts, settings)
        value = run.objective
        if run.status != "optimal" or value is None:
            return run, None, None
        feasible = value >= 0.0
        return run, feasible, built.sp.forces_of(run, scale) if feasible else None

    def run(self, built: Built, stance: Stance, scale: Scaling, ask: Ask,
            problem_class: str, opts: dict[str, Any], settings: dict[str, Any]) -> Result:
        friction = built.sp.structure.friction
        lo, hi = 0.0, float(np.max(friction.coefficient(stance.mus)))
        args = (ask, problem_class, opts, settings)
        run, feasible, best = self.step(built, stance, scale, hi, *args)
        total, solves = run.solve_time_s, 1
        if feasible is None or best is None:
            status = "infeasible" if feasible is False else run.status
            forces = built.sp.forces_of(run, scale) if status == "inaccurate" else None
            if status == "optimal" or (status == "inaccurate" and forces is None):
                status = "error"
            value = None if forces is None else self.evaluate(stance, friction, forces)
            return Result(status, forces, value, solver=run.solver, solve_time_s=total,
                          message=run.message)
        status, message = "optimal", None
        asked = None
        lo_bound: float | None = None  # the dual bound on the slack at r = lo
        while hi - lo > opts["tol"]:
            mid = 0.5 * (lo + hi)
            run, feasible, forces = self.step(built, stance, scale, mid, *args)
            total += run.solve_time_s
            solves += 1
            if run.asked:  # another route supplied this step's answer: say so
                asked, message = run.asked, run.message
            if feasible and forces is not None:
                hi, best = mid, forces
            elif feasible is False:
                lo, lo_bound = mid, run.dual_bound
            else:
                status = "inaccurate"
                message = f"bisection stopped: solver status {run.status} at ratio {mid:.6g}"
                break
        certified = lo == 0.0 or (lo_bound is not None and lo_bound < 0.0)
        if not certified and status == "optimal":
            self.set_ratio(built, stance, lo)
            check = built.program().solve(reliable_solver(problem_class), problem_class,
                                          opts.get("profile", "default"), settings)
            bound = check.dual_bound
            certified = check.status == "optimal" and bound is not None and bound < 0.0
            if not certified:
                status = "inaccurate"
                message = f"the bracket's lower end {lo:.6g} could not be certified"
        value = self.evaluate(stance, friction, best)
        extras: dict[str, Any] = {"bracket": [lo, hi], "tol": opts["tol"], "solves": solves,
                                  "bracket_certified": certified,
                                  "min_cos_friction_angle": float(1.0 / np.sqrt(1.0 + value**2))}
        if asked:
            extras["asked"] = asked
        return Result(status, best, value, run.solver, solve_time_s=total, message=message,
                      extras=extras)

    def evaluate(self, stance: Stance, friction: FrictionModel, forces: NDArray[np.float64],
                 **options: Any) -> float:
        zeta = np.matmul(stance.axes, np.asarray(forces, dtype=float)[:, :, None])[:, :, 0]
        loaded = zeta[:, 2] > LOADED_FRACTION * stance.load_scale
        ratios = friction.ratio(zeta)[loaded]
        return float(ratios.max()) if ratios.size else 0.0
