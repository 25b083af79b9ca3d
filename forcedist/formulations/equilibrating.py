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
from forcedist.model.stance_batch import StanceBatch, _contact_dot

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


def _wrench_axes(batch: StanceBatch) -> dict[str, Any]:
    """:func:`batch_wrench_frames` without the contacts' W coordinates (``positions``): the W
    frame of equations (6)-(9) (origin at the centroid, Z_W along the wrench force)."""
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
    return {"axes": np.stack([x, y, z]), "f": fnorm, "pitch": (z * m).sum(axis=0),
            "x_w": -(y * m).sum(axis=0) / f_safe, "y_w": (x * m).sum(axis=0) / f_safe,
            "ok": ok}


def batch_wrench_frames(batch: StanceBatch) -> dict[str, Any]:
    """The W frame of every stance of a batch, component by component (contacts first).

    The same frame as :func:`forcedist.model.grasp.wrench_frame`: ``axes`` (3, 3, N)
    (``axes[k]`` is the k-th W axis, x, y, z = f/|f|, in world components), ``f``
    (N,) = |f|, ``pitch`` c, ``x_w``, ``y_w`` (N,), ``positions`` (3, n, N) in W
    coordinates, ``ok`` (N,) where the force part is not (near) zero.
    """
    frames = _wrench_axes(batch)
    a = batch.arms_c
    positions = np.empty_like(a)
    for k in range(3):  # the arms' components along each W axis
        np.einsum("kb,knb->nb", frames["axes"][k], a, out=positions[k])
    frames["positions"] = positions
    return frames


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
    forces, good, messages = _equilibrating_c(batch, frames, stiffness)
    return forces, good, messages, frames


def _equilibrating_c(batch: StanceBatch, frames: dict[str, Any],
                     stiffness: NDArray[np.float64] | None
                     ) -> tuple[NDArray[np.float64], NDArray[np.bool_], list[str | None]]:
    """Equations (6)-(9), or (12)-(14) with stiffnesses k (n, N), over a batch, in the W
    frames ``frames`` (:func:`batch_wrench_frames`): forces (3, n, N), good (N,), messages.

    The in-plane forces of equation (7) are (-g y_i, g x_i) with g = c / sum(x^2 + y^2);
    the forces along Z_W are k_i (Δz + y_i ∂Θx - x_i ∂Θy) (equation (14); equation (9)
    with k = 1), the 3 x 3 system of equation (13) solved by its adjugate.  Equal
    stiffnesses make every world force an affine function of the contact's (x_i, y_i),
    written so (two products and two sums per component over the contacts).
    """
    px, py, pz = frames["positions"]
    fnorm, pitch, x_w, y_w, ok = (frames[k] for k in ("f", "pitch", "x_w", "y_w", "ok"))
    # the unweighted sums: the Gram matrix of M = [1; y; -x] (collinearity) and eq. (7)
    sum_x, sum_y = px.sum(axis=0), py.sum(axis=0)
    sum_xx, sum_xy, sum_yy = _contact_dot(px, px), _contact_dot(px, py), _contact_dot(py, py)
    n_i = sum_xx + sum_yy
    g = pitch / np.where(n_i > 0, n_i, 1.0)  # equation (7): F_x = -g y_i, F_y = g x_i
    g00, g01, g02, g11, g12, g22 = float(batch.n), sum_y, -sum_x, sum_yy, -sum_xy, sum_xx
    gram_det = (g00 * (g11 * g22 - g12 * g12) - g01 * (g01 * g22 - g12 * g02)
                + g02 * (g01 * g12 - g11 * g02))
    trace = g00 + g11 + g22
    collinear = gram_det <= (COLLINEAR_TOL**2) * trace**3
    # (M k M'): a symmetric 3 x 3 per stance
    if stiffness is None:
        k = None
        s00, s01, s02, s11, s12, s22 = g00, g01, g02, g11, g12, g22
    else:
        k = stiffness
        kx, ky = k * px, k * py
        s00, s01, s02 = k.sum(axis=0), ky.sum(axis=0), -kx.sum(axis=0)
        s11, s12, s22 = _contact_dot(ky, py), -_contact_dot(kx, py), _contact_dot(kx, px)
    c00, c11, c22 = s11 * s22 - s12 * s12, s00 * s22 - s02 * s02, s00 * s11 - s01 * s01
    c01, c02, c12 = s02 * s12 - s01 * s22, s01 * s12 - s02 * s11, s01 * s02 - s00 * s12
    det = s00 * c00 + s01 * c01 + s02 * c02
    good = np.asarray(ok, dtype=bool) & ~collinear & (det > 0)
    inv = 1.0 / np.where(good, det, 1.0)
    # right-hand side of equation (13): (f, f y_w + sum z_i F_iy, -f x_w - sum z_i F_ix)
    r0 = fnorm
    r1 = fnorm * y_w + g * _contact_dot(pz, px)
    r2 = -fnorm * x_w + g * _contact_dot(pz, py)
    d0 = (c00 * r0 + c01 * r1 + c02 * r2) * inv
    d1 = (c01 * r0 + c11 * r1 + c12 * r2) * inv
    d2 = (c02 * r0 + c12 * r1 + c22 * r2) * inv
    X, Y, Z = frames["axes"]
    forces = np.empty((3, batch.n, len(batch)))
    if k is None:  # F = X (-g y) + Y (g x) + Z (d0 + d1 y - d2 x), affine in (x, y)
        for c in range(3):
            out = np.multiply(py, Z[c] * d1 - g * X[c], out=forces[c])
            out += px * (g * Y[c] - Z[c] * d2)
            out += Z[c] * d0
    else:
        normal = py * d1
        normal -= px * d2
        normal += d0
        normal *= k
        for c in range(3):
            out = np.multiply(normal, Z[c], out=forces[c])
            out -= py * (g * X[c])
            out += px * (g * Y[c])
    forces[:, :, ~good] = np.nan
    messages: list[str | None] = [None] * len(batch)
    for i in np.flatnonzero(~good):
        messages[i] = ("the wrench has (near) zero force part, so it has no wrench axis "
                       "(W frame); use a method that does not need it, such as "
                       "pseudo-inverse" if not ok[i] else
                       f"the {batch.n} contacts are collinear (seen along the wrench axis); "
                       "this method needs three non-collinear contacts")
    return forces, good, messages


def _batch_result(batch: StanceBatch, forces_c: NDArray[np.float64], good: NDArray[np.bool_],
                  messages: list[str | None], elapsed: float,
                  extras: Sequence[dict[str, Any] | None]) -> BatchResult:
    return BatchResult.closed_form(forces_c, None if good.all() else good, elapsed, messages,
                                   extras if isinstance(extras, ExtrasColumns) else list(extras))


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
        frames = batch_wrench_frames(batch)
        forces, good, messages = _equilibrating_c(batch, frames, None)
        elapsed = time.perf_counter() - start
        extras = ExtrasColumns({"pitch_moment": frames["pitch"],
                                "wrench_axis_point": np.stack([frames["x_w"], frames["y_w"]],
                                                              axis=1)}, good)
        return _batch_result(batch, forces, good, messages, elapsed, extras)
