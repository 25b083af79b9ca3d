"""Stability certificates on a stance: signed friction margins, balanced force sets, Farkas rays.

The *friction margin* of a contact force is its signed Euclidean distance to
the boundary of its friction set, in newtons: positive inside.  For a
polyhedral cone with unit side rows c_j (equation (10) and its k-facet
generalisations) it is min_j -c_j·F; for the exact cone it is
(mu F_n - ||F_t||) / sqrt(1 + mu^2), the distance to the cone's surface.  The
margin of a stance is the largest, over the force sets that balance its load
(and meet its hard limits), of the smallest margin over its contacts: the
radius of the largest ball of force perturbations every contact can take and
stay inside its friction set.  It is positive exactly when the stance is
stable (can hold its load with every force strictly inside), negative when it
is not.

A stability verdict needs a proof either way:

- *stable*: a force set, moved onto the equilibrium manifold exactly
  (:func:`balance`: the minimum-norm correction G+ r of its residual r), whose
  smallest margin is positive and which meets the hard limits;
- *unstable*: a Farkas ray, a twist y = (v, ω) about the centroid whose
  contact velocities u_i = v + ω × r_i lie in the dual cones of the friction
  sets (so y·G q >= 0 for every admissible force set) while y·w < 0: the load
  does work along a motion no admissible contact force resists
  (:func:`check_farkas`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

import forcedist.kernel as kernel
from forcedist.model.friction import Cone, FrictionModel, Polyhedral
from forcedist.model.metrics import relative_residuals
from forcedist.records import quick_init

if TYPE_CHECKING:
    from forcedist.model.stance import Stance
    from forcedist.model.stance_batch import StanceBatch


def foot_components(stance: Stance, forces: NDArray[np.float64]) -> NDArray[np.float64]:
    """Foot-frame components ζ (n, 3) of world forces (n, 3)."""
    return np.matmul(stance.axes, np.asarray(forces, dtype=float)[:, :, None])[:, :, 0]


def friction_margins(stance: Stance, friction: FrictionModel,
                     forces: NDArray[np.float64]) -> NDArray[np.float64]:
    """Signed distance (N) of each force to the boundary of its friction set, shape (n,).

    See the module docstring; positive inside, negative outside.
    """
    return component_margins(friction, foot_components(stance, forces), stance.mus)


def component_margins(friction: FrictionModel, zeta: NDArray[np.float64],
                      mus: NDArray[np.float64]) -> NDArray[np.float64]:
    """:func:`friction_margins` from the forces' foot-frame components ζ (n, 3)."""
    if isinstance(friction, Polyhedral):
        mu = friction.coefficient(mus)
        tangential = (zeta[:, :2] @ friction.directions.T).max(axis=1)
        return np.asarray((mu * zeta[:, 2] - tangential) / np.sqrt(1.0 + mu * mu))
    if isinstance(friction, Cone):
        t = np.sqrt(zeta[:, 0] ** 2 + zeta[:, 1] ** 2)
        return np.asarray((mus * zeta[:, 2] - t) / np.sqrt(1.0 + mus * mus))
    raise TypeError(f"no margin for friction model {friction.name!r}")


def balance(stance: Stance, forces: NDArray[np.float64]) -> NDArray[np.float64]:
    """The force set moved onto G q = w by the minimum-norm correction of its residual.

    q' = q + G+ (w - G q), with G and w about the centroid (equation (3)) and G+
    the stance's :attr:`~forcedist.model.stance.Stance.grasp_pinv`; in floating
    point the residual of q' is at the rounding level, so margins computed from
    q' hold for an exactly balanced force set to that level.
    """
    q = np.asarray(forces, dtype=float).reshape(-1)
    residual = stance.centroid_wrench - stance.verification_matrix[:6] @ q
    return (q + stance.grasp_pinv @ residual).reshape(stance.n, 3)


def hard_violation(stance: Stance, forces: NDArray[np.float64]) -> float:
    """Largest violation (N) of the normal-force limits and the linear constraints (0 if none)."""
    F = np.asarray(forces, dtype=float)
    worst = 0.0
    if stance.has_limits:
        normal = np.einsum("ij,ij->i", F, stance.normals)
        worst = max(worst, float(np.max(normal - stance.max_normal_forces)))
    lc = stance.linear_constraints
    if lc is not None:
        worst = max(worst, lc.violation(F))
    return worst


@quick_init
@dataclass(frozen=True)
class PrimalProof:
    """What a balanced force set proves: its smallest friction margin and limit violation (N)."""

    margin_N: float
    hard_violation_N: float
    residual: float

    def proves_stable(self, threshold_N: float) -> bool:
        """True when the smallest margin exceeds ``threshold_N`` and the limits hold to it."""
        return self.margin_N > threshold_N and self.hard_violation_N <= threshold_N


#: Up to this many contacts :func:`primal_proof` takes the margins on Python floats (where
#: the compiled kernel is not built).
SCALAR_CONTACTS = 16
#: Up to this many contacts :func:`primal_proof` runs in the compiled kernel
#: (:mod:`forcedist.kernel`; stances without normal-force limits or linear constraints).
KERNEL_CONTACTS = 32


def smallest_margin(friction: FrictionModel, zeta: list[float], mus: list[float]) -> float:
    """min over contacts of :func:`component_margins`, from flat foot-frame components
    (ζ_1x, ζ_1y, ζ_1z, ζ_2x, ...) and coefficients as Python floats (a few contacts)."""
    worst = math.inf
    if isinstance(friction, Cone):
        for k, mu in zip(range(0, len(zeta), 3), mus, strict=True):
            m = (mu * zeta[k + 2] - math.hypot(zeta[k], zeta[k + 1])) / math.sqrt(1.0 + mu * mu)
            worst = m if m < worst else worst
        return worst
    if isinstance(friction, Polyhedral):
        directions = friction.directions.tolist()
        for k, mu in zip(range(0, len(zeta), 3), mus, strict=True):
            mu = friction.scale * mu
            zx, zy = zeta[k], zeta[k + 1]
            tangential = max(ux * zx + uy * zy for ux, uy in directions)
            m = (mu * zeta[k + 2] - tangential) / math.sqrt(1.0 + mu * mu)
            worst = m if m < worst else worst
        return worst
    raise TypeError(f"no margin for friction model {friction.name!r}")


def primal_proof(stance: Stance, friction: FrictionModel,
                 forces: NDArray[np.float64]) -> PrimalProof:
    """Balance ``forces`` exactly (:func:`balance`) and measure what they prove.

    One product with the stance's verification matrix gives the balanced set's
    residual wrench and its foot-frame components.
    """
    compiled, form = kernel.compiled, friction.kernel_form
    if (compiled is not None and form is not None and stance.n <= KERNEL_CONTACTS
            and not stance.has_limits and stance.linear_constraints is None):
        try:  # the same proof in compiled code (forcedist.kernel)
            margin, force_abs, moment_abs = compiled.margin(
                stance.verification_matrix, np.asarray(forces, dtype=float).reshape(-1),
                stance.centroid_wrench, stance.grasp_pinv, stance.mus, *form)
        except (TypeError, ValueError, BufferError):  # an array the kernel cannot read
            pass
        else:
            scale = stance.load_scale
            residual = max(force_abs / scale, moment_abs / (scale * max(stance.size, 1e-12)))
            return PrimalProof(margin, 0.0, residual)
    balanced = balance(stance, forces)
    v = stance.verification_matrix @ balanced.reshape(-1)
    v[:6] -= stance.centroid_wrench
    if stance.n <= SCALAR_CONTACTS:
        margin = smallest_margin(friction, v[6:].tolist(), stance.mu_list)
    else:
        zeta = v[6:].reshape(stance.n, 3)
        margin = float(component_margins(friction, zeta, stance.mus).min())
    force_res, moment_res = relative_residuals(stance, v[:6])
    return PrimalProof(margin, hard_violation(stance, balanced), max(force_res, moment_res))


def balanced_margins_batch(batch: StanceBatch, friction: FrictionModel,
                           forces: NDArray[np.float64]
                           ) -> tuple[NDArray[np.float64], NDArray[np.bool_],
                                      NDArray[np.float64]]:
    """:func:`primal_proof`'s smallest margin (N) for every stance of a batch (N, n, 3),
    whether it is decided here, and the hard violation (N) of the balanced forces.

    Each force set is balanced as :func:`balance` balances one (q + G+ (w - G q),
    moments about the centroid), with M = sum R_i R_i' inverted in closed form;
    where M is ill-conditioned (collinear contacts), the stance is not decided here
    (``False`` in the second array: prove it one stance at a time).  The hard
    violation is :func:`hard_violation`'s: the balanced normal forces beyond their
    limits (0 without limits; a batch has no linear constraints).
    """
    from forcedist.model.stance import PSD3_CONDITION

    count, n = len(batch), batch.n
    q = forces.reshape(count, 3 * n)
    R = batch.moment_rows
    w = batch.centroid_wrench
    r_force = w[:, :3] - forces.sum(axis=1)
    r_moment = w[:, 3:] - np.einsum("bij,bj->bi", R, q)
    M = np.einsum("bij,bkj->bik", R, R)
    a, b, c, d, e, f = (M[:, 0, 0], M[:, 0, 1], M[:, 0, 2], M[:, 1, 1], M[:, 1, 2],
                        M[:, 2, 2])
    A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
    det = a * A + b * B + c * C
    trace = a + d + f
    ok = (trace > 0) & (det > PSD3_CONDITION * trace * trace * trace)
    D, E, Fm = a * f - c * c, b * c - a * e, a * d - b * b
    inverse = np.stack([A, B, C, B, D, E, C, E, Fm], axis=1).reshape(count, 3, 3)
    inverse /= np.where(ok, det, 1.0)[:, None, None]
    moment = np.einsum("bij,bj->bi", inverse, r_moment)
    balanced = (forces + r_force[:, None, :] / n
                + np.einsum("bji,bj->bi", R, moment).reshape(count, n, 3))
    zeta = np.einsum("bnij,bnj->bni", batch.axes, balanced)
    margins = component_margins(friction, zeta.reshape(-1, 3), batch.mus.reshape(-1))
    hard = np.zeros(count)
    if batch.max_normal_forces is not None:
        normal = np.einsum("bij,bij->bi", balanced, batch.normals)
        hard = np.maximum((normal - batch.max_normal_forces).max(axis=1), 0.0)
    return margins.reshape(count, n).min(axis=1), np.asarray(ok, dtype=bool), hard


def dual_cone_violation(stance: Stance, friction: FrictionModel,
                        velocities: NDArray[np.float64]) -> NDArray[np.float64]:
    """How far each contact velocity u_i (n, 3) lies outside the dual cone of its friction set.

    The dual of the exact cone ||F_t|| <= mu F_n is ||u_t|| <= u_n / mu; the dual
    of a polyhedral cone is the cone of its inward facet normals, i.e. u·e >= 0 for
    every edge e.  Returned as a distance-like measure (same units as u), 0 inside.
    """
    w = foot_components(stance, velocities)
    mus = stance.mus
    if isinstance(friction, Cone):
        t = np.sqrt(w[:, 0] ** 2 + w[:, 1] ** 2)
        return np.maximum(mus * t - w[:, 2], 0.0) / np.sqrt(1.0 + mus * mus)
    if isinstance(friction, Polyhedral):
        mu = friction.coefficient(mus)
        k = friction.facets
        # edges sit between consecutive facets, at tangential radius mu' / cos(pi / k)
        theta = 2 * np.pi * (np.arange(k) + 0.5) / k
        radius = mu / np.cos(np.pi / k)
        ex, ey = np.cos(theta), np.sin(theta)
        dots = (w[:, 0:1] * ex + w[:, 1:2] * ey) * radius[:, None] + w[:, 2:3]
        norms = np.sqrt(1.0 + radius * radius)[:, None]
        return np.asarray(np.maximum(-(dots / norms).min(axis=1), 0.0))
    raise TypeError(f"no dual cone for friction model {friction.name!r}")


def check_farkas(stance: Stance, friction: FrictionModel, twist: NDArray[np.float64],
                 tol: float = 1e-9) -> dict[str, Any]:
    """Check a Farkas ray: a twist y = (v, ω) about the centroid that proves instability.

    Without limits: y·w < 0 and every contact velocity v + ω × r_i in the dual
    cone of its friction set.  Returned: ``work`` (y·w, normalised by |y| and
    the load), the largest dual-cone violation (relative to |u|), and
    ``checked`` when the violation is within ``tol`` and the work negative.
    The stance's hard limits (normal-force limits, linear constraints) can make
    a stance unstable without such a ray; then ``checked`` is false and the
    margin's dual bound is the proof.
    """
    y = np.asarray(twist, dtype=float)
    v, omega = y[:3], y[3:]
    velocities = v + np.cross(omega, stance.arms)
    w = stance.centroid_wrench
    scale = max(float(np.linalg.norm(velocities, axis=1).max()), 1e-300)
    work = float(v @ w[:3] + omega @ w[3:]) / (scale * stance.load_scale)
    violation = float(dual_cone_violation(stance, friction, velocities).max()) / scale
    return {"work": work, "dual_cone_violation": violation,
            "checked": bool(work < 0 and violation <= tol)}
