"""The load wrench of a rigid body in motion: equation (1) of Kumar & Waldron (1990).

The paper writes Euler's equations in body axes, R = d(mv)/dt + ω × mv - p.
In world axes the derivative of the body-frame velocity plus ω × mv is the
inertial acceleration, so the same load is R = m (a + g ẑ) with a the CoM's
inertial acceleration; the ω × mv term is *not* added a second time.  About
the CoM, M_c = I α + ω × (I ω) with I the inertia in world axes; about the
world origin M = M_c + com × R.  The sign is that of the stance format: the
wrench is what the contact forces must sum to.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from forcedist.errors import StanceError, StanceFormatError
from forcedist.model.limits import number, numbers

STANDARD_GRAVITY = 9.80665


def quaternion_matrix(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrix of a unit quaternion ``[w, x, y, z]`` (body to world)."""
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _zeros() -> NDArray[np.float64]:
    return np.zeros(3)


@dataclass(frozen=True, eq=False)
class RigidBody:
    """Mass properties and motion of the vehicle body (the ``body`` block of a stance file).

    Attributes
    ----------
    mass
        kg, > 0.
    com
        Centre of mass in the world frame (m), shape (3,).
    inertia
        Inertia tensor about the CoM in body axes (kg m^2), shape (3, 3), symmetric.
    orientation
        Unit quaternion ``[w, x, y, z]`` from body to world.
    angular_velocity, acceleration, angular_acceleration
        World axes: ω (rad/s), the CoM's inertial acceleration a (m/s^2), α (rad/s^2).
    gravity
        Magnitude g of gravity along -z (m/s^2).
    """

    mass: float
    com: NDArray[np.float64]
    inertia: NDArray[np.float64]
    orientation: NDArray[np.float64] = field(default_factory=lambda: np.array([1.0, 0, 0, 0]))
    angular_velocity: NDArray[np.float64] = field(default_factory=_zeros)
    acceleration: NDArray[np.float64] = field(default_factory=_zeros)
    angular_acceleration: NDArray[np.float64] = field(default_factory=_zeros)
    gravity: float = STANDARD_GRAVITY

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", number(self.mass, "body.mass", "mass"))
        object.__setattr__(self, "gravity",
                           number(self.gravity, "body.gravity", "gravity", positive=False))
        for name, shape, kind in [
            ("com", (3,), "length"),
            ("inertia", (3, 3), "inertia"),
            ("orientation", (4,), None),
            ("angular_velocity", (3,), "rate"),
            ("acceleration", (3,), "rate"),
            ("angular_acceleration", (3,), "rate"),
        ]:
            object.__setattr__(self, name, numbers(getattr(self, name), shape, f"body.{name}",
                                                   kind))
        if not np.allclose(self.inertia, self.inertia.T, rtol=1e-9, atol=1e-12):
            raise StanceError("body.inertia must be symmetric")
        big = float(np.abs(self.orientation).max()) >= 2  # and whose square might overflow
        norm = np.inf if big else float(np.linalg.norm(self.orientation))
        if abs(norm - 1.0) > 1e-6:
            raise StanceError(f"body.orientation must be a unit quaternion, its norm is {norm:g}")

    def wrench(self) -> NDArray[np.float64]:
        """The load wrench ``[f; m]`` about the world origin: equation (1).

        Returns
        -------
        ndarray, shape (6,)
            R = m (a + g ẑ) and M = I α + ω × (I ω) + com × R, world axes (N, N m).
        """
        rot = quaternion_matrix(self.orientation)
        inertia_world = rot @ self.inertia @ rot.T
        force = self.mass * (self.acceleration + np.array([0.0, 0.0, self.gravity]))
        omega = self.angular_velocity
        moment_com = inertia_world @ self.angular_acceleration + np.cross(
            omega, inertia_world @ omega
        )
        return np.concatenate([force, moment_com + np.cross(self.com, force)])

    def to_dict(self) -> dict[str, Any]:
        """The ``body`` block of the stance format, without optional fields at their defaults."""
        d: dict[str, Any] = {
            "mass": self.mass,
            "com": self.com.tolist(),
            "inertia": self.inertia.tolist(),
        }
        if not np.array_equal(self.orientation, [1.0, 0.0, 0.0, 0.0]):
            d["orientation"] = self.orientation.tolist()
        for name in ("angular_velocity", "acceleration", "angular_acceleration"):
            value = getattr(self, name)
            if np.any(value != 0):
                d[name] = value.tolist()
        if self.gravity != STANDARD_GRAVITY:
            d["gravity"] = self.gravity
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RigidBody:
        """Read a ``body`` block; unknown keys are an error."""
        if not isinstance(data, dict):
            raise StanceFormatError("body must be an object")
        known = {
            "mass", "com", "inertia", "orientation", "angular_velocity",
            "acceleration", "angular_acceleration", "gravity",
        }
        unknown = set(data) - known
        if unknown:
            raise StanceFormatError(
                f"unknown key(s) in body: {', '.join(sorted(unknown))}; "
                f"valid keys: {', '.join(sorted(known))}"
            )
        for key in ("mass", "com", "inertia"):
            if key not in data:
                raise StanceFormatError(f"body is missing {key!r}")
        return cls(**data)
