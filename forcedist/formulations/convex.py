"""The shared cvxpy problem of the optimisation formulations: variables and stance parameters.

Every optimisation formulation compiles against the same :class:`StanceProblem`:
one stacked force variable q = (F_1, ..., F_n) and cvxpy Parameters for the
stance data, declared once per :class:`Structure` (number of contacts,
friction model, which contacts have a normal-force limit, how many linear
constraint rows).  A stance only sets parameter values, so cvxpy's DPP
compiles the problem once and re-solves cheaply.  No parameter ever
multiplies another: the derived matrices (the friction rows C R_i^T of
equation (10) in world axes, the foot frames R_i^T, the cone's mu_i n_i) are
parameters themselves.

The problem is nondimensional (:class:`Scaling`): forces are divided by the
load |f| and lengths by the stance size, about the contacts' centroid, so
that solver tolerances mean the same at 2.5 kg and at 3,175 kg.

A stance's parameter values go into a plain dict (:attr:`StanceProblem.values`),
computed from the stance's cached arrays in a few vectorised operations; a
:class:`~forcedist.formulations.program.Program` then feeds them to the native
path or to the cvxpy parameters.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

import forcedist.kernel as kernel
from forcedist.errors import OptionError
from forcedist.model.friction import Cone, FrictionModel, Polyhedral
from forcedist.model.stance import Stance
from forcedist.model.stance_batch import StanceBatch
from forcedist.records import quick_init


@quick_init
@dataclass(frozen=True)
class Scaling:
    """Units of the nondimensional problem: q_solver = F / force, r_solver = (r - origin) / length.

    Attributes
    ----------
    force
        Force unit (N): the load |f| (:func:`forcedist.model.metrics.load_scale`).
    length
        Length unit (m): the stance size.
    origin
        The contacts' centroid (world, m), about which moments are taken.
    """

    force: float
    length: float
    origin: NDArray[np.float64]

    @classmethod
    def of(cls, stance: Stance) -> Scaling:
        return cls(stance.load_scale, max(stance.size, 1e-12), stance.centroid)

    def to_dict(self) -> dict[str, object]:
        """The scale factors as kept in ``Result.extras["scale"]``."""
        return {"force_N": self.force, "length_m": self.length, "origin_m": self.origin.tolist()}


@dataclass(frozen=True)
class Structure:
    """What fixes the shape of the cvxpy problem (the cache key, with the formulation's options).

    Attributes
    ----------
    n
        Number of contacts.
    friction
        The friction model (its name is the key).
    limited
        Indices of the contacts that have a ``max_normal_force``.
    n_linear
        Number of rows of the stance's ``linear_constraints``.
    """

    n: int
    friction: FrictionModel
    limited: tuple[int, ...]
    n_linear: int

    @classmethod
    def of(cls, stance: Stance, friction: FrictionModel) -> Structure:
        if not isinstance(friction, Polyhedral | Cone):
            raise OptionError(
                f"friction model {friction.name!r} is neither polyhedral nor the cone; "
                "the optimisation formulations take pyramid, polyhedral-K[-outer] or cone"
            )
        lc = stance.linear_constraints
        return cls(stance.n, friction, stance.limited, 0 if lc is None else int(lc.A.shape[0]))

    @property
    def key(self) -> tuple[object, ...]:
        return (self.n, self.friction.name, self.limited, self.n_linear)


def _unit_rows(A: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    norms = np.linalg.norm(A, axis=1)
    norms = np.where(norms > 0, norms, 1.0)
    return A / norms[:, None], norms


class StanceProblem:
    """Variables, parameters and the constraints every formulation shares.

    The constraints are, in solver units: equilibrium G q = w (equation (3),
    moments about the centroid); friction, C_i R_i^T F_i <= 0 with unit rows
    (equation (10), the pyramid and its k-facet generalisations) or
    ||T_i F_i|| <= mu_i n_i·F_i (the cone of Table 1); normal-force limits
    n_i·F_i <= max_normal_force_i; linear constraints A q <= b with unit rows.
    Per-contact data are stacked in a few parameters (row blocks).

    Attributes
    ----------
    values
        Parameter id -> value for the current stance (:meth:`set_stance`, and the
        formulation's own parameters through :meth:`assign`).
    """

    def __init__(self, structure: Structure) -> None:
        self.structure = s = structure
        n = s.n
        self.q = cp.Variable(3 * n, name="q")
        #: Moment rows of G (3, 3n): the force rows are constant identity blocks.
        self.G = cp.Parameter((3, 3 * n), name="G_moment")
        self.w = cp.Parameter(6, name="w")
        #: R_i^T stacked: rows 3i..3i+2 are contact i's foot axes x, y, z (world).
        self.frames = cp.Parameter((3 * n, 3), name="R")
        self.k = s.friction.facets if isinstance(s.friction, Polyhedral) else 0
        self.directions = (s.friction.directions if isinstance(s.friction, Polyhedral)
                           else np.zeros((0, 2)))
        #: Unit friction rows C_i R_i^T stacked (k rows a contact), or mu_i n_i (cone).
        self.rows = cp.Parameter((self.k * n, 3), name="C") if self.k else None
        self.mu_normal = None if self.k else cp.Parameter((n, 3), name="mun")
        #: sqrt(1 + mu_i^2): the cone's margin is the Euclidean distance to its surface.
        self.cone_root = None if self.k else cp.Parameter(n, name="root")
        m = len(s.limited)
        self.limit_normals = cp.Parameter((m, 3), name="n_lim") if m else None
        self.limit_values = cp.Parameter(m, name="fmax") if m else None
        self.A = cp.Parameter((s.n_linear, 3 * n), name="A") if s.n_linear else None
        self.b = cp.Parameter(s.n_linear, name="b") if s.n_linear else None
        self.R_T = np.zeros((n, 3, 3))
        self.values: dict[int, Any] = {}
        #: The compiled kernel's output arrays (:meth:`_kernel_values`, made at its first
        #: call and written again for each stance) with its two constant arguments.
        self._kept: tuple[Any, ...] | None = None
        force_rows = np.tile(np.eye(3), n)
        self.equilibrium = cp.hstack([force_rows @ self.q, self.G @ self.q]) == self.w
        self.limits: list[cp.Constraint] = []
        if self.limit_normals is not None and self.limit_values is not None:
            normal = cp.hstack([self.limit_normals[j, :] @ self.force(i)
                                for j, i in enumerate(s.limited)])
            self.limits.append(normal <= self.limit_values)
        if self.A is not None:
            self.limits.append(self.A @ self.q <= self.b)

    @property
    def n(self) -> int:
        return self.structure.n

    def assign(self, param: cp.Parameter, value: Any) -> None:
        """Set a formulation parameter's value for the current stance."""
        self.values[param.id] = value

    @property
    def linear(self) -> bool:
        """True for polyhedral friction (LP-representable constraints)."""
        return self.k > 0

    def force(self, i: int) -> cp.Expression:
        """Force of contact i (world axes, solver units)."""
        return self.q[3 * i : 3 * i + 3]

    def frame(self, i: int) -> cp.Expression:
        """R_Ci^E.T of contact i (a parameter block)."""
        return self.frames[3 * i : 3 * i + 3, :]

    def tangent(self, i: int) -> cp.Expression:
        """The foot frame's x and y axes of contact i (2, 3)."""
        return self.frames[3 * i : 3 * i + 2, :]

    def zeta(self, i: int) -> cp.Expression:
        """Foot-frame components ζ_i = R_Ci^E.T F_i (section 5)."""
        return self.frame(i) @ self.force(i)

    def friction(self, margin: cp.Expression | None = None) -> list[cp.Constraint]:
        """Friction constraints, each side kept ``margin`` (solver units) inside when given.

        Polyhedral: C_i R_i^T F_i + margin <= 0 with unit rows, so the margin is
        the Euclidean distance from each side plane (method (d)).  Cone:
        (mu_i F_n - ||F_t||) / sqrt(1 + mu_i^2) >= margin, the Euclidean distance
        from the cone's surface.
        """
        out: list[cp.Constraint] = []
        if self.rows is not None:
            k = self.k
            lhs = cp.hstack([self.rows[k * i : k * (i + 1), :] @ self.force(i)
                             for i in range(self.n)])
            out.append(lhs <= 0 if margin is None else lhs + margin <= 0)
            return out
        assert self.mu_normal is not None and self.cone_root is not None
        for i in range(self.n):
            f = self.force(i)
            normal = self.mu_normal[i, :] @ f
            if margin is not None:
                normal = normal - self.cone_root[i] * margin
            out.append(cp.SOC(normal, self.tangent(i) @ f))
        return out

    def constraints(self, margin: cp.Expression | None = None) -> list[cp.Constraint]:
        """Equilibrium, friction and the stance's limits."""
        return [self.equilibrium, *self.friction(margin), *self.limits]

    def set_stance(self, stance: Stance, scale: Scaling) -> None:
        """Compute every shared parameter's value from ``stance`` in the units of ``scale``."""
        s = self.structure
        if stance.n != s.n:
            raise OptionError(f"problem built for {s.n} contacts, stance has {stance.n}")
        F, L = scale.force, scale.length
        values = self.values
        if kernel.compiled is not None and self._kernel_values(stance, F, L):
            return
        # moment rows of G about the centroid (equation (3)), lengths over L
        values[self.G.id] = stance.moment_rows / L
        # the same divisions as on arrays, on six Python floats (cheaper than four ufuncs)
        w0, w1, w2, w3, w4, w5 = stance.centroid_wrench.tolist()
        FL = F * L
        values[self.w.id] = np.array([w0 / F, w1 / F, w2 / F, w3 / FL, w4 / FL, w5 / FL])
        self.R_T = R_T = stance.axes
        values[self.frames.id] = R_T.reshape(3 * s.n, 3)
        mus = stance.mus
        if self.rows is not None:
            assert isinstance(s.friction, Polyhedral)
            mu = s.friction.coefficient(mus)
            values[self.rows.id] = self._friction_rows(R_T, stance.normals, mu)
        else:
            assert self.mu_normal is not None and self.cone_root is not None
            values[self.mu_normal.id] = mus[:, None] * stance.normals
            values[self.cone_root.id] = np.sqrt(1.0 + mus * mus)
        self._set_limits(stance, F)

    def _set_limits(self, stance: Stance, F: float) -> None:
        """The normal-force limits' and linear constraints' values (:meth:`set_stance`)."""
        s, values = self.structure, self.values
        if self.limit_values is not None and self.limit_normals is not None:
            values[self.limit_normals.id] = stance.normals[list(s.limited)]
            values[self.limit_values.id] = stance.max_normal_forces[list(s.limited)] / F
        if self.A is not None and self.b is not None:
            lc = stance.linear_constraints
            assert lc is not None
            A, norms = _unit_rows(np.asarray(lc.A))
            values[self.A.id] = A
            values[self.b.id] = np.asarray(lc.b) / (norms * F)

    def _kernel_values(self, stance: Stance, F: float, L: float) -> bool:
        """:meth:`set_stance`'s values by the compiled kernel (:mod:`forcedist.kernel`; the
        same operations in the same order, into this problem's kept arrays); False where it
        cannot (an array it cannot read), and nothing is set."""
        compiled = kernel.compiled
        assert compiled is not None
        s = self.structure
        n = s.n
        polyhedral = self.rows is not None
        kept = self._kept
        if kept is None:
            kept = self._kept = (np.empty((3, 3 * n)), np.empty(6),
                                 np.empty((self.k * n, 3) if polyhedral else (n, 3)),
                                 None if polyhedral else np.empty(n),
                                 self.directions if polyhedral else None,
                                 s.friction.scale if isinstance(s.friction, Polyhedral) else 1.0)
        G, w, a, b, directions, mu_scale = kept
        R_T = stance.axes
        try:
            compiled.stance_values(G, w, a, b, stance.moment_rows, L, stance.centroid_wrench, F,
                                   directions, R_T, stance.normals, stance.mus, mu_scale)
        except (TypeError, ValueError, BufferError):
            return False
        values = self.values
        values[self.G.id], values[self.w.id] = G, w
        self.R_T = R_T
        values[self.frames.id] = R_T.reshape(3 * n, 3)
        if polyhedral:
            assert self.rows is not None
            values[self.rows.id] = a
        else:
            assert self.mu_normal is not None and self.cone_root is not None and b is not None
            values[self.mu_normal.id], values[self.cone_root.id] = a, b
        self._set_limits(stance, F)
        return True

    def _friction_rows(self, R_T: NDArray[np.float64], normals: NDArray[np.float64],
                       mu: NDArray[np.float64]) -> NDArray[np.float64]:
        """The unit rows [u_j, -mu'] of equation (10) in world axes (n k, 3).

        The foot axes are orthonormal and |u_j| = 1, so every row of contact i has
        norm sqrt(1 + mu_i'^2).  Computed by the compiled kernel where it is built
        (:mod:`forcedist.kernel`; the same operations in the same order), else in numpy.
        """
        compiled = kernel.compiled
        if compiled is not None:
            out = np.empty((self.k * len(mu), 3))
            try:
                compiled.friction_rows(out, self.directions, R_T, normals, mu)
            except (TypeError, ValueError, BufferError):  # an array the kernel cannot read
                pass
            else:
                return out
        rows = np.matmul(self.directions, R_T[:, :2, :])
        rows -= mu[:, None, None] * normals[:, None, :]
        rows /= np.sqrt(1.0 + mu * mu)[:, None, None]
        return rows.reshape(-1, 3)

    def batch_values(self, batch: StanceBatch) -> dict[int, NDArray[np.float64]]:
        """:meth:`set_stance`'s values for every stance of a batch: id -> (N, *shape) arrays.

        The units are each stance's own (:class:`Scaling`: load, size, centroid).
        """
        s = self.structure
        if batch.n != s.n or s.n_linear:
            raise OptionError("a batch needs the structure's contact count and no linear "
                              "constraints")
        limits = batch.max_normal_forces
        pattern = np.zeros(s.n, dtype=bool)
        pattern[list(s.limited)] = True
        if (limits is None and s.limited) or (limits is not None and not (
                np.isfinite(limits) == pattern).all()):
            raise OptionError("a batch's stances must all limit the structure's contacts")
        count = len(batch)
        F, L = batch.load_scale, batch.size
        out: dict[int, NDArray[np.float64]] = {}
        out[self.G.id] = batch.moment_rows / L[:, None, None]
        w = batch.centroid_wrench
        wv = np.empty((count, 6))
        wv[:, :3] = w[:, :3] / F[:, None]
        wv[:, 3:] = w[:, 3:] / (F * L)[:, None]
        out[self.w.id] = wv
        R_T = batch.axes
        out[self.frames.id] = R_T.reshape(count, 3 * s.n, 3)
        mus = batch.mus
        if self.rows is not None:
            assert isinstance(s.friction, Polyhedral)
            mu = np.asarray(s.friction.coefficient(mus), dtype=float)
            # every contact of the batch alike: one call over the (count n) contacts
            rows = self._friction_rows(R_T.reshape(-1, 3, 3), batch.normals.reshape(-1, 3),
                                       mu.reshape(-1))
            out[self.rows.id] = rows.reshape(count, -1, 3)
        else:
            assert self.mu_normal is not None and self.cone_root is not None
            out[self.mu_normal.id] = mus[:, :, None] * batch.normals
            out[self.cone_root.id] = np.sqrt(1.0 + mus * mus)
        if self.limit_values is not None and self.limit_normals is not None:
            assert limits is not None
            out[self.limit_normals.id] = batch.normals[:, list(s.limited)]
            out[self.limit_values.id] = limits[:, list(s.limited)] / F[:, None]
        return out

    def forces_of(self, run: Any, scale: Scaling) -> NDArray[np.float64] | None:
        """The forces (n, 3) of a solve's answer in newtons, world frame, or ``None``."""
        q = run.scaled_value(self.q, scale.force)
        return None if q is None else q.reshape(self.n, 3)

    def limit_multipliers(self, run: Any) -> dict[str, list[float]]:
        """Dual values of the normal limits and linear constraints in a solve (unit rows)."""
        out: dict[str, list[float]] = {}
        s = self.structure
        for con, key in zip(self.limits, (["normal_limits"] if s.limited else [])
                            + (["linear_constraints"] if s.n_linear else []), strict=True):
            dual = run.dual(con)
            if dual is not None:
                out[key] = np.atleast_1d(np.asarray(dual, dtype=float)).tolist()
        return out
