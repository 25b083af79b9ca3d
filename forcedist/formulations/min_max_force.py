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
        if opts["norm"] == "inf":
            # max_i ||zeta_i||_inf <= t as the components' own bounds, -t <= zeta_ij <= t:
            # the same problem, without the epigraph variable of each contact's norm that
            # cvxpy would add beside t (LP (c) on six contacts: 66 rows and 19 columns
            # against 72 and 25; forcedist's simplex 38 % faster cold, 27 % warm)
            bounds = [c for i in range(sp.n) for c in (sp.zeta(i) <= t, -sp.zeta(i) <= t)]
        else:
            bounds = [component_norm(sp.zeta(i), sp.force(i), opts["norm"]) <= t
                      for i in range(sp.n)]
        problem = cp.Problem(cp.Minimize(t), [*sp.constraints(), *bounds])
        return Built(sp, problem, t, minimise=True, build_time_s=0.0)

    def evaluate(self, stance: Stance, friction: FrictionModel, forces: NDArray[np.float64],
                 **options: Any) -> float:
        return float(self.force_norms(stance, friction, forces, **options).max())
