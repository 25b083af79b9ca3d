"""Many stances of one shape as arrays: :class:`StanceBatch`, the input of batched solves.

A planner checking thousands of footholds has them as arrays already; building a
:class:`~forcedist.model.stance.Stance` per foothold would cost more than solving
it.  A :class:`StanceBatch` holds N stances of n contacts each, without
per-contact force limits or linear constraints, as arrays (positions (N, n, 3),
unit normals (N, n, 3), friction coefficients (N, n), wrenches (N, 6) about the
world origin), validated as the stance format validates one stance, and derives
what the formulations and the verification need (centroids, foot axes, the grasp
matrix's moment rows, wrenches about the centroids) for the whole batch in a few
array operations.  ``batch.stance(i)`` is the i-th as a :class:`Stance`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from forcedist.errors import StanceError, StanceFormatError
from forcedist.model.limits import LIMITS, MAX_CONTACTS, MIN_NORMAL_LENGTH
from forcedist.model.stance import COINCIDENT_TOL, Stance

if TYPE_CHECKING:
    from forcedist.model.friction import FrictionModel
    from forcedist.model.solution import Tolerances


def _finite(name: str, a: NDArray[np.float64], kind: str) -> None:
    bound, unit = LIMITS[kind]
    if not np.isfinite(a).all():
        bad = int(np.argwhere(~np.isfinite(a))[0][0])
        raise StanceError(f"stance {bad}: {name} has non-finite values")
    if a.size and np.abs(a).max() > bound:
        bad = int(np.argwhere(np.abs(a) > bound)[0][0])
        raise StanceError(f"stance {bad}: {name} beyond the limit {bound:g} {unit}".rstrip())


@dataclass(frozen=True, eq=False)
class StanceBatch:
    """N stances of n contacts each, as arrays (see the module docstring).

    Attributes
    ----------
    positions
        (N, n, 3) contact positions (m), world frame.
    normals
        (N, n, 3) unit normals (given any non-zero length, stored unit).
    mus
        (N, n) friction coefficients.
    wrenches
        (N, 6) load wrenches [f, m] about the world origin.
    names
        Contact names shared by the batch (``c0, c1 ...`` by default).
    """

    positions: NDArray[np.float64]
    normals: NDArray[np.float64]
    mus: NDArray[np.float64]
    wrenches: NDArray[np.float64]
    names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        try:
            pos = np.array(self.positions, dtype=float)
            nor = np.array(self.normals, dtype=float)
            wre = np.array(self.wrenches, dtype=float)
            mus = np.array(self.mus, dtype=float)
        except (TypeError, ValueError) as exn:
            raise StanceFormatError("a stance batch is made of numbers") from exn
        if pos.ndim != 3 or pos.shape[2] != 3 or nor.shape != pos.shape:
            raise StanceFormatError(f"positions and normals must both be (N, n, 3), got "
                                    f"{pos.shape} and {nor.shape}")
        count, n = pos.shape[0], pos.shape[1]
        if not 2 <= n <= MAX_CONTACTS:
            raise StanceError(f"a stance needs 2 to {MAX_CONTACTS} contacts, got {n}")
        if wre.shape != (count, 6):
            raise StanceFormatError(f"wrenches must be ({count}, 6), got {wre.shape}")
        if mus.shape != (count, n):
            raise StanceFormatError(f"mus must be ({count}, {n}) (StanceBatch.from_arrays "
                                    f"takes a scalar, (N,) or (n,)), got {mus.shape}")
        _finite("positions", pos, "length")
        _finite("normals", nor, "normal")
        _finite("wrenches", wre[:, :3], "force")
        _finite("wrench moments", wre[:, 3:], "moment")
        _finite("mu", mus, "mu")
        if (mus <= 0).any():
            raise StanceError(f"stance {int(np.argwhere(mus <= 0)[0][0])}: mu must be positive")
        length = np.sqrt(np.einsum("ijk,ijk->ij", nor, nor))
        if (length < MIN_NORMAL_LENGTH).any():
            bad = np.argwhere(length < MIN_NORMAL_LENGTH)[0]
            raise StanceError(f"stance {int(bad[0])}: contact {int(bad[1])}: normal is zero; "
                              "give the outward terrain normal")
        nor = nor / length[:, :, None]
        spread = np.maximum(1.0, np.ptp(pos, axis=1).max(axis=1))
        gaps = np.linalg.norm(pos[:, :, None, :] - pos[:, None, :, :], axis=3)
        gaps[:, np.arange(n), np.arange(n)] = np.inf
        close = gaps.min(axis=(1, 2)) < COINCIDENT_TOL * spread
        if close.any():
            raise StanceError(f"stance {int(np.argmax(close))}: two contacts coincide")
        names = tuple(self.names) or tuple(f"c{i}" for i in range(n))
        if len(names) != n or len(set(names)) != n:
            raise StanceFormatError(f"names must be {n} distinct contact names")
        for array in (pos, nor, mus, wre):
            array.setflags(write=False)
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "normals", nor)
        object.__setattr__(self, "mus", mus)
        object.__setattr__(self, "wrenches", wre)
        object.__setattr__(self, "names", names)

    # ----- construction ------------------------------------------------------------
    @classmethod
    def from_arrays(cls, positions: ArrayLike, normals: ArrayLike, mu: ArrayLike,
                    wrenches: ArrayLike, names: Sequence[str] = ()) -> StanceBatch:
        """A batch from arrays: mu a scalar, (N,) (one per stance), (n,) or (N, n)."""
        pos = np.asarray(positions, dtype=float)
        mus = np.asarray(mu, dtype=float)
        if pos.ndim == 3:
            count, n = pos.shape[:2]
            if mus.ndim == 0:
                mus = np.full((count, n), float(mus))
            elif mus.shape == (count,) and count != n:
                mus = np.repeat(mus[:, None], n, axis=1)
            elif mus.shape == (n,):
                mus = np.broadcast_to(mus, (count, n))
        return cls(pos, np.asarray(normals, dtype=float), mus, np.asarray(wrenches, dtype=float),
                   tuple(names))

    @classmethod
    def from_stances(cls, stances: Sequence[Stance]) -> StanceBatch:
        """Stack stances of one contact count, none with limits or linear constraints."""
        if not stances:
            raise StanceError("a stance batch needs at least one stance")
        n = stances[0].n
        for i, s in enumerate(stances):
            if s.n != n:
                raise StanceError(f"stance {i} has {s.n} contacts, the batch {n}")
            if s.has_limits or s.linear_constraints is not None:
                raise StanceError(f"stance {i} has force limits or linear constraints: "
                                  "solve it on its own (forcedist.solve_many does)")
        batch = cls.__new__(cls)  # the stances are valid already: stack, do not re-check
        arrays = {
            "positions": np.stack([s.positions for s in stances]),
            "normals": np.stack([s.normals for s in stances]),
            "mus": np.stack([s.mus for s in stances]),
            "wrenches": np.stack([np.asarray(s.wrench) for s in stances]),
        }
        for key, value in arrays.items():
            value.setflags(write=False)
            object.__setattr__(batch, key, value)
        object.__setattr__(batch, "names", tuple(stances[0].names))
        return batch

    def __len__(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n(self) -> int:
        """Contacts per stance."""
        return int(self.positions.shape[1])

    def stance(self, i: int) -> Stance:
        """The i-th stance."""
        return Stance.from_arrays(self.positions[i], self.normals[i], self.mus[i],
                                  self.wrenches[i], list(self.names))

    # ----- derived arrays ------------------------------------------------------------
    @cached_property
    def centroid(self) -> NDArray[np.float64]:
        """(N, 3) centroids of the contact positions."""
        return self.positions.sum(axis=1) / self.n

    @cached_property
    def arms(self) -> NDArray[np.float64]:
        """(N, n, 3) positions relative to the centroids."""
        return self.positions - self.centroid[:, None, :]

    @cached_property
    def size(self) -> NDArray[np.float64]:
        """(N,) largest distance of a contact from its centroid (m), at least 1e-12."""
        arms = self.arms
        return np.maximum(np.sqrt(np.einsum("ijk,ijk->ij", arms, arms).max(axis=1)), 1e-12)

    @cached_property
    def load(self) -> NDArray[np.float64]:
        """(N,) |f|."""
        f = self.wrenches[:, :3]
        return np.asarray(np.sqrt(np.einsum("ij,ij->i", f, f)))

    @cached_property
    def load_scale(self) -> NDArray[np.float64]:
        """(N,) |f|, or |m| over the size where f is zero (as :attr:`Stance.load_scale`)."""
        m = self.wrenches[:, 3:]
        moment = np.sqrt(np.einsum("ij,ij->i", m, m)) / self.size
        return np.where(self.load > 0, self.load, np.maximum(moment, 1e-12))

    @cached_property
    def axes(self) -> NDArray[np.float64]:
        """(N, n, 3, 3) foot-frame axes as rows (x, y, z), as :attr:`Stance.axes`."""
        n = self.normals
        nx, ny, nz = n[..., 0], n[..., 1], n[..., 2]
        s = np.sqrt(nx * nx + nz * nz)
        out = np.empty((*n.shape[:2], 3, 3))
        ok = s >= 1e-9
        s_safe = np.where(ok, s, 1.0)
        out[..., 0, 0], out[..., 0, 1], out[..., 0, 2] = nz / s_safe, 0.0, -nx / s_safe
        out[..., 1, 0], out[..., 1, 1], out[..., 1, 2] = -nx * ny / s_safe, s, -ny * nz / s_safe
        out[..., 2, :] = n
        if not ok.all():  # normals along y: x = normalize(n x x_hat), as the stance format says
            from forcedist.model.frames import foot_axes

            bad = ~ok
            out[bad] = foot_axes(n[bad])
        return out

    @cached_property
    def moment_rows(self) -> NDArray[np.float64]:
        """(N, 3, 3n) the grasp matrix's moment rows about each centroid."""
        x, y, z = self.arms[..., 0], self.arms[..., 1], self.arms[..., 2]
        rows = np.zeros((len(self), 3, self.n, 3))
        rows[:, 0, :, 1], rows[:, 0, :, 2] = -z, y
        rows[:, 1, :, 0], rows[:, 1, :, 2] = z, -x
        rows[:, 2, :, 0], rows[:, 2, :, 1] = -y, x
        return rows.reshape(len(self), 3, 3 * self.n)

    @cached_property
    def centroid_wrench(self) -> NDArray[np.float64]:
        """(N, 6) wrenches with their moments about the centroids."""
        f = self.wrenches[:, :3]
        out = self.wrenches.copy()
        out[:, 3:] -= np.cross(self.centroid, f)
        return out


def verify_batch(batch: StanceBatch, forces: NDArray[np.float64], friction: FrictionModel,
                 tolerances: Tolerances) -> tuple[NDArray[np.bool_], dict[str, NDArray[np.float64]],
                                                  dict[str, NDArray[np.float64]]]:
    """:func:`forcedist.model.solution.verify` for a whole batch: (verified, violations, metrics).

    Rows of ``forces`` (N, n, 3) that are NaN give NaN metrics and ``False``.
    """
    from forcedist.model.metrics import LOADED_FRACTION

    F = np.asarray(forces, dtype=float)
    count = len(batch)
    scale = batch.load_scale
    zeta = np.einsum("bnij,bnj->bni", batch.axes, F)
    fn = zeta[..., 2]
    residual = np.empty((count, 6))
    residual[:, :3] = F.sum(axis=1)
    residual[:, 3:] = np.einsum("bij,bj->bi", batch.moment_rows, F.reshape(count, -1))
    residual -= batch.centroid_wrench
    force_res = np.sqrt(np.einsum("ij,ij->i", residual[:, :3], residual[:, :3])) / scale
    moment_res = (np.sqrt(np.einsum("ij,ij->i", residual[:, 3:], residual[:, 3:]))
                  / (scale * batch.size))
    mags = np.sqrt(np.einsum("bnj,bnj->bn", F, F))
    ft = np.sqrt(zeta[..., 0] ** 2 + zeta[..., 1] ** 2)
    loaded = fn > LOADED_FRACTION * scale[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        ratios = np.where(loaded, ft / np.where(loaded, fn, 1.0), -np.inf)
    eps = ratios.max(axis=1)
    eps = np.where(np.isfinite(eps), eps, np.nan)
    flat = zeta.reshape(-1, 3)
    fric = friction.violation(flat, batch.mus.reshape(-1)).reshape(count, -1).max(axis=1)
    zeros = np.zeros(count)
    nan = np.isnan(F).any(axis=(1, 2))
    violations = {"friction": fric, "normal_limits": zeros.copy(),
                  "linear_constraints": zeros.copy()}
    metrics = {"max_force": mags.max(axis=1), "sum_force": mags.sum(axis=1),
               "max_friction_ratio": eps, "min_normal_force": fn.min(axis=1),
               "force_residual": force_res, "moment_residual": moment_res}
    for values in (*violations.values(), *metrics.values()):
        values[nan] = np.nan
    with np.errstate(invalid="ignore"):
        verified = ((force_res <= tolerances.residual) & (moment_res <= tolerances.residual)
                    & (fric <= tolerances.force * scale))
    return verified & ~nan, violations, metrics
