"""The variable-compliance method: method (f), equations (12)-(14) of Kumar & Waldron (1990).

Legs are linear springs and the body is rigid, so the contact forces follow
from six small body displacements (equations (11)-(12)).  With k_ix = k_iy
the in-plane forces are those of equation (7); along the wrench axis the
forces are F_iz = k_i (Δz + y_i ∂Θx - x_i ∂Θy) (equations (13)-(14)).

The paper gives the stiffness rule only in words: "the larger the angle
between the wrench axis and the foothold normal, the lower the stiffness".
The default rule here makes that explicit: a load along the wrench axis,
at angle θ_i to the normal of contact i, keeps a friction margin
mu_i cos θ_i - sin θ_i, so

    k_i = max(k_min, cos θ_i - sin θ_i / mu_i)

which is 1 for a foothold normal to the wrench axis and falls to the floor
k_min (default 0.05) at the friction angle atan(mu_i).  Equal angles (even
terrain) give equal stiffnesses and hence method (a) exactly.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from forcedist.errors import OptionError
from forcedist.formulations.base import (
    BatchResult,
    Formulation,
    Result,
    option_float,
    register,
)
from forcedist.formulations.equilibrating import (
    _batch_result,
    _equilibrating_c,
    batch_wrench_frames,
    equilibrating_forces,
)
from forcedist.model.batch import ExtrasColumns
from forcedist.model.friction import FrictionModel
from forcedist.model.grasp import wrench_frame
from forcedist.model.stance import Stance, float_array
from forcedist.model.stance_batch import StanceBatch

#: Largest ratio between two leg stiffnesses (equation (13) stays well conditioned).
MAX_STIFFNESS_RATIO = 1e8

StiffnessRule = Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]


def friction_margin_stiffness(
    angles: NDArray[np.float64], mu: NDArray[np.float64], floor: float = 0.05
) -> NDArray[np.float64]:
    """Default stiffness rule: k_i = max(floor, cos θ_i - sin θ_i / mu_i)."""
    return np.maximum(floor, np.cos(angles) - np.sin(angles) / mu)


def _margin_stiffness_c(cosines: NDArray[np.float64], mu: NDArray[np.float64],
                        floor: float) -> NDArray[np.float64]:
    """:func:`friction_margin_stiffness` (the stiffnesses k_i of equations (13)-(14)) from
    cos θ_i in [-1, 1] (overwritten), without the angles: sin θ = sqrt(1 - cos^2 θ) for θ in
    [0, π]."""
    sine = np.multiply(cosines, cosines)
    np.subtract(1.0, sine, out=sine)
    np.sqrt(sine, out=sine)
    sine /= mu
    cosines -= sine
    return np.maximum(cosines, floor, out=cosines)


def axis_angles(stance: Stance) -> NDArray[np.float64]:
    """Angle (rad) between the wrench axis and each foothold normal."""
    wf = wrench_frame(stance.positions, stance.wrench)  # type: ignore[arg-type]
    cosines = np.clip(stance.normals @ wf.rotation[:, 2], -1.0, 1.0)
    return np.arccos(cosines)


def stiffnesses(
    stance: Stance,
    stiffness: Any = None,
    floor: float = 0.05,
) -> NDArray[np.float64]:
    """Leg stiffnesses k_i for equation (13): given, from a rule, or the default rule."""
    if stiffness is None:
        return friction_margin_stiffness(axis_angles(stance), stance.mus, floor)
    try:
        raw = stiffness(axis_angles(stance), stance.mus) if callable(stiffness) else stiffness
    except (TypeError, ValueError) as exn:
        raise OptionError(f"stiffness must give {stance.n} positive finite numbers, "
                          f"got {stiffness!r}") from exn
    k = float_array(raw, "stiffness", f"({stance.n},)", error=OptionError)
    if k.shape != (stance.n,) or not np.all(np.isfinite(k)) or np.any(k <= 0):
        raise OptionError(f"stiffness must give {stance.n} positive finite values")
    if k.max() / MAX_STIFFNESS_RATIO > k.min():  # (divided: no overflow near 1e308)
        raise OptionError(f"stiffness values must lie within a ratio of "
                          f"{MAX_STIFFNESS_RATIO:g} of each other (equation (13) is singular "
                          f"to working precision beyond it); got {k.min():.3g} to {k.max():.3g}")
    # equation (13)'s forces depend on the stiffnesses' ratios only: scaled to at most 1,
    # so that its products stay finite for stiffnesses near the float range's ends
    return k / k.max()


@register
class VariableCompliance(Formulation):
    """Leg forces from leg compliances chosen by foothold quality (method f)."""

    name = "variable-compliance"
    paper = "Kumar & Waldron (1990), method (f), eqs. (12)-(14)"
    problem_class = "closed-form"
    optimiser = False
    needs_plane = True
    options = {
        "stiffness": "leg stiffnesses (n,), or a rule f(angles, mu) -> (n,); "
        "default: the friction-margin rule",
        "floor": "smallest relative stiffness of the default rule (default 0.05)",
    }

    @staticmethod
    def _floor(options: dict[str, Any]) -> float:
        floor = option_float(options.get("floor", 0.05), "floor")
        if not 0 < floor <= 1:
            raise OptionError(f"floor must lie in (0, 1], got {floor}")
        return floor

    def check_values(self, friction: FrictionModel, options: dict[str, Any]) -> None:
        self._floor(options)

    def solve(
        self, stance: Stance, friction: FrictionModel, solver: str | None, **options: Any
    ) -> Result:
        start = time.perf_counter()
        floor = self._floor(options)
        k = stiffnesses(stance, options.get("stiffness"), floor)
        forces, _ = equilibrating_forces(stance, stiffness=k)
        return Result("optimal", forces, solve_time_s=time.perf_counter() - start,
                      extras={"stiffness": (k / k.max()).tolist()})

    def solve_batch(self, batch: StanceBatch, friction: FrictionModel, solver: str | None,
                    **options: Any) -> BatchResult | None:
        if options.get("stiffness") is not None:
            return None  # a given stiffness or rule: stance by stance
        start = time.perf_counter()
        floor = self._floor(options)
        frames = batch_wrench_frames(batch)
        # cos θ_i = n_i · z with z = f / |f| the wrench axis, for every contact at once
        cosines = np.einsum("kb,knb->nb", frames["axes"][2], batch.normals_c)
        k = _margin_stiffness_c(np.clip(cosines, -1.0, 1.0, out=cosines), batch.mus_c, floor)
        forces, good, messages = _equilibrating_c(batch, frames, k)
        elapsed = time.perf_counter() - start
        extras = ExtrasColumns({"stiffness": (k / k.max(axis=0)).T}, good)
        return _batch_result(batch, forces, good, messages, elapsed, extras)
