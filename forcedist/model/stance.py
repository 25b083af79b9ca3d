"""Contacts and stances, and the stance file format of ``docs/stance-format.md``.

A :class:`Stance` is one instant of a legged vehicle or a grasp: the contacts
and the load wrench (f, m) that the contact forces must sum to, in one world
frame, SI units.  Both classes are frozen dataclasses that validate on
creation, so a stance that exists is a valid one.
"""

from __future__ import annotations

import json
import math
import os
import reprlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from numbers import Real
from pathlib import Path
from typing import Any, Generic, Self, TypeVar, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from forcedist.errors import InputError, StanceError, StanceFormatError
from forcedist.model.body import RigidBody
from forcedist.model.frames import foot_axes
from forcedist.model.limits import (
    LIMITS,
    MAX_CONSTRAINT_ROWS,
    MAX_CONTACTS,
    MAX_FILE_BYTES,
    MIN_NORMAL_LENGTH,
    contact_name,
    number,
    numbers,
)

#: Two contacts closer than this fraction of the stance size (or 1e-9 m) coincide.
COINCIDENT_TOL = 1e-9

_T = TypeVar("_T")


class _cached_property(Generic[_T]):
    """:func:`functools.cached_property` without the lock it takes on Python 3.11.

    Python 3.12 dropped that lock (it serialised the first computation of a property
    across all instances); here it cost about 0.3 us on each first access of the
    stance's derived arrays, which every solve of a new stance makes.  The value is
    computed on the first access and kept in the instance's ``__dict__``, where later
    accesses find it without calling the descriptor (as functools' does).
    """

    def __init__(self, func: Callable[[Any], _T]) -> None:
        self.func = func
        self.attrname = func.__name__
        self.__doc__ = func.__doc__

    def __set_name__(self, owner: type, name: str) -> None:
        self.attrname = name

    @overload
    def __get__(self, instance: None, owner: type | None = None) -> Self: ...

    @overload
    def __get__(self, instance: object, owner: type | None = None) -> _T: ...

    def __get__(self, instance: object | None, owner: type | None = None) -> Self | _T:
        if instance is None:
            return self
        value = self.func(instance)
        instance.__dict__[self.attrname] = value
        return value


#: The coincidence test runs contact by contact only for two contacts closer than this
#: many times its tolerance (far above the rounding that separates the two distances).
_COINCIDENT_MARGIN = 1.5


#: A symmetric positive semi-definite 3 x 3 matrix M counts as well conditioned for its
#: closed-form inverse when det M > this times (trace M)^3 (:func:`_pinv_psd3`, and
#: :func:`forcedist.model.certificates.balanced_margins_batch` over a batch).
PSD3_CONDITION = 1e-9


def _pinv_psd3(M: NDArray[np.float64]) -> NDArray[np.float64]:
    """The (pseudo-)inverse of a symmetric positive semi-definite 3 x 3 matrix: its
    adjugate over its determinant when well conditioned, numpy's pinv otherwise."""
    (a, b, c), (_, d, e), (_, _, f) = M.tolist()
    A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
    det = a * A + b * B + c * C
    trace = a + d + f
    if trace > 0 and det > PSD3_CONDITION * trace * trace * trace:
        D, E, F = a * f - c * c, b * c - a * e, a * d - b * b
        return np.array([[A, B, C], [B, D, E], [C, E, F]]) / det
    return np.asarray(np.linalg.pinv(M, hermitian=True), dtype=float)


def _closest_squared(pos: NDArray[np.float64]) -> float:
    """The smallest squared distance between two of the positions (n, 3), n >= 2."""
    d = pos[:, None, :] - pos[None, :, :]
    sq = np.add.reduce(d * d, 2)
    sq.reshape(-1)[:: len(pos) + 1] = np.inf  # not a contact and itself
    return float(np.minimum.reduce(sq, None))


def float_array(value: Any, what: str, shape: str, *, copy: bool = False,
                error: type[InputError] = StanceFormatError) -> NDArray[np.float64]:
    """``np.asarray(value, dtype=float)`` for the constructors from arrays, refusing what
    numpy would take or break on: text, ``None``, booleans, a ragged list, and complex
    numbers (whose imaginary parts numpy would drop with a warning).

    Parameters
    ----------
    value
        An array or nested lists of real numbers.
    what
        The field, for the message (``"positions"``).
    shape
        The expected shape, for the message (``"(n, 3)"``); the caller checks it.
    copy
        Return a new array even when ``value`` is a float array already.
    error
        What to raise (a method's option: :class:`~forcedist.errors.OptionError`).

    Raises
    ------
    StanceFormatError
        ``value`` is not real numbers (or ``error``).
    """
    try:
        a = np.asarray(value)
    except (TypeError, ValueError) as exn:  # a ragged list
        raise error(f"{what} must be real numbers of shape {shape}, got a ragged list"
                    ) from exn
    kind = a.dtype.kind
    if kind in "fiu":
        return np.array(a, dtype=float) if copy else a.astype(float, copy=False)
    if kind == "c":
        raise error(f"{what} must be real numbers, got complex ones "
                    "(numpy would drop their imaginary parts)")
    shown = value
    if kind == "O":  # objects (huge integers, None ...): real numbers only
        shown = next((x for x in a.flat if not isinstance(x, Real) or isinstance(x, bool)), a)
        if shown is a:
            try:
                return a.astype(float)
            except OverflowError as exn:
                raise error(f"{what} has a number out of range") from exn
    raise error(f"{what} must be real numbers of shape {shape} (not text, "
                f"booleans or None), got {reprlib.repr(shown)}")


def name_list(value: Any, n: int) -> list[Any]:
    """The n contact names given to a constructor from arrays, as a list (each name is
    checked by :func:`~forcedist.model.limits.contact_name` where it is used)."""
    if isinstance(value, (str, bytes)):
        raise StanceFormatError(f"names must be a sequence of {n} contact names, "
                                f"got the string {reprlib.repr(value)}")
    try:
        names = list(value)
    except TypeError as exn:
        raise StanceFormatError(f"names must be a sequence of {n} contact names, "
                                f"got {reprlib.repr(value)}") from exn
    if len(names) != n:
        raise StanceFormatError(f"names must be {n} contact names (one per contact), "
                                f"got {len(names)}")
    return names


_CONTACT_KEYS = {"name", "position", "normal", "mu", "max_normal_force"}
_STANCE_KEYS = {"contacts", "mu", "wrench", "body", "linear_constraints"}


@dataclass(frozen=True, eq=False)
class Contact:
    """A point contact with Coulomb friction.

    Attributes
    ----------
    name
        Label (a leg or finger name): a string, as
        :func:`~forcedist.model.limits.contact_name` takes it.
    position
        Contact centre r_i in the world frame (m), shape (3,).
    normal
        Outward terrain normal n_i (ground into foot), shape (3,), any
        non-zero length; :attr:`unit_normal` is it normalised.
    mu
        Static friction coefficient, > 0, or ``None`` to use the stance's.
    max_normal_force
        Optional upper bound on the normal force (N).
    """

    name: str
    position: NDArray[np.float64]
    normal: NDArray[np.float64]
    mu: float | None = None
    max_normal_force: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", contact_name(self.name))
        object.__setattr__(self, "position", numbers(self.position, (3,), "position", "length"))
        object.__setattr__(self, "normal", numbers(self.normal, (3,), "normal", "normal"))
        x, y, z = self.normal.tolist()
        # numpy's norm decides, asked only when the length is near the bound or below it
        if (x * x + y * y + z * z < (2 * MIN_NORMAL_LENGTH) ** 2
                and np.linalg.norm(self.normal) < MIN_NORMAL_LENGTH):
            raise StanceError(f"normal is zero (length below {MIN_NORMAL_LENGTH:g}); "
                              "give the outward terrain normal")
        if self.mu is not None:
            object.__setattr__(self, "mu", number(self.mu, "mu", "mu"))
        if self.max_normal_force is not None:
            object.__setattr__(self, "max_normal_force",
                               number(self.max_normal_force, "max_normal_force", "force"))

    @classmethod
    def _checked(cls, name: Any, position: NDArray[np.float64], normal: NDArray[np.float64],
                 mu: float | None) -> Contact:
        """A contact whose position and normal the caller checked as :meth:`__post_init__`
        does (read-only float arrays (3,), within their limits, the normal not zero); the
        name and mu are checked here, as there."""
        contact = cls.__new__(cls)
        contact.__dict__.update(
            name=contact_name(name),
            position=position, normal=normal,
            mu=None if mu is None else number(mu, "mu", "mu"), max_normal_force=None)
        return contact

    @property
    def unit_normal(self) -> NDArray[np.float64]:
        """The normal scaled to unit length."""
        return self.normal / np.linalg.norm(self.normal)

    def to_dict(self) -> dict[str, Any]:
        """The contact's entry in a stance file."""
        d: dict[str, Any] = {
            "name": self.name,
            "position": self.position.tolist(),
            "normal": self.normal.tolist(),
        }
        if self.mu is not None:
            d["mu"] = self.mu
        if self.max_normal_force is not None:
            d["max_normal_force"] = self.max_normal_force
        return d


@dataclass(frozen=True, eq=False)
class LinearConstraints:
    """Linear force constraints A q <= b on the stacked world-frame forces q = (F_1, ..., F_n)."""

    A: NDArray[np.float64]
    b: NDArray[np.float64]

    def __post_init__(self) -> None:
        A = numbers(self.A, ("k", "3n"), "linear_constraints.A", "constraint_row")
        b = numbers(self.b, ("k",), "linear_constraints.b", "constraint_bound")
        if A.shape[0] != b.shape[0] or A.shape[0] == 0:
            raise StanceFormatError(
                f"linear_constraints: A must be (k, 3n) and b (k,) with k >= 1, "
                f"got {A.shape} and {b.shape}"
            )
        if A.shape[0] > MAX_CONSTRAINT_ROWS:
            raise StanceError(f"linear_constraints has {A.shape[0]} rows, beyond the limit "
                              f"{MAX_CONSTRAINT_ROWS} (docs/stance-format.md, Limits)")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "b", b)

    def violation(self, forces: ArrayLike) -> float:
        """Largest violation max(A q - b, 0) in the rows' units (N for force rows)."""
        q = np.asarray(forces, dtype=float).reshape(-1)
        return float(max(0.0, np.max(self.A @ q - self.b, initial=0.0)))


#: Per contact count n: :func:`_moment_scatter` and :func:`_verification_layout`.
_MOMENT_SCATTER: dict[int, tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]] = {}
_VERIFICATION_LAYOUT: dict[int, tuple[NDArray[np.float64], NDArray[np.intp]]] = {}


def _moment_scatter(n: int) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
    """Where the arms go in :attr:`Stance.moment_rows`, for n contacts (made once per n).

    Returns
    -------
    dst, src, sign
        ``rows.reshape(-1)[dst] = arms.reshape(-1)[src] * sign`` fills the (3, 3n)
        rows [R_1 ... R_n] with R_i = [[0, -z, y], [z, 0, -x], [-y, x, 0]] of arm i.
    """
    try:
        return _MOMENT_SCATTER[n]
    except KeyError:
        pass
    # (row, column in the block, arm component, sign) of the six non-zero entries
    entries = ((0, 1, 2, -1.0), (0, 2, 1, 1.0), (1, 0, 2, 1.0), (1, 2, 0, -1.0),
               (2, 0, 1, -1.0), (2, 1, 0, 1.0))
    dst = np.array([r * 3 * n + 3 * i + c for i in range(n) for r, c, _, _ in entries],
                   dtype=np.intp)
    src = np.array([3 * i + j for i in range(n) for _, _, j, _ in entries], dtype=np.intp)
    sign = np.array([s for _ in range(n) for _, _, _, s in entries])
    for a in (dst, src, sign):
        a.setflags(write=False)
    return _MOMENT_SCATTER.setdefault(n, (dst, src, sign))


def _verification_layout(n: int) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """The layout of :attr:`Stance.verification_matrix` for n contacts (made once per n).

    Returns
    -------
    template, blocks
        The (6 + 3n, 3n) matrix with its force rows [I ... I] and zeros elsewhere
        (copy it), and the flat indices of its foot-frame blocks in the order of
        ``axes.reshape(-1)``: block i holds ``axes[i]`` at rows 6 + 3i, columns 3i.
    """
    try:
        return _VERIFICATION_LAYOUT[n]
    except KeyError:
        pass
    template = np.zeros((6 + 3 * n, 3 * n))
    template[:3] = np.tile(np.eye(3), n)
    blocks = np.array([(6 + 3 * i + a) * 3 * n + 3 * i + b
                       for i in range(n) for a in range(3) for b in range(3)], dtype=np.intp)
    template.setflags(write=False)
    blocks.setflags(write=False)
    return _VERIFICATION_LAYOUT.setdefault(n, (template, blocks))


def _within(a: NDArray[np.float64], kind: str) -> bool:
    """Whether every entry of ``a`` is finite and within ``LIMITS[kind]``."""
    if not a.size:
        return True
    top = float(np.maximum.reduce(np.abs(a), axis=None))
    return math.isfinite(top) and top <= LIMITS[kind][0]


def _array_contacts(names: list[Any], pos: NDArray[np.float64], nor: NDArray[np.float64],
                    mus: NDArray[np.float64] | None) -> list[Contact]:
    """The contacts of :meth:`Stance.from_arrays`: those of ``Contact(name, p, q[, mu])``
    row by row, their numbers checked once for all rows.

    When a number fails, the contacts are made one by one as before, so that the
    first failing contact raises its own error; the names and coefficients are
    checked contact by contact either way, in the same order.
    """
    # the normals' lengths far from the zero bound, else Contact's own check decides
    checked = (_within(pos, "length") and _within(nor, "normal")
               and (not len(nor) or float(np.minimum.reduce(np.einsum("ij,ij->i", nor, nor)))
                    >= (2 * MIN_NORMAL_LENGTH) ** 2))
    if not checked:
        if mus is None:
            return [Contact(nm, p, q) for nm, p, q in zip(names, pos, nor, strict=True)]
        return [Contact(nm, p, q, float(m))
                for nm, p, q, m in zip(names, pos, nor, mus, strict=True)]
    # one read-only copy of each array; a contact's position and normal are its rows
    pos, nor = np.array(pos), np.array(nor)
    pos.setflags(write=False)
    nor.setflags(write=False)
    if mus is None:
        return [Contact._checked(nm, p, q, None)
                for nm, p, q in zip(names, pos, nor, strict=True)]
    return [Contact._checked(nm, p, q, float(m))
            for nm, p, q, m in zip(names, pos, nor, mus, strict=True)]


class _LazyContacts(Sequence["Contact"]):
    """The contacts of a :meth:`Stance.trusted` stance, made from its arrays when asked for."""

    def __init__(self, positions: NDArray[np.float64], normals: NDArray[np.float64],
                 mus: NDArray[np.float64], names: Sequence[str],
                 limits: NDArray[np.float64] | None = None) -> None:
        self._arrays = (positions, normals, mus, tuple(names))
        self._limits = limits
        self._made: tuple[Contact, ...] | None = None

    def _contacts(self) -> tuple[Contact, ...]:
        if self._made is None:
            pos, nor, mus, names = self._arrays
            limits = ([None] * len(pos) if self._limits is None else
                      [float(f) if math.isfinite(f) else None for f in self._limits.tolist()])
            self._made = tuple(Contact(nm, p, q, float(m), f) for nm, p, q, m, f in
                               zip(names, pos, nor, mus, limits, strict=True))
        return self._made

    def __len__(self) -> int:
        return len(self._arrays[0])

    def __getitem__(self, index: Any) -> Any:
        return self._contacts()[index]

    def __iter__(self) -> Iterator[Contact]:
        return iter(self._contacts())


@dataclass(frozen=True, eq=False)
class Stance:
    """One instant of a legged vehicle (or a grasp): contacts and load wrench.

    Attributes
    ----------
    contacts
        At least two contacts at distinct positions.
    wrench
        ``[fx, fy, fz, mx, my, mz]`` about the world origin: sum F_i = f and
        sum r_i × F_i = m.  Computed from :attr:`body` (equation (1)) when a
        body is given instead.
    mu
        Stance-wide friction coefficient for contacts that give none.
    body
        The rigid body whose motion produced the wrench, kept for round trips.
    linear_constraints
        Optional A q <= b rows (e.g. from joint-torque limits).
    """

    contacts: tuple[Contact, ...]
    wrench: NDArray[np.float64] | None = None
    mu: float | None = None
    body: RigidBody | None = None
    linear_constraints: LinearConstraints | None = None

    def __post_init__(self) -> None:
        try:
            contacts = tuple(self.contacts)
        except TypeError as exn:
            raise StanceFormatError("contacts must be a sequence of Contact, got "
                                    f"{reprlib.repr(self.contacts)}") from exn
        object.__setattr__(self, "contacts", contacts)
        if len(contacts) < 2:
            raise StanceError(f"a stance needs at least 2 contacts, got {len(contacts)}")
        if len(contacts) > MAX_CONTACTS:
            raise StanceError(f"a stance has at most {MAX_CONTACTS} contacts, got "
                              f"{len(contacts)} (docs/stance-format.md, Limits)")
        if self.mu is not None:
            object.__setattr__(self, "mu", number(self.mu, "mu", "mu"))
        for i, c in enumerate(contacts):
            if not isinstance(c, Contact):
                raise StanceError("not a Contact", i)
            if c.mu is None and self.mu is None:
                raise StanceError("no mu: give contacts[i].mu or the stance's mu", i)
        names = [c.name for c in contacts]
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise StanceError(f"contact names must be unique; repeated: {', '.join(dup)}")
        if (self.wrench is None) == (self.body is None):
            raise StanceFormatError("give exactly one of wrench and body")
        if self.body is not None:
            if not isinstance(self.body, RigidBody):
                raise StanceFormatError("body must be a forcedist RigidBody (RigidBody.from_dict "
                                        f"reads a body block), got {type(self.body).__name__}")
            object.__setattr__(self, "wrench", self.body.wrench())
        what = "wrench (from body)" if self.body is not None else "wrench"
        wrench = numbers(self.wrench, (6,), what, None)
        f0, f1, f2, m0, m1, m2 = wrench.tolist()  # finite: only the magnitudes to check
        if max(abs(f0), abs(f1), abs(f2)) > LIMITS["force"][0]:
            numbers(wrench[:3], (3,), f"{what}: the force part", "force")  # raises
        if max(abs(m0), abs(m1), abs(m2)) > LIMITS["moment"][0]:
            numbers(wrench[3:], (3,), f"{what}: the moment part", "moment")  # raises
        object.__setattr__(self, "wrench", wrench)
        pos = np.array([c.position for c in contacts])
        pos.setflags(write=False)
        # the per-contact arrays every solve needs, gathered in this loop over the contacts
        # once (the cached properties of the same names)
        d = self.__dict__
        d["positions"] = pos
        raw = np.array([c.normal for c in contacts])
        normals = raw / np.sqrt(np.einsum("ij,ij->i", raw, raw))[:, None]
        normals.setflags(write=False)
        d["normals"] = normals
        d["mus"] = np.array([c.mu if c.mu is not None else self.mu for c in contacts])
        limits = [c.max_normal_force for c in contacts]
        d["has_limits"] = any(v is not None for v in limits)
        d["max_normal_forces"] = np.array([np.inf if v is None else v for v in limits])
        # np.ptp(pos, axis=0).max() (the same two reductions)
        extent = np.maximum.reduce(pos, 0) - np.minimum.reduce(pos, 0)
        tol = COINCIDENT_TOL * max(1.0, float(np.maximum.reduce(extent)))
        if _closest_squared(pos) < (_COINCIDENT_MARGIN * tol) ** 2:
            # two contacts within about tol: the exact test, contact by contact, decides
            for i in range(len(contacts)):
                dist = np.linalg.norm(pos[i + 1 :] - pos[i], axis=1)
                if dist.size and dist.min() < tol:
                    j = i + 1 + int(np.argmin(dist))
                    raise StanceError(f"coincides with contact {j} ({contacts[j].name})", i)
        lc = self.linear_constraints
        if lc is not None and not isinstance(lc, LinearConstraints):
            raise StanceFormatError("linear_constraints must be a forcedist LinearConstraints "
                                    f"(A, b), got {type(lc).__name__}")
        if lc is not None and lc.A.shape[1] != 3 * len(contacts):
            raise StanceFormatError(
                f"linear_constraints.A must have 3n = {3 * len(contacts)} columns, "
                f"got {lc.A.shape[1]}"
            )

    # ----- derived arrays -------------------------------------------------
    @property
    def n(self) -> int:
        """Number of contacts."""
        return len(self.contacts)

    @_cached_property
    def positions(self) -> NDArray[np.float64]:
        """Contact positions, shape (n, 3)."""
        return np.array([c.position for c in self.contacts])

    @_cached_property
    def normals(self) -> NDArray[np.float64]:
        """Unit normals, shape (n, 3)."""
        raw = np.array([c.normal for c in self.contacts])
        out = raw / np.sqrt(np.einsum("ij,ij->i", raw, raw))[:, None]
        out.setflags(write=False)
        return out

    @_cached_property
    def mus(self) -> NDArray[np.float64]:
        """Friction coefficient of each contact, shape (n,)."""
        return np.array([c.mu if c.mu is not None else self.mu for c in self.contacts])

    @_cached_property
    def max_normal_forces(self) -> NDArray[np.float64]:
        """Per-contact normal-force limits (N), ``inf`` where none, shape (n,)."""
        return np.array(
            [np.inf if c.max_normal_force is None else c.max_normal_force for c in self.contacts]
        )

    @_cached_property
    def has_limits(self) -> bool:
        """True when some contact has a ``max_normal_force``."""
        return bool(np.isfinite(self.max_normal_forces).any())

    @_cached_property
    def limited(self) -> tuple[int, ...]:
        """Indices of the contacts that have a ``max_normal_force``, in order."""
        if not self.has_limits:
            return ()
        return tuple(np.flatnonzero(np.isfinite(self.max_normal_forces)).tolist())

    @_cached_property
    def structure_key(self) -> tuple[int, tuple[int, ...], int]:
        """What a compiled problem's structure takes from the stance (a key of the memos):
        the contact count, the limited contacts (:attr:`limited`) and the linear constraint
        rows (0 without)."""
        lc = self.linear_constraints
        return len(self.contacts), self.limited, 0 if lc is None else int(lc.A.shape[0])

    @property
    def names(self) -> list[str]:
        """Contact names in order."""
        return [c.name for c in self.contacts]

    @property
    def force(self) -> NDArray[np.float64]:
        """Force part f of the wrench."""
        assert self.wrench is not None
        return self.wrench[:3]

    @property
    def moment(self) -> NDArray[np.float64]:
        """Moment part m of the wrench, about the world origin."""
        assert self.wrench is not None
        return self.wrench[3:]

    @_cached_property
    def centroid(self) -> NDArray[np.float64]:
        """Centroid of the contact positions."""
        return np.add.reduce(self.positions, 0) / self.n

    @_cached_property
    def size(self) -> float:
        """Length scale: the largest distance of a contact from the centroid (m)."""
        return math.sqrt(max([x * x + y * y + z * z for x, y, z in self.arms.tolist()]))

    @property
    def load(self) -> float:
        """Magnitude |f| of the force part of the wrench (N)."""
        fx, fy, fz = self.force.tolist()
        return math.sqrt(fx * fx + fy * fy + fz * fz)

    @_cached_property
    def load_scale(self) -> float:
        """The load's scale (N): |f|, or the moment about the centroid over the stance size
        where that is more (a load that is nearly a pure moment; exactly one when f = 0).

        The solvers' force unit and what residuals and force tolerances are relative to.
        Taking the larger keeps a moment of 1e6 N m with a force of 1e-6 N from becoming
        1e12 in solver units (the cone's interior-point method then claimed unboundedness
        on a stance that cannot stand)."""
        mx, my, mz = self.centroid_wrench[3:].tolist()
        moment = math.sqrt(mx * mx + my * my + mz * mz) / max(self.size, 1e-12)
        return max(self.load, moment, 1e-12)

    @_cached_property
    def axes(self) -> NDArray[np.float64]:
        """Foot-frame axes (n, 3, 3): ``axes[i]`` rows are frame i's x, y, z (R_Ci^E.T)."""
        a = foot_axes(self.normals)
        a.setflags(write=False)
        return a

    @_cached_property
    def arms(self) -> NDArray[np.float64]:
        """Contact positions relative to the centroid (n, 3), m."""
        return self.positions - self.centroid

    @_cached_property
    def moment_rows(self) -> NDArray[np.float64]:
        """The moment rows of the grasp matrix about the centroid (3, 3n): [R_1 ... R_n].

        ``moment_rows @ q`` is the moment of the stacked forces q about the
        centroid (equation (3) with the origin moved to the centroid).
        """
        n = self.n
        dst, src, sign = _moment_scatter(n)
        rows = np.zeros(9 * n)
        rows[dst] = self.arms.reshape(-1)[src] * sign
        out = rows.reshape(3, 3 * n)
        out.setflags(write=False)
        return out

    @_cached_property
    def grasp_pinv(self) -> NDArray[np.float64]:
        """G+ (3n, 6): the pseudo-inverse of the grasp matrix about the centroid (eq. 3).

        About the centroid the arms sum to zero, so G G' is block diagonal: n I for
        the force rows and M = sum R_i R_i' (3 x 3) for the moment rows, and
        G+ = G' (G G')+ = [T' / n, R' M+] with T = [I ... I]: a force residual spread
        evenly over the contacts, a moment residual turned into R' M+ r_m.  M is
        inverted in closed form, by a pseudo-inverse when it is singular (collinear
        contacts).  ``grasp_pinv @ r`` is the minimum-norm force set of wrench r.
        """
        n = self.n
        R = self.moment_rows
        out = np.empty((3 * n, 6))
        out[:, :3] = np.tile(np.eye(3) / n, (n, 1))
        out[:, 3:] = R.T @ _pinv_psd3(R @ R.T)
        out.setflags(write=False)
        return out

    @_cached_property
    def mu_list(self) -> list[float]:
        """:attr:`mus` as Python floats (verification of a few contacts)."""
        out: list[float] = self.mus.tolist()
        return out

    @_cached_property
    def verification_matrix(self) -> NDArray[np.float64]:
        """(6 + 3n, 3n): the stacked forces q to [sum of forces; moment about the centroid;
        each force's foot-frame components ζ_i] in one product (verification)."""
        template, blocks = _verification_layout(self.n)
        out = template.copy()
        out[3:6] = self.moment_rows
        out.reshape(-1)[blocks] = self.axes.reshape(-1)
        out.setflags(write=False)
        return out

    @_cached_property
    def centroid_wrench(self) -> NDArray[np.float64]:
        """The load wrench with its moment about the centroid (6,)."""
        assert self.wrench is not None
        f0, f1, f2, m0, m1, m2 = self.wrench.tolist()
        c0, c1, c2 = self.centroid.tolist()
        return np.array([f0, f1, f2, m0 - (c1 * f2 - c2 * f1), m1 - (c2 * f0 - c0 * f2),
                         m2 - (c0 * f1 - c1 * f0)])

    # ----- construction and I/O -------------------------------------------
    @classmethod
    def trusted(cls, positions: NDArray[np.float64], unit_normals: NDArray[np.float64],
                mus: NDArray[np.float64], wrench: NDArray[np.float64], names: Sequence[str],
                cached: dict[str, Any] | None = None,
                max_normal_forces: NDArray[np.float64] | None = None) -> Stance:
        """A stance from arrays that a :class:`~forcedist.model.stance_batch.StanceBatch`
        validated already: no check, derived arrays taken from ``cached``;
        ``max_normal_forces`` (n,) the normal-force limits, ``inf`` where none.

        The contacts are made only when something asks for them (most solves do not).
        """
        stance = cls.__new__(cls)
        d = stance.__dict__
        limited = max_normal_forces is not None and bool(np.isfinite(max_normal_forces).any())
        d.update(contacts=_LazyContacts(positions, unit_normals, mus, names,
                                        max_normal_forces if limited else None),
                 wrench=wrench, mu=None, body=None, linear_constraints=None,
                 positions=positions, normals=unit_normals, mus=mus, has_limits=limited,
                 max_normal_forces=(max_normal_forces if max_normal_forces is not None
                                    else np.full(len(positions), np.inf)))
        if cached:
            d.update(cached)
        return stance

    @classmethod
    def from_arrays(
        cls,
        positions: ArrayLike,
        normals: ArrayLike,
        mu: float | ArrayLike,
        wrench: ArrayLike,
        names: Sequence[str] | None = None,
    ) -> Stance:
        """Build a stance from (n, 3) positions and normals, mu (scalar or (n,)) and a wrench.

        ``names`` are n contact names (``c0, c1 ...`` when ``None``).

        Raises
        ------
        StanceFormatError
            An argument is not real numbers (text, ``None``, complex numbers, a ragged list)
            or has the wrong shape; ``names`` is not n names.
        StanceError
            A value the stance format refuses (see :class:`Stance`).
        """
        pos = float_array(positions, "positions", "(n, 3)")
        nor = float_array(normals, "normals", "(n, 3)")
        if pos.ndim != 2 or pos.shape[1] != 3 or nor.shape != pos.shape:
            raise StanceFormatError(
                f"positions and normals must both be (n, 3), got {pos.shape} and {nor.shape}"
            )
        n = len(pos)
        names = name_list(names, n) if names is not None else [f"c{i}" for i in range(n)]
        mus = float_array(mu, "mu", f"() or ({n},)")
        wre = float_array(wrench, "wrench", "(6,)")
        if mus.ndim == 0:
            contacts = _array_contacts(names, pos, nor, None)
            return cls(tuple(contacts), wrench=wre, mu=float(mus))
        if mus.shape != (n,):
            raise StanceFormatError(f"mu must be a scalar or ({n},), got {mus.shape}")
        contacts = _array_contacts(names, pos, nor, mus)
        return cls(tuple(contacts), wrench=wre)

    def with_wrench(self, wrench: ArrayLike) -> Stance:
        """A copy with another wrench (and no body block)."""
        return Stance(self.contacts, wrench=float_array(wrench, "wrench", "(6,)"), mu=self.mu,
                      linear_constraints=self.linear_constraints)

    def to_dict(self) -> dict[str, Any]:
        """The stance as the JSON object of the stance format (a body stays a body)."""
        d: dict[str, Any] = {"contacts": [c.to_dict() for c in self.contacts]}
        if self.mu is not None:
            d["mu"] = self.mu
        if self.body is not None:
            d["body"] = self.body.to_dict()
        else:
            assert self.wrench is not None
            d["wrench"] = self.wrench.tolist()
        if self.linear_constraints is not None:
            d["linear_constraints"] = {
                "A": self.linear_constraints.A.tolist(),
                "b": self.linear_constraints.b.tolist(),
            }
        return d

    @classmethod
    def from_dict(cls, data: Any) -> Stance:
        """Read a stance from the JSON object of the stance format; unknown keys are an error."""
        if not isinstance(data, dict):
            raise StanceFormatError("a stance must be a JSON object")
        unknown = set(data) - _STANCE_KEYS
        if unknown:
            raise StanceFormatError(
                f"unknown key(s): {', '.join(sorted(unknown))}; "
                f"valid keys: {', '.join(sorted(_STANCE_KEYS))}"
            )
        if "contacts" not in data or not isinstance(data["contacts"], list):
            raise StanceFormatError("'contacts' must be a list of contact objects")
        if len(data["contacts"]) > MAX_CONTACTS:
            raise StanceError(f"a stance has at most {MAX_CONTACTS} contacts, got "
                              f"{len(data['contacts'])} (docs/stance-format.md, Limits)")
        contacts = []
        for i, c in enumerate(data["contacts"]):
            if not isinstance(c, dict):
                raise StanceFormatError("must be an object", i)
            bad = set(c) - _CONTACT_KEYS
            if bad:
                raise StanceFormatError(
                    f"unknown key(s): {', '.join(sorted(bad))}; "
                    f"valid keys: {', '.join(sorted(_CONTACT_KEYS))}", i
                )
            for key in ("position", "normal"):
                if key not in c:
                    raise StanceFormatError(f"missing {key!r}", i)
            try:
                contacts.append(Contact(
                    contact_name(c["name"]) if "name" in c else f"c{i}",
                    c["position"], c["normal"],
                    c.get("mu"), c.get("max_normal_force"),
                ))
            except StanceError as exn:
                raise type(exn)(str(exn), i) from exn
        body = RigidBody.from_dict(data["body"]) if "body" in data else None
        lc = None
        if "linear_constraints" in data:
            raw = data["linear_constraints"]
            if not isinstance(raw, dict) or set(raw) != {"A", "b"}:
                raise StanceFormatError("linear_constraints must be an object with keys A and b")
            lc = LinearConstraints(raw["A"], raw["b"])
        return cls(tuple(contacts), wrench=data.get("wrench"), mu=data.get("mu"), body=body,
                   linear_constraints=lc)

    @classmethod
    def from_json(cls, source: str | Path) -> Stance:
        """Read a stance file (a path) or a JSON string starting with ``{``.

        A file must be UTF-8 JSON (RFC 8259) of at most
        :data:`~forcedist.model.limits.MAX_FILE_BYTES`: a byte-order mark, another
        encoding, ``NaN``/``Infinity`` and a key given twice in one object are
        refused (:class:`~forcedist.errors.StanceFormatError`), as is a ``source`` that is
        neither a path nor a str (bytes, say: decode them first).
        """
        _check_source(source)
        text = str(source)
        if not text.lstrip().startswith("{"):
            text = read_json_text(source)
        return cls.from_dict(parse_json(text))

    def to_json(self, path: str | Path | None = None, indent: int | None = 2) -> str:
        """The stance as JSON text; written to ``path`` too when given."""
        text = json.dumps(self.to_dict(), indent=indent)
        if path is not None:
            Path(path).write_text(text + "\n")
        return text

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Stance) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash(json.dumps(self.to_dict(), sort_keys=True))


_BOMS = {b"\xef\xbb\xbf": "UTF-8", b"\xff\xfe": "UTF-16", b"\xfe\xff": "UTF-16"}


def _shown(source: str | Path) -> str:
    """A path as messages show it: quoted, control characters escaped, at most 80 characters."""
    text = repr(str(source))
    return text if len(text) <= 80 else text[:60] + "..." + text[-17:]


def _check_source(source: Any) -> None:
    """Refuse a stance file's ``source`` that is neither a str nor a path (os.PathLike)."""
    if isinstance(source, str) or (isinstance(source, os.PathLike)
                                   and isinstance(os.fspath(source), str)):
        return
    hint = ": decode the bytes first" if isinstance(source, (bytes, bytearray)) else ""
    raise StanceFormatError("a stance file must be given as a path or a str (a file name or "
                            f"JSON text), got {type(source).__name__}{hint}")


def read_json_text(source: str | Path) -> str:
    """The text of a stance file: a regular file, at most MAX_FILE_BYTES, UTF-8 without BOM."""
    _check_source(source)
    path = Path(source)
    shown = _shown(source)
    try:
        if not path.is_file():
            reason = "no such file" if not path.exists() else "not a regular file"
            raise StanceFormatError(f"cannot read stance file {shown}: {reason}")
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise StanceFormatError(f"stance file {shown} has {size} bytes, beyond the limit "
                                    f"{MAX_FILE_BYTES} (docs/stance-format.md, Limits)")
        raw = path.read_bytes()
    except OSError as exn:
        raise StanceFormatError(f"cannot read stance file {shown}: {exn.strerror or exn}") from exn
    for bom, encoding in _BOMS.items():
        if raw.startswith(bom):
            raise StanceFormatError(f"stance file {shown} starts with a {encoding} byte-order "
                                    "mark; stance files are UTF-8 JSON without one "
                                    "(RFC 8259): save it as UTF-8")
    if b"\x00" in raw:
        raise StanceFormatError(f"stance file {shown} holds NUL bytes (UTF-16, UTF-32 or "
                                "binary?); stance files are UTF-8 JSON text: save it as UTF-8")
    if not raw.strip():
        raise StanceFormatError(f"stance file {shown} is empty")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exn:
        raise StanceFormatError(f"stance file {shown} is not UTF-8 (byte 0x{raw[exn.start]:02x} "
                                f"at offset {exn.start}); stance files are UTF-8 JSON: "
                                "save it as UTF-8") from exn


def _no_constant(name: str) -> Any:
    raise StanceFormatError(f"{name} is not a JSON number (RFC 8259); stance numbers are finite")


def _float(text: str) -> float:
    x = float(text)
    if not np.isfinite(x):
        raise StanceFormatError(f"number {text} is out of range of a double")
    return x


def _int(text: str) -> int:
    if len(text.lstrip("-")) > 20:
        raise StanceFormatError(f"integer {text[:12]}... ({len(text)} digits) is out of range")
    return int(text)


def _object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    d: dict[str, Any] = {}
    for key, value in pairs:
        if key in d:
            raise StanceFormatError(f"key {key!r} is given twice in one object; "
                                    "give each key once")
        d[key] = value
    return d


def parse_json(text: str) -> Any:
    """Strict JSON (RFC 8259): no NaN or Infinity, no repeated keys, no huge integers."""
    try:
        return json.loads(text, parse_constant=_no_constant, parse_float=_float,
                          parse_int=_int, object_pairs_hook=_object)
    except json.JSONDecodeError as exn:
        raise StanceFormatError(f"malformed JSON: {exn}") from exn
    except RecursionError as exn:
        raise StanceFormatError("malformed JSON: nested too deeply") from exn
