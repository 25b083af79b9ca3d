"""Equilibrating forces by decomposition: method (a), equations (6)-(9) of Kumar & Waldron (1990).

In the W frame (origin at the contacts' centroid, z along the wrench force)
the equilibrium equations split in two.  The in-plane forces must balance
the pitch moment c alone (equation (6)); with no interaction forces they are
F_ix = -c y_i / (n I), F_iy = c x_i / (n I), n I = sum (x_i^2 + y_i^2)
(equation (7)).  The forces along Z_W must give f and the moments about X_W
and Y_W (equation (8)); with equal leg compliances they are planar,
F_iz = A + B (x_i - x_w) + C (y_i - y_w) (equation (9)).  Each is the
minimum-norm solution of its own subsystem.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from forcedist.errors import GeometryError
from forcedist.formulations.base import BatchResult, Formulation, Result, register
from forcedist.model.friction import FrictionModel
from forcedist.model.grasp import ZERO_FORCE_TOL, WrenchFrame, wrench_frame
from forcedist.model.stance import Stance
from forcedist.model.stance_batch import StanceBatch

#: Contacts whose W-plane projections have a singular-value ratio below this are collinear.
COLLINEAR_TOL = 1e-9


def planar_forces(wf: WrenchFrame) -> NDArray[np.float64]:
    """In-plane forces (F_ix, F_iy) of equation (7), W frame, shape (n, 2)."""
    x, y = wf.positions[:, 0], wf.positions[:, 1]
    n_i = float(np.sum(x**2 + y**2))
    return np.column_stack([-wf.c * y / n_i, wf.c * x / n_i])


def normal_distribution(
    wf: WrenchFrame, planar: NDArray[np.float64], stiffness: ArrayLike | None = None
) -> NDArray[np.float64]:
    """Forces along Z_W from equations (8)-(9), or (13)-(14) with leg stiffnesses k_i.

    Solves [sum k_i, sum k_i y_i, -sum k_i x_i; ...] (Δz, ∂Θx, ∂Θy) =
    (f, f y_w + sum z_i F_iy, -f x_w - sum z_i F_ix) (equation (13), corrected
    in READING.md) and returns F_iz = k_i (Δz + y_i ∂Θx - x_i ∂Θy)
    (equation (14)).  Equal stiffnesses give equation (9).

    Raises
    ------
    GeometryError
        When the contacts' projections on the X_W-Y_W plane are collinear.
    """
    x, y, z = wf.positions.T
    k = np.ones_like(x) if stiffness is None else np.asarray(stiffness, dtype=float)
    M = np.vstack([np.ones_like(x), y, -x])  # 3 x n: rows of the compatibility map
    s = np.linalg.svd(M, compute_uv=False)
    if len(s) < 3 or s[2] <= COLLINEAR_TOL * s[0]:
        raise GeometryError(
            f"the {len(x)} contacts are collinear (seen along the wrench axis); "
            "this method needs three non-collinear contacts"
        )
    rhs = np.array(
        [wf.f, wf.f * wf.y_w + z @ planar[:, 1], -wf.f * wf.x_w - z @ planar[:, 0]]
    )
    displacement = np.linalg.solve((M * k) @ M.T, rhs)
    return k * (M.T @ displacement)


def equilibrating_forces(
    stance: Stance, stiffness: ArrayLike | None = None
) -> tuple[NDArray[np.float64], WrenchFrame]:
    """Method (a) (or (f) with stiffnesses): world-frame forces (n, 3) and the W frame used."""
    wf = wrench_frame(stance.positions, stance.wrench)  # type: ignore[arg-type]
    planar = planar_forces(wf)
    normal = normal_distribution(wf, planar, stiffness)
    forces_w = np.column_stack([planar, normal])
    return wf.to_world(forces_w), wf


@register
class Equilibrating(Formulation):
    """Equilibrating forces in closed form, no interaction forces (method a)."""

    name = "equilibrating"
    paper = "Kumar & Waldron (1990), method (a), eqs. (6)-(9)"
    problem_class = "closed-form"
    optimiser = False
    needs_plane = True

    def solve(
        self, stance: Stance, friction: FrictionModel, solver: str | None, **options: Any
    ) -> Result:
        start = time.perf_counter()
        forces, wf = equilibrating_forces(stance)
        elapsed = time.perf_counter() - start
        return Result("optimal", forces, solve_time_s=elapsed,
                      extras={"pitch_moment": wf.c, "wrench_axis_point": [wf.x_w, wf.y_w]})

    def solve_batch(self, batch: StanceBatch, friction: FrictionModel, solver: str | None,
                    **options: Any) -> BatchResult:
        start = time.perf_counter()
        forces, good, messages, frames = batch_equilibrating(batch)
        elapsed = time.perf_counter() - start
        pitch, x_w, y_w = frames[2].tolist(), frames[3].tolist(), frames[4].tolist()
        extras = [{"pitch_moment": c, "wrench_axis_point": [x, y]} if g else {}
                  for c, x, y, g in zip(pitch, x_w, y_w, good.tolist(), strict=True)]
        return _batch_result(batch, forces, good, messages, elapsed, extras)


def batch_wrench_frames(batch: StanceBatch) -> tuple[Any, ...]:
    """The W frame of every stance of a batch: (rotation (N, 3, 3), |f| (N,), pitch c (N,),
    x_w (N,), y_w (N,), W-frame positions (N, n, 3), ok (N,) where the force part is not zero).

    The same frame as :func:`forcedist.model.grasp.wrench_frame`, vectorised.
    """
    w = batch.centroid_wrench
    force, moment = w[:, :3], w[:, 3:]
    fnorm = batch.load
    mnorm = np.sqrt(np.einsum("ij,ij->i", moment, moment))
    ok = fnorm > np.maximum(1e-12, ZERO_FORCE_TOL * mnorm / batch.size)
    z = force / np.where(ok, fnorm, 1.0)[:, None]
    x = -z[:, 0:1] * z
    x[:, 0] += 1.0
    near = np.sqrt(np.einsum("ij,ij->i", x, x)) < 1e-6
    if near.any():
        alt = -z[near, 1:2] * z[near]
        alt[:, 1] += 1.0
        x[near] = alt
    x /= np.sqrt(np.einsum("ij,ij->i", x, x))[:, None]
    rot = np.stack([x, np.cross(z, x), z], axis=2)
    m_w = np.einsum("bji,bj->bi", rot, moment)
    f_safe = np.where(ok, fnorm, 1.0)
    positions = np.einsum("bnj,bjk->bnk", batch.arms, rot)
    return rot, fnorm, m_w[:, 2], -m_w[:, 1] / f_safe, m_w[:, 0] / f_safe, positions, ok


def batch_equilibrating(batch: StanceBatch, stiffness: NDArray[np.float64] | None = None
                        ) -> tuple[NDArray[np.float64], NDArray[np.bool_], list[str | None],
                                   tuple[NDArray[np.float64], ...]]:
    """Method (a) (or (f) with stiffnesses (N, n)) for a batch: forces (N, n, 3), ok (N,),
    messages, and the W frames (:func:`batch_wrench_frames`).

    Equations (6)-(9) (or (12)-(14)) as in :func:`equilibrating_forces`; a stance whose
    wrench has no force part, or whose contacts are collinear seen along the wrench
    axis, gets NaN forces and its reason.
    """
    frames = batch_wrench_frames(batch)
    rot, fnorm, pitch, x_w, y_w, pos, ok = frames
    x, y, z = pos[..., 0], pos[..., 1], pos[..., 2]
    n_i = (x * x + y * y).sum(axis=1)
    n_i = np.where(n_i > 0, n_i, 1.0)
    planar_x = -pitch[:, None] * y / n_i[:, None]
    planar_y = pitch[:, None] * x / n_i[:, None]
    k = np.ones_like(x) if stiffness is None else stiffness
    M = np.stack([np.ones_like(x), y, -x], axis=1)  # (N, 3, n)
    gram = np.einsum("bin,bn,bjn->bij", M, k, M)
    plain = np.einsum("bin,bjn->bij", M, M)
    eig = np.linalg.eigvalsh(plain)
    collinear = eig[:, 0] <= (COLLINEAR_TOL**2) * np.maximum(eig[:, 2], 1e-300)
    rhs = np.stack([fnorm, fnorm * y_w + (z * planar_y).sum(axis=1),
                    -fnorm * x_w - (z * planar_x).sum(axis=1)], axis=1)
    good = np.asarray(ok, dtype=bool) & ~collinear
    safe = np.where(good[:, None, None], gram, np.eye(3))
    displacement = np.linalg.solve(safe, np.where(good[:, None], rhs, 0.0)[..., None])[..., 0]
    normal = k * np.einsum("bin,bi->bn", M, displacement)
    forces_w = np.stack([planar_x, planar_y, normal], axis=2)
    forces = np.einsum("bnj,bkj->bnk", forces_w, rot)
    forces[~good] = np.nan
    messages: list[str | None] = [None] * len(batch)
    for i in np.flatnonzero(~good):
        messages[i] = ("the wrench has (near) zero force part, so it has no wrench axis "
                       "(W frame); use a method that does not need it, such as "
                       "pseudo-inverse" if not ok[i] else
                       f"the {batch.n} contacts are collinear (seen along the wrench axis); "
                       "this method needs three non-collinear contacts")
    return forces, good, messages, frames


def _batch_result(batch: StanceBatch, forces: NDArray[np.float64], good: NDArray[np.bool_],
                  messages: list[str | None], elapsed: float,
                  extras: list[dict[str, Any]]) -> BatchResult:
    out = BatchResult.empty(len(batch), batch.n)
    out.status[good] = "optimal"
    out.forces = forces
    out.solve_time_s[:] = elapsed / max(len(batch), 1)
    out.messages = messages
    out.extras = extras
    return out
