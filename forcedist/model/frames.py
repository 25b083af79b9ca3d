"""Foot frames: the paper's rotation R_Ci^E (section 5, corrected in READING.md).

For a contact with unit normal n the foot frame C has z = n,
x = normalize(ŷ × n) and y = n × x, with ŷ = (0, 1, 0).  Where n is parallel
to ŷ the frame falls back to x = normalize(n × x̂).  The frame fixes the
orientation of the friction pyramid: its side constraints bound F·x and F·y.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

_PARALLEL_TOL = 1e-9
#: Up to this many normals :func:`foot_axes` works on Python floats.
SCALAR_NORMALS = 14


def unit(v: ArrayLike) -> NDArray[np.float64]:
    """Return ``v`` scaled to unit length (no check for zero length)."""
    a = np.asarray(v, dtype=float)
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def foot_frames(normals: ArrayLike) -> NDArray[np.float64]:
    """Rotations from the foot frames C_i to the world frame: the paper's R_Ci^E, vectorised.

    Parameters
    ----------
    normals
        Outward terrain normals (n, 3), any non-zero lengths.

    Returns
    -------
    ndarray, shape (n, 3, 3)
        ``R[i]``'s columns are foot frame i's x, y, z axes in world coordinates, so
        ``R[i] @ zeta`` maps foot-frame components to world components and
        ``R[i].T @ F`` gives the foot-frame components ζ of a world force.
    """
    n = unit(np.asarray(normals, dtype=float).reshape(-1, 3))
    x = np.column_stack([n[:, 2], np.zeros(len(n)), -n[:, 0]])  # ŷ × n
    norm = np.linalg.norm(x, axis=1)
    parallel = norm < _PARALLEL_TOL
    if np.any(parallel):  # n parallel to ŷ: x = normalize(n × x̂)
        x[parallel] = np.cross(n[parallel], [1.0, 0.0, 0.0])
        norm = np.linalg.norm(x, axis=1)
    x = x / norm[:, None]
    return np.stack([x, np.cross(n, x), n], axis=2)


def foot_axes(unit_normals: NDArray[np.float64]) -> NDArray[np.float64]:
    """The foot frames' axes as rows: ``axes[i]`` is R_Ci^E.T (x, y, z axes of frame i).

    The same frames as :func:`foot_frames` (transposed), from unit normals, with
    the cross products written out: on Python floats for up to
    :data:`SCALAR_NORMALS` normals (numpy's per-call cost dominates there), else
    in a handful of array operations; both give the same numbers.

    Parameters
    ----------
    unit_normals
        Unit normals, shape (n, 3).

    Returns
    -------
    ndarray, shape (n, 3, 3)
        A new array; ``axes[i]``'s rows are frame i's x, y and z axes.
    """
    n = unit_normals
    if len(n) <= SCALAR_NORMALS:
        few = _few_foot_axes(n)
        return few if few is not None else np.transpose(foot_frames(n), (0, 2, 1))
    nx, ny, nz = n[:, 0], n[:, 1], n[:, 2]
    s = np.sqrt(nx * nx + nz * nz)
    if np.minimum.reduce(s) >= _PARALLEL_TOL:  # no normal along ŷ (NaN fails too)
        # x = (nz, 0, -nx) / s; y = n × x = (-nx ny, s², -ny nz) / s
        out = np.empty((len(n), 3, 3))
        inv = 1.0 / s
        out[:, 0, 0] = nz * inv
        out[:, 0, 1] = 0.0
        out[:, 0, 2] = -nx * inv
        out[:, 1, 0] = -nx * ny * inv
        out[:, 1, 1] = s
        out[:, 1, 2] = -ny * nz * inv
        out[:, 2, :] = n
        return out
    return np.transpose(foot_frames(n), (0, 2, 1))


def _few_foot_axes(unit_normals: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """:func:`foot_axes` on Python floats, or ``None`` when a normal lies along ŷ (or is NaN)."""
    # x = (nz, 0, -nx) / s; y = n × x = (-nx ny, s², -ny nz) / s, s = |ŷ × n|: the same
    # operations, in the same order, as the array code
    values: list[float] = []
    extend = values.extend
    sqrt = math.sqrt
    for nx, ny, nz in unit_normals.tolist():
        s = sqrt(nx * nx + nz * nz)
        if not s >= _PARALLEL_TOL:
            return None
        inv = 1.0 / s
        extend((nz * inv, 0.0, -nx * inv, -nx * ny * inv, s, -ny * nz * inv, nx, ny, nz))
    return np.array(values).reshape(len(unit_normals), 3, 3)


def foot_frame(normal: ArrayLike) -> NDArray[np.float64]:
    """The foot frame R_Ci^E (3, 3) of one contact: :func:`foot_frames` of one normal."""
    return foot_frames(np.asarray(normal, dtype=float)[None, :])[0]


def to_foot_components(forces: ArrayLike, frames: NDArray[np.float64]) -> NDArray[np.float64]:
    """Foot-frame components ζ_i = R_Ci^E.T F_i of world forces (n, 3)."""
    return np.einsum("nji,nj->ni", frames, np.asarray(forces, dtype=float))
