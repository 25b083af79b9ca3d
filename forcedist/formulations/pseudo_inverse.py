"""The pseudo-inverse (minimum-norm) solution and its null-space variant.

Equation (4) of Kumar & Waldron (1990): q = G+ w, the minimum-norm solution
of G q = w, which by the paper's theorem has no interaction forces.  The
variant of section 3 (Klein & Chung) adds the null-space projection of a
reference force set: q_d = G+ w + (I - G+ G) q_a.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from forcedist.errors import OptionError
from forcedist.formulations.base import BatchResult, Formulation, Result, register
from forcedist.model.friction import FrictionModel
from forcedist.model.stance import Stance, float_array
from forcedist.model.stance_batch import StanceBatch


def batch_minimum_norm_forces(batch: StanceBatch) -> NDArray[np.float64]:
    """q = G+ w (equation (4)) for every stance of a batch, in closed form: (3, n, N) components.

    With moments about the centroid the two blocks of G G' decouple (the arms sum to
    zero): G G' = diag(n I, M) with M = sum_i (|r_i|^2 I - r_i r_i'), so the
    minimum-norm forces are F_i = f / n + v x r_i with M v = m (the moment about the
    centroid), solved here by M's adjugate.  Where M is singular (collinear contacts)
    the stance goes through :func:`numpy.linalg.pinv` instead.
    """
    xx, yy, zz, xy, xz, yz = batch._arm_moments
    a, b, c = yy + zz, xx + zz, xx + yy  # M's diagonal; its off-diagonal is -xy, -xz, -yz
    # adjugate of M = [[a, -xy, -xz], [-xy, b, -yz], [-xz, -yz, c]]
    c00, c11, c22 = b * c - yz * yz, a * c - xz * xz, a * b - xy * xy
    c01, c02, c12 = xy * c + xz * yz, xy * yz + xz * b, a * yz + xy * xz
    det = a * c00 - xy * c01 - xz * c02
    trace = a + b + c
    regular = det > 1e-12 * (trace / 3.0) ** 3
    inv_det = 1.0 / np.where(regular, det, 1.0)
    w = batch.centroid_wrench_c
    mx, my, mz = w[3], w[4], w[5]
    vx = (c00 * mx + c01 * my + c02 * mz) * inv_det
    vy = (c01 * mx + c11 * my + c12 * mz) * inv_det
    vz = (c02 * mx + c12 * my + c22 * mz) * inv_det
    n = batch.n
    x, y, z = batch.arms_c
    forces = np.empty((3, n, len(batch)))
    for out, (p, vp), (q, vq), f in ((forces[0], (z, vy), (y, vz), w[0]),
                                     (forces[1], (x, vz), (z, vx), w[1]),
                                     (forces[2], (y, vx), (x, vy), w[2])):
        np.multiply(p, vp, out=out)  # (v x r)_k = v_i r_j - v_j r_i, then f_k / n
        out -= q * vq
        out += f / n
    for i in np.flatnonzero(~regular):
        forces[:, :, i] = minimum_norm_forces(batch.stance(int(i))).T
    return forces


#: A reference force larger than this many loads is refused (it would swamp the load).
MAX_REFERENCE_FACTOR = 1e6


def minimum_norm_forces(stance: Stance, reference: ArrayLike | None = None) -> NDArray[np.float64]:
    """q = G+ w (+ (I - G+ G) q_a): equation (4) and its null-space variant.

    G is taken about the contacts' centroid, which leaves the solution
    unchanged (the solution set and its norm do not depend on the origin)
    and keeps G well scaled; G+ is the stance's
    :attr:`~forcedist.model.stance.Stance.grasp_pinv`.

    Parameters
    ----------
    reference
        Reference force set q_a, shape (n, 3) or (3n,), world frame (N).

    Returns
    -------
    ndarray, shape (n, 3)
    """
    G = stance.verification_matrix[:6]  # [I ... I; R_1 ... R_n] about the centroid
    G_pinv = stance.grasp_pinv
    q = G_pinv @ stance.centroid_wrench
    if reference is not None:
        given = float_array(reference, "reference", f"({stance.n}, 3) (N)", error=OptionError)
        q_a = given.reshape(-1)
        bound = MAX_REFERENCE_FACTOR * stance.load_scale
        if (given.shape not in ((stance.n, 3), (3 * stance.n,)) or not np.all(np.isfinite(q_a))
                or np.abs(q_a).max(initial=0.0) > bound):
            raise OptionError(
                f"reference must be {stance.n} finite force vectors, shape ({stance.n}, 3), "
                f"each component at most {MAX_REFERENCE_FACTOR:g} times the load")
        q = q + q_a - G_pinv @ (G @ q_a)
    return q.reshape(stance.n, 3)


@register
class PseudoInverse(Formulation):
    """Minimum-norm solution q = G+ w (no interaction forces)."""

    name = "pseudo-inverse"
    paper = "Kumar & Waldron (1990), eq. (4)"
    problem_class = "closed-form"
    optimiser = False

    def solve(
        self, stance: Stance, friction: FrictionModel, solver: str | None, **options: Any
    ) -> Result:
        start = time.perf_counter()
        forces = minimum_norm_forces(stance)
        return Result("optimal", forces, solve_time_s=time.perf_counter() - start)

    def solve_batch(self, batch: StanceBatch, friction: FrictionModel, solver: str | None,
                    **options: Any) -> BatchResult:
        start = time.perf_counter()
        forces_c = batch_minimum_norm_forces(batch)
        return BatchResult.closed_form(forces_c, None, time.perf_counter() - start)


@register
class PseudoInverseReference(Formulation):
    """Null-space variant q = G+ w + (I - G+ G) q_a for a reference force set q_a."""

    name = "pseudo-inverse-reference"
    paper = "Kumar & Waldron (1990), section 3 (Klein & Chung 1987)"
    problem_class = "closed-form"
    optimiser = False
    options = {"reference": "reference force set q_a, (n, 3) world frame, N (required)"}

    def check_values(self, friction: FrictionModel, options: dict[str, Any]) -> None:
        if options.get("reference") is None:
            raise OptionError("method 'pseudo-inverse-reference' needs the option reference")

    def solve(
        self, stance: Stance, friction: FrictionModel, solver: str | None, **options: Any
    ) -> Result:
        self.check_values(friction, options)
        start = time.perf_counter()
        forces = minimum_norm_forces(stance, options["reference"])
        return Result("optimal", forces, solve_time_s=time.perf_counter() - start)
