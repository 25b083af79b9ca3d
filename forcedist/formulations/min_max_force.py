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
from forcedist.formulations.parametrised import Built, NormedFormulation, norm_at_most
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
        norm = opts["norm"]

        def forces_at_most(bound: cp.Expression) -> list[cp.Constraint]:
            return [*sp.constraints(), *(c for i in range(sp.n) for c in norm_at_most(
                sp.zeta(i), sp.force(i), norm, bound))]

        problem = cp.Problem(cp.Minimize(t), forces_at_most(t))
        return Built(sp, problem, t, minimise=True, build_time_s=0.0,
                     extra={"tie_constraints": forces_at_most})

    def evaluate(self, stance: Stance, friction: FrictionModel, forces: NDArray[np.float64],
                 **options: Any) -> float:
        return float(self.force_norms(stance, friction, forces, **options).max())
