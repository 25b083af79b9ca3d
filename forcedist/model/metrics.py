"""Metrics of a contact force set, as ``docs/stance-format.md`` defines them.

Residuals are relative and independent of the world origin: the force
residual over the load scale, the moment residual about the contacts' centroid
over the load scale times the stance's size; the load scale is |f|, or the
moment about the centroid over the size where that is more
(:attr:`~forcedist.model.stance.Stance.load_scale`).  The friction ratio epsilon is the paper's:
tangential over normal force against the terrain normal, over contacts that
carry load.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from forcedist.model.stance import Stance

#: A contact carries load when its normal force exceeds this fraction of |f|.
LOADED_FRACTION = 1e-6

METRIC_NAMES = (
    "max_force",
    "sum_force",
    "max_friction_ratio",
    "min_normal_force",
    "force_residual",
    "moment_residual",
)


def load_scale(stance: Stance) -> float:
    """|f|, or the moment about the centroid over the stance size where that is more (N)."""
    return stance.load_scale


def residual_wrench(stance: Stance, forces: NDArray[np.float64]) -> NDArray[np.float64]:
    """G q - w about the centroid (6,): the force and moment the forces leave unbalanced."""
    F = np.asarray(forces, dtype=float)
    out = np.empty(6)
    out[:3] = F.sum(axis=0)
    out[3:] = stance.moment_rows @ F.reshape(-1)
    out -= stance.centroid_wrench
    return out


def residuals(stance: Stance, forces: ArrayLike) -> tuple[float, float]:
    """Relative force and moment residuals of ``forces`` (n, 3) against the stance's wrench.

    The force residual over |f|, the moment residual about the centroid over |f|
    times the stance size (neither depends on the world origin).
    """
    return relative_residuals(stance, residual_wrench(stance, np.asarray(forces, dtype=float)))


def relative_residuals(stance: Stance, wrench: NDArray[np.float64]) -> tuple[float, float]:
    """:func:`residuals` of a residual wrench G q - w (6,) about the centroid."""
    r = wrench.tolist()
    scale = stance.load_scale
    force_res = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) / scale
    moment_res = math.sqrt(r[3] * r[3] + r[4] * r[4] + r[5] * r[5]) / (
        scale * max(stance.size, 1e-12))
    return force_res, moment_res


def normal_forces(stance: Stance, forces: ArrayLike) -> NDArray[np.float64]:
    """Normal components F_i · n_i (N), shape (n,)."""
    return np.einsum("ij,ij->i", np.asarray(forces, dtype=float), stance.normals)


def friction_ratios(
    stance: Stance, forces: ArrayLike, axes: ArrayLike | None = None
) -> NDArray[np.float64]:
    """Tangential-to-normal ratio of each force (the paper's epsilon), NaN where unloaded.

    Parameters
    ----------
    axes
        Axis to measure against, (3,) or (n, 3); the terrain normals when ``None``.
        Passing the vertical or the wrench axis gives the alternatives discussed in
        ``docs/paper.md``.
    """
    F = np.asarray(forces, dtype=float)
    a = stance.normals if axes is None else np.broadcast_to(np.asarray(axes, float), F.shape)
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    fn = np.einsum("ij,ij->i", F, a)
    ft = np.linalg.norm(F - fn[:, None] * a, axis=1)
    loaded = fn > LOADED_FRACTION * load_scale(stance)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(loaded, ft / fn, np.nan)


def interaction_forces(stance: Stance, forces: ArrayLike) -> NDArray[np.float64]:
    """Pairwise interaction forces of equation (5), made forces by dividing by distance.

    Returns
    -------
    ndarray, shape (n, n)
        F_ij = (F_i - F_j)·(r_i - r_j) / |r_i - r_j| (N), antisymmetric in
        neither index (symmetric), zero diagonal.
    """
    F = np.asarray(forces, dtype=float)
    r = stance.positions
    dF = F[:, None, :] - F[None, :, :]
    dr = r[:, None, :] - r[None, :, :]
    dist = np.linalg.norm(dr, axis=2)
    np.fill_diagonal(dist, 1.0)
    out = np.einsum("ijk,ijk->ij", dF, dr) / dist
    np.fill_diagonal(out, 0.0)
    return out


def compute_metrics(stance: Stance, forces: ArrayLike,
                    zeta: NDArray[np.float64] | None = None) -> dict[str, float | None]:
    """The metrics block of the solve output for a force set (n, 3), world frame.

    ``zeta``, the forces' foot-frame components, when the caller has them.
    """
    F = np.asarray(forces, dtype=float)
    if zeta is None:
        zeta = np.matmul(stance.axes, F[:, :, None])[:, :, 0]
    mags = np.sqrt(np.einsum("ij,ij->i", F, F))
    fn = zeta[:, 2]
    ft = np.sqrt(zeta[:, 0] * zeta[:, 0] + zeta[:, 1] * zeta[:, 1])
    loaded = fn > LOADED_FRACTION * stance.load_scale
    force_res, moment_res = residuals(stance, F)
    return {
        "max_force": float(mags.max()),
        "sum_force": float(mags.sum()),
        "max_friction_ratio": float((ft[loaded] / fn[loaded]).max()) if loaded.any() else None,
        "min_normal_force": float(fn.min()),
        "force_residual": force_res,
        "moment_residual": moment_res,
    }
