"""The plane the CoM moves on, and the body's load as an affine function of the CoM.

Equation (1) of Kumar & Waldron (1990) gives the load of a body in motion:
the force R = m (a + g ẑ) and, about the CoM, M_c = I α + ω × (I ω)
(:mod:`forcedist.model.body`).  Neither depends on where the CoM is; the
moment about the world origin does, affinely: M = M_c + c × R.  A support
region moves c over a plane and keeps R and M_c (the motion is the same, only
the mass distribution's centre moves), so the contact forces must balance
(R, M_c + c × R) for each c of the region.
"""

from __future__ import annotations

import numbers
import reprlib
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from forcedist.errors import GeometryError, NoBodyError, OptionError
from forcedist.model.stance import Stance

#: |n·R| / |R| below this: the load's force lies in the plane (no region to speak of).
IN_PLANE_TOL = 1e-6


@dataclass(frozen=True, eq=False)
class Plane:
    """A plane of CoM positions with in-plane coordinates (m).

    A world point p of the plane has coordinates u = axes @ (p - origin); a
    horizontal plane uses the world x and y, so its coordinates are (x, y).

    Attributes
    ----------
    origin
        The world point (3,) of coordinates (0, 0).
    axes
        (2, 3) orthonormal in-plane axes (world).
    normal
        Unit normal (3,), axes[0] × axes[1].
    """

    origin: NDArray[np.float64]
    axes: NDArray[np.float64]
    normal: NDArray[np.float64]

    @classmethod
    def horizontal(cls, height: float) -> Plane:
        """The plane z = ``height`` with coordinates (x, y)."""
        return cls(np.array([0.0, 0.0, float(height)]), np.eye(3)[:2].copy(), np.eye(3)[2].copy())

    @classmethod
    def through(cls, normal: ArrayLike, offset: float) -> Plane:
        """The plane n·p = ``offset`` (n normalised); its first axis is x̂ (or ŷ) projected on it."""
        n = _normal(normal)
        seed = np.eye(3)[0] if abs(n[0]) < 0.9 else np.eye(3)[1]
        u = seed - (seed @ n) * n
        u /= np.linalg.norm(u)
        return cls(offset * n, np.vstack([u, np.cross(n, u)]), n)

    @classmethod
    def of(cls, plane: Any, height: float | None, com: NDArray[np.float64]) -> Plane:
        """The plane of :func:`~forcedist.regions.support_region`'s ``plane`` and ``height``."""
        if isinstance(plane, str):
            if plane != "horizontal":
                raise OptionError(f"plane must be 'horizontal' or a normal vector, got {plane!r}")
            return cls.horizontal(float(com[2]) if height is None else _finite(height))
        normal = cls.through(plane, 0.0).normal  # validates and normalises
        return cls.through(normal, float(normal @ com) if height is None else _finite(height))

    def coordinates(self, points: ArrayLike) -> NDArray[np.float64]:
        """In-plane coordinates (k, 2) of world points (k, 3), projected along the normal.

        Points given with two coordinates are returned as they are.
        """
        p = np.asarray(points, dtype=float)
        if p.shape[-1] == 2:
            return p.reshape(-1, 2)
        return np.asarray((p.reshape(-1, 3) - self.origin) @ self.axes.T, dtype=float)

    def world(self, coordinates: ArrayLike) -> NDArray[np.float64]:
        """World points (k, 3) of in-plane coordinates (k, 2)."""
        u = np.asarray(coordinates, dtype=float).reshape(-1, 2)
        return np.asarray(self.origin + u @ self.axes, dtype=float)

    @property
    def horizontal_plane(self) -> bool:
        """True for a plane z = const with coordinates (x, y)."""
        return bool(np.array_equal(self.axes, np.eye(3)[:2]))

    def to_dict(self) -> dict[str, Any]:
        return {"origin": self.origin.tolist(), "axes": self.axes.tolist(),
                "normal": self.normal.tolist()}


def shown(value: Any) -> str:
    """``repr(value)`` cut short (a few items, some 80 characters), for error messages."""
    return _REPR.repr(value)


_REPR = reprlib.Repr()
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = 6
_REPR.maxstring = _REPR.maxother = 80


def _normal(value: Any) -> NDArray[np.float64]:
    """A plane's unit normal from ``value``: three finite numbers, not all zero.

    Raises
    ------
    OptionError
        Quoting ``value`` as given: not three numbers (a mapping, text, booleans,
        another shape), not finite, or of length below 1e-12.
    """
    bad = (f"plane must be 'horizontal' or a non-zero normal vector (3,) of finite "
           f"numbers, got {shown(value)}")
    try:
        kind = np.asarray(value).dtype.kind
        n = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exn:
        raise OptionError(bad) from exn
    if kind not in "iufO" or n.shape != (3,) or not np.all(np.isfinite(n)):
        raise OptionError(bad)
    with np.errstate(over="ignore"):
        norm = np.linalg.norm(n)
    if not np.isfinite(norm):  # components near the largest float: scaled first
        n = n / np.abs(n).max()
        norm = np.linalg.norm(n)
    if norm < 1e-12:
        raise OptionError(bad)
    return np.asarray(n / norm, dtype=float)


def _finite(value: Any) -> float:
    """A plane's height (m): a finite real number, not a boolean or text."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise OptionError(f"height must be a number (m), got {value!r}")
    x = float(value)
    if not np.isfinite(x):
        raise OptionError(f"height must be finite, got {value!r}")
    return x


@dataclass(frozen=True)
class Load:
    """The body's load split as equation (1) gives it: R, M_c and the CoM.

    Attributes
    ----------
    force
        R (N, world), shape (3,).
    moment_com
        M_c (N m, world) about the CoM, shape (3,).
    com
        The stance's CoM (m, world), shape (3,).
    """

    force: NDArray[np.float64]
    moment_com: NDArray[np.float64]
    com: NDArray[np.float64]

    @classmethod
    def of(cls, stance: Stance) -> Load:
        """The load of a stance with a ``body`` block (:class:`NoBodyError` without one)."""
        if stance.body is None:
            raise NoBodyError()
        com = np.asarray(stance.body.com, dtype=float)
        force = np.asarray(stance.force, dtype=float)
        return cls(force, np.asarray(stance.moment, dtype=float) - np.cross(com, force), com)

    def check(self, plane: Plane) -> None:
        """A :class:`GeometryError` when the CoM's position on ``plane`` cannot change the moment.

        With R = 0, or R in the plane, moving the CoM along R changes nothing:
        the region would be a union of lines (empty or unbounded), not a polygon.
        """
        norm = float(np.linalg.norm(self.force))
        if norm == 0.0:
            raise GeometryError("the load has no force part (free fall): the CoM's position "
                                "changes no moment, so there is no support region")
        if abs(float(plane.normal @ self.force)) < IN_PLANE_TOL * norm:
            raise GeometryError("the load's force lies in the region's plane: moving the CoM "
                                "along it changes nothing; choose a plane across the load "
                                "(the default is horizontal)")
