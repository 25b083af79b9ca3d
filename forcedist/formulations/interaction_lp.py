"""Equilibrating forces plus LP-chosen interaction forces: method (b) of Kumar & Waldron (1990).

The total q = q_e + q_h is method (a)'s equilibrating force set q_e
(equations (6)-(9), :func:`forcedist.formulations.equilibrating.equilibrating_forces`)
plus interaction forces q_h with G q_h = 0 (the null space of equation (3)),
chosen to minimise "the maximum interaction force component" while the total
meets the friction constraints.

The paper does not fix which components.  The choice here: the foot-frame
components ζ of each contact's interaction force q_h,i (the frame of
equation (10), the same measure as method (c)), so that (b) and (c) differ
only in the reference they stay close to; under the cone, the Euclidean
magnitude ||q_h,i|| (frame-free, an SOCP).  The world-frame components would
depend on the heading, and the pairwise F_ij of equation (5) only see the
components along the lines between contacts: on flat ground the vertical
interaction forces of four or more legs (zero sum, zero moment) have every
F_ij = 0 and would go unpenalised.  ``norm`` selects inf, 1 or 2 as for
``min-max-force``.
"""

from __future__ import annotations

from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from forcedist.errors import GeometryError
from forcedist.formulations.base import register
from forcedist.formulations.convex import Scaling, StanceProblem
from forcedist.formulations.equilibrating import equilibrating_forces
from forcedist.formulations.parametrised import (
    Built,
    NormedFormulation,
    norm_at_most,
)
from forcedist.model.friction import FrictionModel
from forcedist.model.stance import Stance


@register
class InteractionLP(NormedFormulation):
    """Equilibrating forces plus the smallest interaction forces that meet friction (method b)."""

    name = "interaction-lp"
    paper = "Kumar & Waldron (1990), method (b), eqs. (5)-(9)"
    problem_class = "LP"
    needs_plane = True
    linear_norm = "inf"

    def declare(self, sp: StanceProblem, opts: dict[str, Any]) -> Built:
        # q_e in world axes and in foot frames: R_i^T (F_i - q_e,i) with both R_i and q_e
        # parameters would be a product of parameters (not DPP).
        q_e = cp.Parameter(3 * sp.n, name="q_e")
        zeta_e = cp.Parameter(3 * sp.n, name="zeta_e")
        t = cp.Variable(name="t")
        norm = opts["norm"]

        def interactions_at_most(bound: cp.Expression) -> list[cp.Constraint]:
            out = list(sp.constraints())
            for i in range(sp.n):
                block = slice(3 * i, 3 * i + 3)
                q_h = sp.force(i) - q_e[block]
                out += norm_at_most(sp.zeta(i) - zeta_e[block], q_h, norm, bound)
            return out

        problem = cp.Problem(cp.Minimize(t), interactions_at_most(t))
        return Built(sp, problem, t, minimise=True, build_time_s=0.0,
                     extra={"q_e": q_e, "zeta_e": zeta_e,
                            "tie_constraints": interactions_at_most})

    def set_parameters(self, built: Built, stance: Stance, scale: Scaling,
                       opts: dict[str, Any]) -> None:
        try:
            q_e = equilibrating_forces(stance)[0] / scale.force
        except np.linalg.LinAlgError as exn:  # e.g. two contacts: eq. (8) is singular
            raise GeometryError(
                "method (a)'s equilibrating forces do not exist for these contacts; "
                "interaction-lp needs three non-collinear contacts") from exn
        built.sp.assign(built.extra["q_e"], q_e.reshape(-1))
        built.sp.assign(built.extra["zeta_e"],
                        np.einsum("nij,nj->ni", built.sp.R_T, q_e).reshape(-1))

    def evaluate(self, stance: Stance, friction: FrictionModel, forces: NDArray[np.float64],
                 **options: Any) -> float:
        q_h = np.asarray(forces) - equilibrating_forces(stance)[0]
        return float(self.force_norms(stance, friction, q_h, **options).max())
