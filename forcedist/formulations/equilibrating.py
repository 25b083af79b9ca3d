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
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from forcedist.errors import GeometryError
from forcedist.formulations.base import BatchResult, Formulation, Result, register
from forcedist.model.batch import ExtrasColumns
from forcedist.model.friction import FrictionModel
from forcedist.model.grasp import ZERO_FORCE_TOL, WrenchFrame, wrench_frame
from forcedist.model.stance import Stance
from forcedist.model.stance_batch import StanceBatch, from_components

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


def batch_wrench_frames(batch: StanceBatch) -> dict[str, Any]:
    """The W frame of every stance of a batch, component by component (contacts first).

    The same frame as :func:`forcedist.model.grasp.wrench_frame`: ``axes`` (3, 3, N)
    (``axes[k]`` is the k-th W axis, x, y, z = f/|f|, in world components), ``f``
    (N,) = |f|, ``pitch`` c, ``x_w``, ``y_w`` (N,), ``positions`` (3, n, N) in W
    coordinates, ``ok`` (N,) where the force part is not (near) zero.
    """
    w = batch.centroid_wrench_c
    f, m = w[:3], w[3:]
    fnorm = batch.load
    mnorm = np.sqrt(m[0] ** 2 + m[1] ** 2 + m[2] ** 2)
    ok = fnorm > np.maximum(1e-12, ZERO_FORCE_TOL * mnorm / batch.size)
    f_safe = np.where(ok, fnorm, 1.0)
    z = f / f_safe
    x = -z[0] * z
    x[0] += 1.0
    near = np.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2) < 1e-6
    if near.any():
        alt = -z[1, near] * z[:, near]
        alt[1] += 1.0
        x[:, near] = alt
    x /= np.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
    y = np.stack([z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2],
                  z[0] * x[1] - z[1] * x[0]])
    a = batch.arms_c
    positions = np.stack([(k[:, None, :] * a).sum(axis=0) for k in (x, y, z)])
    return {"axes": np.stack([x, y, z]), "f": fnorm, "pitch": (z * m).sum(axis=0),
            "x_w": -(y * m).sum(axis=0) / f_safe, "y_w": (x * m).sum(axis=0) / f_safe,
            "positions": positions, "ok": ok}


def batch_equilibrating(batch: StanceBatch, stiffness: NDArray[np.float64] | None = None
                        ) -> tuple[NDArray[np.float64], NDArray[np.bool_], list[str | None],
                                   dict[str, Any]]:
    """Method (a) (or (f) with stiffnesses (n, N)) for a batch: forces (3, n, N), ok (N,),
    messages, and the W frames (:func:`batch_wrench_frames`).

    Equations (6)-(9) (or (12)-(14)) as in :func:`equilibrating_forces`, written over the
    batch; the 3 x 3 system of equation (13) is solved by its adjugate.  A stance whose
    wrench has no force part, or whose contacts are collinear seen along the wrench
    axis, gets NaN forces and its reason.
    """
    frames = batch_wrench_frames(batch)
    px, py, pz = frames["positions"]
    fnorm, pitch, x_w, y_w, ok = (frames[k] for k in ("f", "pitch", "x_w", "y_w", "ok"))
    n_i = (px * px + py * py).sum(axis=0)
    n_i = np.where(n_i > 0, n_i, 1.0)
    planar_x = -pitch * py / n_i
    planar_y = pitch * px / n_i
    k = np.ones_like(px) if stiffness is None else stiffness
    # (M k M') with M = [1; y; -x]: a symmetric 3 x 3 per stance
    s00, s01, s02 = k.sum(axis=0), (k * py).sum(axis=0), -(k * px).sum(axis=0)
    s11, s12, s22 = (k * py * py).sum(axis=0), -(k * px * py).sum(axis=0), (
        k * px * px).sum(axis=0)
    c00, c11, c22 = s11 * s22 - s12 * s12, s00 * s22 - s02 * s02, s00 * s11 - s01 * s01
    c01, c02, c12 = s02 * s12 - s01 * s22, s01 * s12 - s02 * s11, s01 * s02 - s00 * s12
    det = s00 * c00 + s01 * c01 + s02 * c02
    # collinear contacts (seen along the axis): the unweighted Gram matrix is singular
    g00, g01, g02 = float(batch.n), py.sum(axis=0), -px.sum(axis=0)
    g11, g12, g22 = (py * py).sum(axis=0), -(px * py).sum(axis=0), (px * px).sum(axis=0)
    gram_det = (g00 * (g11 * g22 - g12 * g12) - g01 * (g01 * g22 - g12 * g02)
                + g02 * (g01 * g12 - g11 * g02))
    trace = g00 + g11 + g22
    collinear = gram_det <= (COLLINEAR_TOL**2) * trace**3
    good = np.asarray(ok, dtype=bool) & ~collinear & (det > 0)
    inv = 1.0 / np.where(good, det, 1.0)
    r0 = fnorm
    r1 = fnorm * y_w + (pz * planar_y).sum(axis=0)
    r2 = -fnorm * x_w - (pz * planar_x).sum(axis=0)
    d0 = (c00 * r0 + c01 * r1 + c02 * r2) * inv
    d1 = (c01 * r0 + c11 * r1 + c12 * r2) * inv
    d2 = (c02 * r0 + c12 * r1 + c22 * r2) * inv
    normal = k * (d0 + py * d1 - px * d2)
    axes = frames["axes"]
    forces = (axes[0][:, None, :] * planar_x + axes[1][:, None, :] * planar_y
              + axes[2][:, None, :] * normal)
    forces[:, :, ~good] = np.nan
    messages: list[str | None] = [None] * len(batch)
    for i in np.flatnonzero(~good):
        messages[i] = ("the wrench has (near) zero force part, so it has no wrench axis "
                       "(W frame); use a method that does not need it, such as "
                       "pseudo-inverse" if not ok[i] else
                       f"the {batch.n} contacts are collinear (seen along the wrench axis); "
                       "this method needs three non-collinear contacts")
    return forces, good, messages, frames


def _batch_result(batch: StanceBatch, forces_c: NDArray[np.float64], good: NDArray[np.bool_],
                  messages: list[str | None], elapsed: float,
                  extras: Sequence[dict[str, Any] | None]) -> BatchResult:
    out = BatchResult.empty(len(batch), batch.n)
    out.status[good] = "optimal"
    out.forces, out.forces_c = from_components(forces_c), forces_c
    out.solve_time_s[:] = elapsed / max(len(batch), 1)
    out.messages = messages
    out.extras = list(extras) if not isinstance(extras, ExtrasColumns) else extras  # type: ignore[assignment]
    return out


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
        extras = ExtrasColumns({"pitch_moment": frames["pitch"],
                                "wrench_axis_point": np.stack([frames["x_w"], frames["y_w"]],
                                                              axis=1)}, good)
        return _batch_result(batch, forces, good, messages, elapsed, extras)
