"""Contacts and stances, and the stance file format of ``shared/stance-format.md``.

A :class:`Stance` is one instant of a legged vehicle or a grasp: the contacts
and the load wrench (f, m) that the contact forces must sum to, in one world
frame, SI units.  Both classes are frozen dataclasses that validate on
creation, so a stance that exists is a valid one.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from forcedist.errors import StanceError, StanceFormatError
from forcedist.model.body import RigidBody
from forcedist.model.frames import foot_axes

#: Two contacts closer than this fraction of the stance size (or 1e-9 m) coincide.
COINCIDENT_TOL = 1e-9

_CONTACT_KEYS = {"name", "position", "normal", "mu", "max_normal_force"}
_STANCE_KEYS = {"contacts", "mu", "wrench", "body", "linear_constraints"}


def _array(value: Any, shape: tuple[int, ...], what: str, contact: int | None = None
           ) -> NDArray[np.float64]:
    try:
        if np.asarray(value).dtype.kind not in "fiub":
            raise TypeError("not numbers")
        a = np.array(value, dtype=float)
    except (TypeError, ValueError) as exn:
        raise StanceFormatError(f"{what} must be numbers of shape {shape}", contact) from exn
    if a.shape != shape:
        raise StanceFormatError(f"{what} must have shape {shape}, got {a.shape}", contact)
    if not np.all(np.isfinite(a)):
        raise StanceError(f"{what} has non-finite values", contact)
    a.setflags(write=False)
    return a


def _positive(value: Any, what: str, contact: int | None) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError) as exn:
        raise StanceFormatError(f"{what} must be a number, got {value!r}", contact) from exn
    if not np.isfinite(x) or x <= 0:
        raise StanceError(f"{what} must be positive and finite, got {value!r}", contact)
    return x


@dataclass(frozen=True, eq=False)
class Contact:
    """A point contact with Coulomb friction.

    Attributes
    ----------
    name
        Label (a leg or finger name).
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
        object.__setattr__(self, "name", str(self.name))
        object.__setattr__(self, "position", _array(self.position, (3,), "position"))
        object.__setattr__(self, "normal", _array(self.normal, (3,), "normal"))
        if np.linalg.norm(self.normal) < 1e-12:
            raise StanceError("normal is zero; give the outward terrain normal")
        if self.mu is not None:
            object.__setattr__(self, "mu", _positive(self.mu, "mu", None))
        if self.max_normal_force is not None:
            object.__setattr__(
                self, "max_normal_force", _positive(self.max_normal_force, "max_normal_force", None)
            )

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
        try:
            A = np.array(self.A, dtype=float, ndmin=2)
            b = np.array(self.b, dtype=float, ndmin=1)
        except (TypeError, ValueError) as exn:
            raise StanceFormatError("linear_constraints A and b must be numbers") from exn
        if A.ndim != 2 or b.ndim != 1 or A.shape[0] != b.shape[0]:
            raise StanceFormatError(
                f"linear_constraints: A must be (k, 3n) and b (k,), got {A.shape} and {b.shape}"
            )
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b))):
            raise StanceError("linear_constraints have non-finite values")
        A.setflags(write=False)
        b.setflags(write=False)
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "b", b)

    def violation(self, forces: ArrayLike) -> float:
        """Largest violation max(A q - b, 0) in the rows' units (N for force rows)."""
        q = np.asarray(forces, dtype=float).reshape(-1)
        return float(max(0.0, np.max(self.A @ q - self.b, initial=0.0)))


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
        contacts = tuple(self.contacts)
        object.__setattr__(self, "contacts", contacts)
        if len(contacts) < 2:
            raise StanceError(f"a stance needs at least 2 contacts, got {len(contacts)}")
        if self.mu is not None:
            object.__setattr__(self, "mu", _positive(self.mu, "mu", None))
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
            object.__setattr__(self, "wrench", self.body.wrench())
        wrench = _array(self.wrench, (6,), "wrench")
        object.__setattr__(self, "wrench", wrench)
        pos = np.array([c.position for c in contacts])
        pos.setflags(write=False)
        self.__dict__["positions"] = pos  # the cached property, computed here anyway
        tol = COINCIDENT_TOL * max(1.0, float(np.ptp(pos, axis=0).max()))
        for i in range(len(contacts)):
            d = np.linalg.norm(pos[i + 1 :] - pos[i], axis=1)
            if d.size and d.min() < tol:
                j = i + 1 + int(np.argmin(d))
                raise StanceError(f"coincides with contact {j} ({contacts[j].name})", i)
        lc = self.linear_constraints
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

    @cached_property
    def positions(self) -> NDArray[np.float64]:
        """Contact positions, shape (n, 3)."""
        return np.array([c.position for c in self.contacts])

    @cached_property
    def normals(self) -> NDArray[np.float64]:
        """Unit normals, shape (n, 3)."""
        raw = np.array([c.normal for c in self.contacts])
        out = raw / np.sqrt(np.einsum("ij,ij->i", raw, raw))[:, None]
        out.setflags(write=False)
        return out

    @cached_property
    def mus(self) -> NDArray[np.float64]:
        """Friction coefficient of each contact, shape (n,)."""
        return np.array([c.mu if c.mu is not None else self.mu for c in self.contacts])

    @cached_property
    def max_normal_forces(self) -> NDArray[np.float64]:
        """Per-contact normal-force limits (N), ``inf`` where none, shape (n,)."""
        return np.array(
            [np.inf if c.max_normal_force is None else c.max_normal_force for c in self.contacts]
        )

    @cached_property
    def has_limits(self) -> bool:
        """True when some contact has a ``max_normal_force``."""
        return bool(np.isfinite(self.max_normal_forces).any())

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

    @cached_property
    def centroid(self) -> NDArray[np.float64]:
        """Centroid of the contact positions."""
        return self.positions.sum(axis=0) / self.n

    @cached_property
    def size(self) -> float:
        """Length scale: the largest distance of a contact from the centroid (m)."""
        arms = self.arms
        return math.sqrt(float(np.einsum("ij,ij->i", arms, arms).max()))

    @property
    def load(self) -> float:
        """Magnitude |f| of the force part of the wrench (N)."""
        fx, fy, fz = self.force.tolist()
        return math.sqrt(fx * fx + fy * fy + fz * fz)

    @cached_property
    def load_scale(self) -> float:
        """|f|, or the moment over the stance size when the force part is zero (N)."""
        f = self.load
        if f > 0:
            return f
        return max(float(np.linalg.norm(self.moment)) / max(self.size, 1e-12), 1e-12)

    @cached_property
    def axes(self) -> NDArray[np.float64]:
        """Foot-frame axes (n, 3, 3): ``axes[i]`` rows are frame i's x, y, z (R_Ci^E.T)."""
        a = foot_axes(self.normals)
        a.setflags(write=False)
        return a

    @cached_property
    def arms(self) -> NDArray[np.float64]:
        """Contact positions relative to the centroid (n, 3), m."""
        return self.positions - self.centroid

    @cached_property
    def moment_rows(self) -> NDArray[np.float64]:
        """The moment rows of the grasp matrix about the centroid (3, 3n): [R_1 ... R_n].

        ``moment_rows @ q`` is the moment of the stacked forces q about the
        centroid (equation (3) with the origin moved to the centroid).
        """
        x, y, z = self.arms.T
        rows = np.zeros((3, self.n, 3))
        rows[0, :, 1], rows[0, :, 2] = -z, y
        rows[1, :, 0], rows[1, :, 2] = z, -x
        rows[2, :, 0], rows[2, :, 1] = -y, x
        out = rows.reshape(3, 3 * self.n)
        out.setflags(write=False)
        return out

    @cached_property
    def centroid_wrench(self) -> NDArray[np.float64]:
        """The load wrench with its moment about the centroid (6,)."""
        assert self.wrench is not None
        f = self.wrench[:3]
        c = self.centroid
        m = self.wrench[3:] - np.array([c[1] * f[2] - c[2] * f[1], c[2] * f[0] - c[0] * f[2],
                                        c[0] * f[1] - c[1] * f[0]])
        return np.concatenate([f, m])

    # ----- construction and I/O -------------------------------------------
    @classmethod
    def from_arrays(
        cls,
        positions: ArrayLike,
        normals: ArrayLike,
        mu: float | ArrayLike,
        wrench: ArrayLike,
        names: Sequence[str] | None = None,
    ) -> Stance:
        """Build a stance from (n, 3) positions and normals, mu (scalar or (n,)) and a wrench."""
        pos = np.asarray(positions, dtype=float)
        nor = np.asarray(normals, dtype=float)
        if pos.ndim != 2 or pos.shape[1] != 3 or nor.shape != pos.shape:
            raise StanceFormatError(
                f"positions and normals must both be (n, 3), got {pos.shape} and {nor.shape}"
            )
        names = list(names) if names is not None else [f"c{i}" for i in range(len(pos))]
        if np.ndim(mu) == 0:
            contacts = [Contact(nm, p, q) for nm, p, q in zip(names, pos, nor, strict=True)]
            return cls(tuple(contacts), wrench=np.asarray(wrench, dtype=float),
                       mu=float(np.asarray(mu)))
        mus = np.asarray(mu, dtype=float)
        if mus.shape != (len(pos),):
            raise StanceFormatError(f"mu must be a scalar or ({len(pos)},), got {mus.shape}")
        contacts = [
            Contact(nm, p, q, float(m)) for nm, p, q, m in zip(names, pos, nor, mus, strict=True)
        ]
        return cls(tuple(contacts), wrench=np.asarray(wrench, dtype=float))

    def with_wrench(self, wrench: ArrayLike) -> Stance:
        """A copy with another wrench (and no body block)."""
        return Stance(self.contacts, wrench=np.asarray(wrench, dtype=float), mu=self.mu,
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
                    c.get("name", f"c{i}"), c["position"], c["normal"],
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
        """Read a stance file (a path) or a JSON string starting with ``{``."""
        text = str(source)
        if not text.lstrip().startswith("{"):
            try:
                text = Path(source).read_text()
            except OSError as exn:
                raise StanceFormatError(f"cannot read stance file {source}: {exn}") from exn
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exn:
            raise StanceFormatError(f"malformed JSON: {exn}") from exn
        return cls.from_dict(data)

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
