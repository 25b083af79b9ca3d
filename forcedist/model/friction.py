"""Friction models: the paper's pyramid, polyhedral cones and the exact Coulomb cone.

Equation (10) of Kumar & Waldron (1990) replaces the friction cone
||F_t|| <= mu F_n by an inscribed pyramid with mu_eff = mu / sqrt(2) on the
foot-frame components ζ: |ζ_x| <= mu_eff ζ_z, |ζ_y| <= mu_eff ζ_z.  A
polyhedral cone with k facets generalises it: facet j has outward tangent
direction u_j = (cos θ_j, sin θ_j) with θ_j = 2πj/k, and bounds
u_j·ζ_t <= mu' ζ_z with mu' = mu cos(π/k) (inscribed) or mu' = mu
(circumscribed).  With k = 4 and θ_0 = 0 the inscribed cone is exactly the
paper's pyramid: its edges lie at 45° to the foot axes.
"""

from __future__ import annotations

import math
import re
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from forcedist.errors import UnknownFrictionError


class FrictionModel(ABC):
    """A friction model: which contact forces a contact can transmit."""

    name: str

    #: True for the polyhedral models, whose constraints are linear rows.
    linear: bool = True

    @abstractmethod
    def violation(self, zeta: ArrayLike, mu: ArrayLike) -> NDArray[np.float64]:
        """How far each force lies outside its friction set (N, 0 when inside).

        Parameters
        ----------
        zeta
            Foot-frame force components, shape (n, 3) (z along the normal).
        mu
            Friction coefficients, shape (n,) or scalar.
        """

    @abstractmethod
    def ratio(self, zeta: ArrayLike) -> NDArray[np.float64]:
        """The tangential-to-normal measure this model bounds by its coefficient (n,).

        Infinite where the normal component is not positive.
        """

    @abstractmethod
    def coefficient(self, mu: ArrayLike) -> NDArray[np.float64]:
        """The bound that :meth:`ratio` must respect for friction coefficient mu."""

    @property
    def kernel_form(self) -> tuple[int, float, NDArray[np.float64]] | None:
        """How the compiled verification (:mod:`forcedist.kernel`) checks this model:
        (kind, mu'/mu, unit tangent directions (k, 2)), or ``None`` when it cannot (a
        model of the user's own: verified in numpy)."""
        return None

    def largest_violation(self, zeta: Sequence[float], mus: Sequence[float]) -> float:
        """max over contacts of :meth:`violation`, from flat foot-frame components
        (ζ_1x, ζ_1y, ζ_1z, ζ_2x, ...) and per-contact coefficients as Python floats:
        the verification of a few contacts, where numpy's per-call cost dominates."""
        z = np.asarray(zeta, dtype=float).reshape(-1, 3)
        return float(self.violation(z, np.asarray(mus, dtype=float)).max(initial=0.0))

    def satisfied(self, zeta: ArrayLike, mu: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
        """Per contact: is the force inside the friction set (within ``tol`` newtons)?"""
        return self.violation(zeta, mu) <= tol

    def __repr__(self) -> str:
        return f"<friction {self.name}>"


#: The directions argument of a kernel form that has none.
_NO_DIRECTIONS = np.zeros((0, 2))
_NO_DIRECTIONS.setflags(write=False)
#: The cone's kernel form (kind 1).
_CONE_FORM = (1, 1.0, _NO_DIRECTIONS)


def _check_lengths(zeta: Sequence[float], mus: Sequence[float]) -> None:
    """:meth:`FrictionModel.largest_violation`'s arguments: three components per coefficient."""
    if len(zeta) != 3 * len(mus):
        raise ValueError(f"{len(zeta)} foot-frame components for {len(mus)} friction "
                         "coefficients; give three per contact")


@dataclass(frozen=True, repr=False)
class Polyhedral(FrictionModel):
    """A k-facet polyhedral friction cone, inscribed in or circumscribing the Coulomb cone.

    Parameters
    ----------
    facets
        Number of facets k >= 3.
    outer
        Circumscribed (``True``) or inscribed (``False``, conservative).
    """

    facets: int
    outer: bool = False

    def __post_init__(self) -> None:
        if self.facets < 3:
            raise ValueError("a polyhedral friction cone needs at least 3 facets")

    @cached_property
    def name(self) -> str:  # type: ignore[override]
        if self.facets == 4 and not self.outer:
            return "pyramid"
        return f"polyhedral-{self.facets}" + ("-outer" if self.outer else "")

    @cached_property
    def directions(self) -> NDArray[np.float64]:
        """Outward tangent directions u_j of the facets, shape (k, 2)."""
        theta = 2 * np.pi * np.arange(self.facets) / self.facets
        out = np.column_stack([np.cos(theta), np.sin(theta)])
        out.setflags(write=False)
        return out

    @cached_property
    def scale(self) -> float:
        """mu' / mu: cos(π/k) inscribed, 1 circumscribed (1/sqrt 2 for the pyramid)."""
        return 1.0 if self.outer else float(np.cos(np.pi / self.facets))

    def coefficient(self, mu: ArrayLike) -> NDArray[np.float64]:
        return self.scale * np.asarray(mu, dtype=float)

    @cached_property
    def kernel_form(self) -> tuple[int, float, NDArray[np.float64]] | None:  # type: ignore[override]
        if self.facets == 4 and not self.outer:  # kind 0: the pyramid's max(|x|, |y|)
            return 0, self.scale, _NO_DIRECTIONS
        return 2, self.scale, self.directions

    def rows(self, mu: float) -> NDArray[np.float64]:
        """Foot-frame constraint rows C (k, 3) with C ζ <= 0: [u_j, -mu'] (equation (10))."""
        u = self.directions
        return np.column_stack([u, np.full(len(u), -self.scale * mu)])

    def ratio(self, zeta: ArrayLike) -> NDArray[np.float64]:
        z = np.asarray(zeta, dtype=float)
        tangential = (z[:, :2] @ self.directions.T).max(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(z[:, 2] > 0, np.maximum(tangential, 0.0) / z[:, 2], np.inf)
        return r

    def largest_violation(self, zeta: Sequence[float], mus: Sequence[float]) -> float:
        if self.facets != 4 or self.outer:
            return super().largest_violation(zeta, mus)
        # :meth:`violation`'s operations on Python floats; the distance only for a force
        # outside its pyramid (inside, it is not above the 0 that the result starts at)
        _check_lengths(zeta, mus)
        worst, scale, k = 0.0, self.scale, 0
        for mu in mus:
            x, y = zeta[k], zeta[k + 1]
            if x < 0.0:
                x = -x
            if y < 0.0:
                y = -y
            m = scale * mu
            excess = (x if x >= y else y) - m * zeta[k + 2]
            k += 3
            if excess > 0.0:
                excess /= math.sqrt(1.0 + m * m)
                if excess > worst:
                    worst = excess
        return worst

    def violation(self, zeta: ArrayLike, mu: ArrayLike) -> NDArray[np.float64]:
        z = np.asarray(zeta, dtype=float)
        m = self.scale * np.asarray(mu, dtype=float)
        # distance beyond each facet: (u_j·ζ_t - mu' ζ_z) / |(u_j, -mu')|, |u_j| = 1;
        # the largest u_j·ζ_t over the facets first (the row's norm is the same for all)
        if self.facets == 4 and not self.outer:  # the pyramid: u_j = ±x, ±y
            tangential = np.maximum(np.abs(z[:, 0]), np.abs(z[:, 1]))
        else:
            tangential = (z[:, :2] @ self.directions.T).max(axis=1)
        out = (tangential - m * z[:, 2]) / np.sqrt(1.0 + m * m)
        return np.maximum(out, 0.0, out=out)


@dataclass(frozen=True, repr=False)
class Cone(FrictionModel):
    """The exact Coulomb cone ||ζ_t|| <= mu ζ_z: a second-order cone (Table 1)."""

    linear = False

    @property
    def name(self) -> str:  # type: ignore[override]
        return "cone"

    def coefficient(self, mu: ArrayLike) -> NDArray[np.float64]:
        return np.asarray(mu, dtype=float)

    @property
    def kernel_form(self) -> tuple[int, float, NDArray[np.float64]] | None:
        return _CONE_FORM

    def ratio(self, zeta: ArrayLike) -> NDArray[np.float64]:
        z = np.asarray(zeta, dtype=float)
        t = np.linalg.norm(z[:, :2], axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(z[:, 2] > 0, t / z[:, 2], np.inf)

    def largest_violation(self, zeta: Sequence[float], mus: Sequence[float]) -> float:
        _check_lengths(zeta, mus)
        worst, hypot, k = 0.0, math.hypot, 0
        for mu in mus:
            t, n = hypot(zeta[k], zeta[k + 1]), zeta[k + 2]
            k += 3
            if t <= mu * n:
                continue
            dist = hypot(t, n) if mu * t <= -n else (t - mu * n) / math.sqrt(1.0 + mu * mu)
            if dist > worst:
                worst = dist
        return worst

    def violation(self, zeta: ArrayLike, mu: ArrayLike) -> NDArray[np.float64]:
        """Euclidean distance (N) from each force to its cone."""
        z = np.asarray(zeta, dtype=float)
        mus = np.broadcast_to(np.asarray(mu, dtype=float), (len(z),))
        t = np.linalg.norm(z[:, :2], axis=1)
        n = z[:, 2]
        inside = t <= mus * n
        polar = mus * t <= -n
        dist = (t - mus * n) / np.sqrt(1.0 + mus**2)
        return np.where(inside, 0.0, np.where(polar, np.hypot(t, n), dist))


PYRAMID = Polyhedral(4)
CONE = Cone()

_NAME = re.compile(r"^polyhedral-([0-9]+)(-outer)?$")  # (ASCII digits: int() reads others too)
#: Facet counts a polyhedral cone may have (``polyhedral-K``): beyond 64 facets the
#: inscribed cone is within 0.12 % of the exact one; use ``cone`` instead.
MIN_FACETS, MAX_FACETS = 3, 64


def friction_names() -> list[str]:
    """Names (or name patterns) accepted by :func:`get_friction`."""
    return ["cone", "polyhedral-K", "polyhedral-K-outer", "pyramid"]


def get_friction(model: str | FrictionModel | None) -> FrictionModel:
    """A friction model from its name: ``pyramid``, ``cone``, ``polyhedral-K[-outer]``.

    ``None`` gives the paper's pyramid; K runs from 3 to 64
    (:data:`MIN_FACETS`, :data:`MAX_FACETS`).

    Raises
    ------
    UnknownFrictionError
        An unknown name, or K out of range (the message gives the range).
    """
    if model is None:
        return PYRAMID
    if isinstance(model, FrictionModel):
        return model
    if model == "pyramid":
        return PYRAMID
    if model == "cone":
        return CONE
    if not isinstance(model, str):
        raise UnknownFrictionError(repr(model), friction_names())
    m = _NAME.match(model)
    digits = (m.group(1).lstrip("0") or "0") if m else ""
    if m and len(digits) <= 3 and MIN_FACETS <= int(digits) <= MAX_FACETS:
        return Polyhedral(int(digits), outer=bool(m.group(2)))
    exn = UnknownFrictionError(model, friction_names())
    if m:
        exn.args = (f"friction model {model[:40]!r}: polyhedral-K takes K from {MIN_FACETS} "
                    f"to {MAX_FACETS} (use cone for the exact cone)",)
    raise exn
