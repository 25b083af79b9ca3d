"""Many stances of one shape as arrays: :class:`StanceBatch`, the input of batched solves.

A planner checking thousands of footholds has them as arrays already; building a
:class:`~forcedist.model.stance.Stance` per foothold would cost more than solving
it.  A :class:`StanceBatch` holds N stances of n contacts each, without linear
constraints, as arrays (positions (N, n, 3), unit normals (N, n, 3), friction
coefficients (N, n), wrenches (N, 6) about the world origin, and optionally
normal-force limits (N, n), ``inf`` where a contact has none), validated as the
stance format validates one stance, and derives what the formulations and the
verification need (centroids, foot axes, the grasp matrix's moment rows, wrenches
about the centroids) for the whole batch in a few array operations.
``batch.stance(i)`` is the i-th as a :class:`Stance`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

import forcedist.kernel as kernel
from forcedist.errors import StanceError, StanceFormatError
from forcedist.model.limits import LIMITS, MAX_CONTACTS, MIN_NORMAL_LENGTH, contact_name, number
from forcedist.model.stance import COINCIDENT_TOL, Contact, Stance, float_array, name_list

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


def _stacked(arrays: list[Any], shape: tuple[int, ...]) -> NDArray[np.float64]:
    """Same-size arrays, one per stance, stacked into ``shape``: the kernel's copy
    (``_kernel.stack``: 0.07 against 0.25 us an array for np.concatenate, which checks
    each one), else np.concatenate (without the kernel, or arrays it cannot read)."""
    compiled = kernel.compiled
    if compiled is not None:
        out = np.empty(shape)
        try:
            compiled.stack(arrays, out)
        except (TypeError, ValueError, BufferError):
            pass
        else:
            return out
    return np.concatenate(arrays, dtype=float).reshape(shape)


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
        Contact names shared by the batch (``c0, c1 ...`` by default), each as
        :class:`~forcedist.model.stance.Contact` takes it.
    max_normal_forces
        (N, n) normal-force limits (N), ``inf`` where a contact has none, or ``None``
        for a batch without limits; the finite ones within the stance format's limit.
    """

    positions: NDArray[np.float64]
    normals: NDArray[np.float64]
    mus: NDArray[np.float64]
    wrenches: NDArray[np.float64]
    names: tuple[str, ...] = ()
    max_normal_forces: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        pos = float_array(self.positions, "positions", "(N, n, 3)", copy=True)
        nor = float_array(self.normals, "normals", "(N, n, 3)", copy=True)
        wre = float_array(self.wrenches, "wrenches", "(N, 6)", copy=True)
        mus = float_array(self.mus, "mus", "(N, n)", copy=True)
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
        if isinstance(self.names, (tuple, list)) and not self.names:
            names = tuple(f"c{i}" for i in range(n))
        else:  # each name as a Contact checks it
            names = tuple(contact_name(nm, i) for i, nm in enumerate(name_list(self.names, n)))
        if len(set(names)) != n:
            raise StanceFormatError(f"names must be {n} distinct contact names")
        limits = None
        if self.max_normal_forces is not None:
            limits = float_array(self.max_normal_forces, "max_normal_forces", f"({count}, {n})",
                                 copy=True)
            if limits.shape != (count, n):
                raise StanceFormatError(f"max_normal_forces must be ({count}, {n}), got "
                                        f"{limits.shape}")
            if np.isnan(limits).any() or (limits <= 0).any():
                bad = np.argwhere(np.isnan(limits) | (limits <= 0))[0]
                raise StanceError(f"stance {int(bad[0])}: contact {int(bad[1])}: "
                                  "max_normal_force must be positive (inf for none)")
            over = np.isfinite(limits) & (limits > LIMITS["force"][0])
            if over.any():  # the finite limits within the stance format's, as Contact's
                i, j = (int(k) for k in np.argwhere(over)[0])
                try:
                    number(float(limits[i, j]), "max_normal_force", "force", j)
                except StanceError as exn:
                    raise StanceError(f"stance {i}: {exn}") from exn
            limits.setflags(write=False)
        object.__setattr__(self, "max_normal_forces", limits)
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
        """A batch from arrays: mu a scalar, (N,) (one per stance), (n,) or (N, n).

        Raises
        ------
        StanceFormatError
            An argument is not real numbers (text, ``None``, complex numbers, a ragged list)
            or has the wrong shape; ``names`` is not n contact names.
        StanceError
            A value the stance format refuses, with the stance (and contact) named.
        """
        pos = float_array(positions, "positions", "(N, n, 3)")
        mus = float_array(mu, "mu", "(), (N,), (n,) or (N, n)")
        nor = float_array(normals, "normals", "(N, n, 3)")
        wre = float_array(wrenches, "wrenches", "(N, 6)")
        if pos.ndim == 3:
            count, n = pos.shape[:2]
            if mus.ndim == 0:
                mus = np.full((count, n), float(mus))
            elif mus.shape == (count,) and count != n:
                mus = np.repeat(mus[:, None], n, axis=1)
            elif mus.shape == (n,):
                mus = np.broadcast_to(mus, (count, n))
        # the names are checked (and made a tuple) with the arrays, in __post_init__
        return cls(pos, nor, mus, wre, cast("tuple[str, ...]", names))

    @classmethod
    def from_stances(cls, stances: Iterable[Stance]) -> StanceBatch:
        """Stack stances of one contact count, none with linear constraints (normal-force
        limits are kept: :attr:`max_normal_forces`); any iterable of stances (a generator,
        say) is taken as a list."""
        if isinstance(stances, Stance):
            raise StanceFormatError("from_stances takes a sequence of Stance, got one Stance: "
                                    "wrap it in a list")
        if isinstance(stances, (str, bytes)) or not isinstance(stances, Iterable):
            raise StanceFormatError("from_stances takes a sequence of Stance, got "
                                    f"{type(stances).__name__}")
        stances = list(stances)
        if not stances:
            raise StanceError("a stance batch needs at least one stance")
        n = stances[0].n if isinstance(stances[0], Stance) else 0
        for i, s in enumerate(stances):
            if not isinstance(s, Stance):
                raise StanceFormatError(f"stance {i} is not a Stance, got {type(s).__name__}")
            if len(s.contacts) != n:
                raise StanceError(f"stance {i} has {s.n} contacts, the batch {n}")
            if s.linear_constraints is not None:
                raise StanceError(f"stance {i} has linear constraints: "
                                  "solve it on its own (forcedist.solve_many does)")
        return cls.stacked(stances)

    @classmethod
    def stacked_alike(cls, stances: Sequence[Stance]) -> StanceBatch | None:
        """:meth:`stacked` of stances that share the first's contact count and have no
        normal-force limit and no linear constraints, checked while they are stacked (one
        pass over the stances in the kernel, ``_kernel.stack_alike``: each stance's
        attributes read once, against some 1.3 us a stance for the shape keys, the type
        checks and the lists of arrays in Python); None when some stance is not such (or
        not a :class:`Stance`) or without the kernel: the caller groups them by shape."""
        compiled = kernel.compiled
        if compiled is None or not stances or not isinstance(stances[0], Stance):
            return None
        count, n = len(stances), len(stances[0].contacts)
        arrays = {"positions": np.empty((count, n, 3)), "normals": np.empty((count, n, 3)),
                  "mus": np.empty((count, n)), "wrenches": np.empty((count, 6))}
        if compiled.stack_alike(stances, Stance, "contacts", n,
                                ("linear_constraints", "has_limits"),
                                ("positions", "normals", "mus", "wrench"),
                                tuple(arrays.values())) >= 0:
            return None
        return cls._unchecked(arrays, tuple(stances[0].names))

    @classmethod
    def _unchecked(cls, arrays: dict[str, NDArray[np.float64]], names: tuple[str, ...]
                   ) -> StanceBatch:
        """A batch of stacked arrays (``max_normal_forces`` among them or not) that are
        valid already: made read-only, nothing checked (:meth:`stacked`'s and
        :meth:`stacked_alike`'s)."""
        batch = cls.__new__(cls)
        object.__setattr__(batch, "max_normal_forces", None)
        for key, value in arrays.items():
            value.setflags(write=False)
            object.__setattr__(batch, key, value)
        object.__setattr__(batch, "names", names)
        return batch

    @classmethod
    def stacked(cls, stances: Sequence[Stance]) -> StanceBatch:
        """:meth:`from_stances` without its checks, for stances known to share one contact
        count and to have no linear constraints (:func:`forcedist.solve_many` groups them
        so); the stances are valid already, so nothing is re-checked."""
        count, n = len(stances), stances[0].n
        arrays = {
            "positions": _stacked([s.positions for s in stances], (count, n, 3)),
            "normals": _stacked([s.normals for s in stances], (count, n, 3)),
            "mus": _stacked([s.mus for s in stances], (count, n)),
            "wrenches": _stacked([s.wrench for s in stances], (count, 6)),
        }
        if any(s.has_limits for s in stances):
            arrays["max_normal_forces"] = _stacked([s.max_normal_forces for s in stances],
                                                   (count, n))
        return cls._unchecked(arrays, tuple(stances[0].names))

    def __len__(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n(self) -> int:
        """Contacts per stance."""
        return int(self.positions.shape[1])

    def stance(self, i: int) -> Stance:
        """The i-th stance (a full :class:`Stance`, validated)."""
        if self.max_normal_forces is None:
            return Stance.from_arrays(self.positions[i], self.normals[i], self.mus[i],
                                      self.wrenches[i], list(self.names))
        limits = [float(f) if np.isfinite(f) else None for f in self.max_normal_forces[i]]
        return Stance(tuple(Contact(nm, p, q, float(m), f) for nm, p, q, m, f in zip(
            self.names, self.positions[i], self.normals[i], self.mus[i], limits, strict=True)),
            wrench=self.wrenches[i])

    @property
    def has_limits(self) -> bool:
        """True when some stance of the batch has a normal-force limit."""
        return self.max_normal_forces is not None

    def view(self, i: int) -> Stance:
        """The i-th stance without a second validation, its derived arrays from the batch's."""
        cached = {"centroid": self.centroid[i], "arms": self.arms[i], "size": float(self.size[i]),
                  "load_scale": float(self.load_scale[i]), "axes": self.axes[i],
                  "moment_rows": self.moment_rows[i], "centroid_wrench": self.centroid_wrench[i]}
        limits = None if self.max_normal_forces is None else self.max_normal_forces[i]
        return Stance.trusted(self.positions[i], self.normals[i], self.mus[i], self.wrenches[i],
                              self.names, cached, limits)

    def _rows(self, start: int, stop: int) -> StanceBatch:
        """Stances ``start:stop`` as a batch on views of this one's arrays (not re-checked).

        :func:`forcedist.solve_many` solves a closed form slice by slice: each slice's
        derived arrays are computed afresh and stay in the cache while they are used.
        """
        part = StanceBatch.__new__(StanceBatch)
        for key in ("positions", "normals", "mus", "wrenches"):
            object.__setattr__(part, key, getattr(self, key)[start:stop])
        limits = self.max_normal_forces
        object.__setattr__(part, "max_normal_forces",
                           None if limits is None else limits[start:stop])
        object.__setattr__(part, "names", self.names)
        return part

    # ----- derived arrays ------------------------------------------------------------
    # Arrays named ``*_c`` are laid out contacts first, batch last: (3, n, N) or (n, N).
    # Reductions over the contacts then run along a long contiguous axis (measured 10 to
    # 20 times faster than over the short last axis of (N, n)).
    @cached_property
    def positions_c(self) -> NDArray[np.float64]:
        """(3, n, N) positions, component by component."""
        return np.ascontiguousarray(self.positions.transpose(2, 1, 0))

    @cached_property
    def normals_c(self) -> NDArray[np.float64]:
        """(3, n, N) unit normals, component by component."""
        return np.ascontiguousarray(self.normals.transpose(2, 1, 0))

    @cached_property
    def mus_c(self) -> NDArray[np.float64]:
        """(n, N) friction coefficients."""
        return np.ascontiguousarray(self.mus.T)

    @cached_property
    def centroid_c(self) -> NDArray[np.float64]:
        """(3, N) centroids."""
        c = self.positions_c.sum(axis=1)
        c /= self.n
        return c

    @cached_property
    def arms_c(self) -> NDArray[np.float64]:
        """(3, n, N) positions relative to the centroids."""
        return np.subtract(self.positions_c, self.centroid_c[:, None, :])

    @cached_property
    def centroid(self) -> NDArray[np.float64]:
        """(N, 3) centroids of the contact positions."""
        return np.ascontiguousarray(self.centroid_c.T)

    @cached_property
    def arms(self) -> NDArray[np.float64]:
        """(N, n, 3) positions relative to the centroids."""
        return self.positions - self.centroid[:, None, :]

    @cached_property
    def size(self) -> NDArray[np.float64]:
        """(N,) largest distance of a contact from its centroid (m), at least 1e-12."""
        a = self.arms_c
        out = np.einsum("ijk,ijk->jk", a, a).max(axis=0)
        return np.maximum(np.sqrt(out, out=out), 1e-12, out=out)

    @cached_property
    def _arm_moments(self) -> NDArray[np.float64]:
        """(6, N) second moments of the arms about each centroid: the sums over the contacts
        of x x, y y, z z, x y, x z, y z (G G' of equation (4) about the centroid is
        diag(n I, M) with M = sum_i (|r_i|^2 I - r_i r_i'), made of these)."""
        x, y, z = self.arms_c
        out = np.empty((6, len(self)))
        for row, (a, b) in enumerate(((x, x), (y, y), (z, z), (x, y), (x, z), (y, z))):
            np.einsum("ij,ij->j", a, b, out=out[row])
        return out

    @cached_property
    def _wrenches_c(self) -> NDArray[np.float64]:
        """(6, N) wrenches about the world origin, component by component."""
        return np.ascontiguousarray(self.wrenches.T)

    @cached_property
    def load(self) -> NDArray[np.float64]:
        """(N,) |f|."""
        f = self._wrenches_c
        return np.asarray(np.sqrt(f[0] ** 2 + f[1] ** 2 + f[2] ** 2))

    @cached_property
    def load_scale(self) -> NDArray[np.float64]:
        """(N,) |f|, or |m| about the centroid over the size where that is more (as
        :attr:`Stance.load_scale`)."""
        m = self._wrenches_c
        moment = np.sqrt(m[3] ** 2 + m[4] ** 2 + m[5] ** 2) / np.maximum(self.size, 1e-12)
        return np.maximum(np.maximum(self.load, moment), 1e-12)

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
        return np.ascontiguousarray(self.centroid_wrench_c.T)

    @cached_property
    def centroid_wrench_c(self) -> NDArray[np.float64]:
        """(6, N) wrenches about the centroids."""
        f = self._wrenches_c
        c = self.centroid_c
        out = f.copy()
        out[3] -= c[1] * f[2] - c[2] * f[1]
        out[4] -= c[2] * f[0] - c[0] * f[2]
        out[5] -= c[0] * f[1] - c[1] * f[0]
        return out


def foot_components_c(normals_c: NDArray[np.float64], F: NDArray[np.float64]
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Foot-frame components (ζ_x, ζ_y, ζ_z), each (n, N), of forces F (3, n, N).

    From the unit normals (3, n, N) directly (the foot frame of the stance format:
    x = (n_z, 0, -n_x)/s, y = (-n_x n_y, s^2, -n_y n_z)/s with s^2 = n_x^2 + n_z^2),
    without building the frames; normals along y use the frames of
    :func:`forcedist.model.frames.foot_axes`.  The arrays returned are new (the
    caller may overwrite them).
    """
    nx, ny, nz = normals_c
    fx, fy, fz = F
    s2 = nx * nx
    s2 += nz * nz
    s = np.sqrt(s2)
    every = bool(s.min(initial=np.inf) >= 1e-9)
    ok = None if every else s >= 1e-9
    inv = np.divide(1.0, s, out=s) if ok is None else 1.0 / np.where(ok, s, 1.0)
    h = nx * fx  # F · (n_x, 0, n_z)
    h += nz * fz
    zz = ny * fy
    zz += h
    zx = nz * fx
    zx -= nx * fz
    zx *= inv
    zy = np.multiply(s2, fy, out=s2)
    h *= ny
    zy -= h
    zy *= inv
    if ok is not None:
        from forcedist.model.frames import foot_axes

        bad = ~ok
        axes = foot_axes(np.stack([nx[bad], ny[bad], nz[bad]], axis=1))
        forces = np.stack([fx[bad], fy[bad], fz[bad]], axis=1)
        zeta = np.einsum("kij,kj->ki", axes, forces)
        zx[bad], zy[bad], zz[bad] = zeta[:, 0], zeta[:, 1], zeta[:, 2]
    return zx, zy, zz


def to_components(forces: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, n, 3) forces as (3, n, N) components."""
    return np.ascontiguousarray(np.asarray(forces, dtype=float).transpose(2, 1, 0))


def from_components(forces_c: NDArray[np.float64]) -> NDArray[np.float64]:
    """(3, n, N) components as (N, n, 3) forces."""
    return np.ascontiguousarray(forces_c.transpose(2, 1, 0))


def _contact_dot(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N,) sums over the contacts of a * b, both (n, N): one pass, no temporary."""
    return np.asarray(np.einsum("ij,ij->j", a, b))


def verify_batch(batch: StanceBatch, forces: NDArray[np.float64], friction: FrictionModel,
                 tolerances: Tolerances, forces_c: NDArray[np.float64] | None = None
                 ) -> tuple[NDArray[np.bool_], dict[str, NDArray[np.float64]],
                            dict[str, NDArray[np.float64]]]:
    """:func:`forcedist.model.solution.verify` for a whole batch: (verified, violations, metrics).

    The same quantities (residuals of equation (3) about each centroid, friction
    violations in newtons against equation (10)'s pyramid or the cone, the paper's
    epsilon over loaded contacts, magnitudes), written component by component in the
    batch's contact-major layout (``forces_c``, (3, n, N), when the caller has it).
    Rows of ``forces`` (N, n, 3) that are NaN give NaN metrics and ``False``.
    """
    from forcedist.model.metrics import LOADED_FRACTION

    F = to_components(forces) if forces_c is None else forces_c
    count = len(batch)
    scale = batch.load_scale
    fx, fy, fz = F
    ax, ay, az = batch.arms_c
    w = batch.centroid_wrench_c
    # the residual of equation (3) about each centroid
    rf = F.sum(axis=1)
    rf -= w[:3]
    rf0, rf1, rf2 = rf
    rm0 = _contact_dot(ay, fz) - _contact_dot(az, fy) - w[3]
    rm1 = _contact_dot(az, fx) - _contact_dot(ax, fz) - w[4]
    rm2 = _contact_dot(ax, fy) - _contact_dot(ay, fx) - w[5]
    force_res = np.sqrt(rf0 * rf0 + rf1 * rf1 + rf2 * rf2) / scale
    moment_res = np.sqrt(rm0 * rm0 + rm1 * rm1 + rm2 * rm2) / (scale * batch.size)
    mags = np.einsum("ijk,ijk->jk", F, F)
    np.sqrt(mags, out=mags)
    zx, zy, zz = foot_components_c(batch.normals_c, F)
    ft = zx * zx
    ft += zy * zy
    np.sqrt(ft, out=ft)
    loaded = zz > LOADED_FRACTION * scale
    ratios = np.full_like(ft, -np.inf)
    np.divide(ft, zz, out=ratios, where=loaded)
    eps = ratios.max(axis=0)
    eps[~np.isfinite(eps)] = np.nan
    fric = _largest_friction_violation(friction, zx, zy, zz, ft, batch.mus_c)
    limits = np.zeros(count)
    if batch.max_normal_forces is not None:  # the normal components beyond their limits
        over = (zz - batch.max_normal_forces.T).max(axis=0)
        limits = np.maximum(over, 0.0, out=over)
    nan = np.isnan(rf0)
    violations = {"friction": fric, "normal_limits": limits,
                  "linear_constraints": np.zeros(count)}
    metrics = {"max_force": mags.max(axis=0), "sum_force": mags.sum(axis=0),
               "max_friction_ratio": eps, "min_normal_force": zz.min(axis=0),
               "force_residual": force_res, "moment_residual": moment_res}
    if nan.any():
        for values in (*violations.values(), *metrics.values()):
            values[nan] = np.nan
    with np.errstate(invalid="ignore"):
        verified = ((force_res <= tolerances.residual) & (moment_res <= tolerances.residual)
                    & (np.maximum(fric, limits) <= tolerances.force * scale))
    return verified & ~nan, violations, metrics


def _largest_friction_violation(friction: FrictionModel, zx: NDArray[np.float64],
                                zy: NDArray[np.float64], zz: NDArray[np.float64],
                                ft: NDArray[np.float64], mus: NDArray[np.float64]
                                ) -> NDArray[np.float64]:
    """(N,) the largest :meth:`FrictionModel.violation` over the contacts, from the foot-frame
    components (n, N) and the tangential magnitudes ``ft``; overwrites ``zx`` and ``zy``.

    The largest of max(v_i, 0) is max(largest v_i, 0), so the clip is taken once per stance.
    """
    from forcedist.model.friction import Cone, Polyhedral

    if isinstance(friction, Polyhedral):
        m = friction.scale * mus
        if friction.facets == 4 and not friction.outer:  # the paper's pyramid: u = ±x, ±y
            np.abs(zx, out=zx)
            tangential = np.maximum(zx, np.abs(zy, out=zy), out=zx)
        else:
            u = friction.directions
            tangential = zx * u[0, 0] + zy * u[0, 1]
            for ux, uy in u[1:]:
                np.maximum(tangential, zx * ux + zy * uy, out=tangential)
        tangential -= m * zz
        np.multiply(m, m, out=m)
        m += 1.0
        tangential /= np.sqrt(m, out=m)
        worst = tangential.max(axis=0)
        return np.maximum(worst, 0.0, out=worst)
    if isinstance(friction, Cone):  # Cone.violation, on the components
        inside = ft <= mus * zz
        polar = mus * ft <= -zz
        dist = (ft - mus * zz) / np.sqrt(1.0 + mus * mus)
        dist[polar] = np.hypot(ft[polar], zz[polar])
        dist[inside] = 0.0
        return np.asarray(dist.max(axis=0))
    flat = np.stack([zx.ravel(), zy.ravel(), zz.ravel()], axis=1)
    return np.asarray(friction.violation(flat, mus.ravel()).reshape(zx.shape).max(axis=0))
