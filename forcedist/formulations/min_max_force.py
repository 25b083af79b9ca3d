"""Minimise the largest contact force: method (c) and Table 1 of Kumar & Waldron (1990).

With the pyramid (or any polyhedral cone) the paper's LP minimises the
largest foot-frame force component max_i ||ζ_i||_inf (method (c), with the
pyramid of equation (10)); under the exact cone, Table 1's objective is the
largest magnitude max_i ||F_i|| (an SOCP).  The ``norm`` option picks either
measure (or the foot-frame 1-norm) under any friction model, so a study can
compare friction models at the same norm.
"""

from __future__ import annotations

from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from forcedist.formulations.base import register
from forcedist.formulations.convex import StanceProblem
from forcedist.formulations.parametrised import (
    Built,
    NormedFormulation,
    component_norm,
)
from forcedist.formulations.program import Program
from forcedist.model.friction import FrictionModel
from forcedist.model.stance import Stance


@register
class MinMaxForce(NormedFormulation):
    """Minimise the largest contact force (largest foot-frame component, or magnitude)."""

    name = "min-max-force"
    paper = "Kumar & Waldron (1990), method (c) and Table 1"
    problem_class = "LP"
    linear_norm = "inf"

    def declare(self, sp: StanceProblem, opts: dict[str, Any]) -> Built:
        t = cp.Variable(name="t")
        problem = cp.Problem(cp.Minimize(t), [*sp.constraints(),
                                              *self.bounds(sp, opts["norm"], t)])
        return Built(sp, problem, t, minimise=True, build_time_s=0.0,
                     extra={"norm": opts["norm"]})

    @staticmethod
    def bounds(sp: StanceProblem, norm: str, t: cp.Expression) -> list[cp.Constraint]:
        """Every contact's force, measured by ``norm``, at most t.

        With norm inf, max_i ||zeta_i||_inf <= t is declared as the components' own
        bounds, -t <= zeta_ij <= t: the same constraint without the epigraph variable of
        each contact's norm that cvxpy would add beside t (LP (c) on six contacts: 66 rows
        and 19 columns against 72 and 25; forcedist's simplex 38 % faster cold, 27 % warm).
        """
        if norm == "inf":
            return [c for i in range(sp.n) for c in (sp.zeta(i) <= t, -sp.zeta(i) <= t)]
        return [component_norm(sp.zeta(i), sp.force(i), norm) <= t for i in range(sp.n)]

    def tie_program(self, built: Built) -> Program:
        """The tie-break over the forces alone: min ||q||^2 with every contact's force at
        most the bound.  The base's program keeps t beside the bound (t <= bound and the
        forces at most t); the bounds only loosen as t grows, so the forces it allows are
        these, and its optimum is this one.  Without t the objective is strictly convex in
        every variable of norm inf's QP (DAQP then takes no proximal iterations)."""
        program = built.programs.get("tie_break")
        if program is None:
            bound = cp.Parameter(name="objective_bound")
            sp = built.sp
            tie = cp.Problem(cp.Minimize(cp.sum_squares(sp.q)),
                             [*sp.constraints(), *self.bounds(sp, built.extra["norm"], bound)])
            built.extra["objective_bound"] = bound
            program = built.program("tie_break", tie)
        return program

    def evaluate(self, stance: Stance, friction: FrictionModel, forces: NDArray[np.float64],
                 **options: Any) -> float:
        return float(self.force_norms(stance, friction, forces, **options).max())
