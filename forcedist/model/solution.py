"""The solution of a force distribution problem and forcedist's own check of it.

Every :class:`Solution` that :func:`forcedist.solve` returns has been
verified here: equilibrium residuals, the friction model, normal-force
limits and linear constraints, whatever the method or solver said.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

import forcedist.kernel as kernel
from forcedist.errors import InputError
from forcedist.model.friction import FrictionModel
from forcedist.model.metrics import LOADED_FRACTION
from forcedist.records import quick_init

if TYPE_CHECKING:
    from forcedist.model.stance import Stance

STATUSES = ("optimal", "infeasible", "unbounded", "inaccurate", "error")


@dataclass(frozen=True)
class Tolerances:
    """What "verified" means.

    Attributes
    ----------
    residual
        Largest relative force and moment residual (see :mod:`forcedist.model.metrics`).
    force
        Largest friction, normal-limit or linear-constraint violation, as a
        fraction of the load |f| (so 1e-6 of a 31 kN load is 0.03 N).
    """

    residual: float = 1e-6
    force: float = 1e-6

    def __post_init__(self) -> None:
        for name in ("residual", "force"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating,
                                                                  np.integer)):
                raise InputError(f"Tolerances.{name} must be a number, got {value!r}")
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"Tolerances.{name} must be finite and positive, "
                                 f"got {value!r}")
            object.__setattr__(self, name, float(value))


DEFAULT_TOLERANCES = Tolerances()


def checked_tolerances(tolerances: object) -> Tolerances:
    """``tolerances`` as :func:`forcedist.solve` takes it: a :class:`Tolerances`, or
    ``None`` for the defaults; anything else is an :class:`InputError`."""
    if tolerances is None:
        return DEFAULT_TOLERANCES
    if isinstance(tolerances, Tolerances):
        return tolerances
    raise InputError("tolerances must be a forcedist Tolerances (or None for the defaults), "
                     f"got {type(tolerances).__name__}")
#: Up to this many contacts :func:`verify` computes its metrics on Python floats (where
#: the compiled kernel is not built).
SCALAR_CONTACTS = 16
#: Up to this many contacts :func:`verify` runs in the compiled kernel (:mod:`forcedist.kernel`);
#: beyond, numpy's BLAS product is faster than the kernel's plain loops.
KERNEL_CONTACTS = 32


def violations(
    stance: Stance, forces: NDArray[np.float64], friction: FrictionModel,
    zeta: NDArray[np.float64] | None = None,
) -> dict[str, float]:
    """Largest violation (N) of friction, normal-force limits and linear constraints.

    ``zeta``, the forces' foot-frame components, when the caller has them.
    """
    F = np.asarray(forces, dtype=float)
    if zeta is None:
        zeta = np.matmul(stance.axes, F[:, :, None])[:, :, 0]
    fric = float(friction.violation(zeta, stance.mus).max())
    limits = 0.0
    if stance.has_limits:
        limits = float(max(0.0, np.max(zeta[:, 2] - stance.max_normal_forces)))
    lc = stance.linear_constraints
    linear = lc.violation(F) if lc is not None else 0.0
    return {"friction": fric, "normal_limits": limits, "linear_constraints": linear}


def verify(
    stance: Stance,
    forces: NDArray[np.float64],
    friction: FrictionModel,
    tolerances: Tolerances = DEFAULT_TOLERANCES,
) -> tuple[bool, dict[str, float], dict[str, float | None]]:
    """Check a force set: returns (verified, violations, metrics).

    Verified: both relative residuals within ``tolerances.residual`` and every
    violation within ``tolerances.force`` times the load.  The quantities are
    those of :func:`violations` and :func:`forcedist.model.metrics.compute_metrics`,
    computed here from one pass over the forces (this runs on every answer).
    """
    F = np.asarray(forces, dtype=float)
    scale = stance.load_scale
    n = stance.n
    # one product: the residual of equation (3) about the centroid, then the foot-frame
    # components of every force (the stance's cached verification matrix); np.dot makes
    # the BLAS product that @ makes, without the ufunc's dispatch (0.2 us of a few)
    q = F.reshape(-1)
    compiled, form = kernel.compiled, friction.kernel_form
    if (compiled is not None and form is not None and n <= KERNEL_CONTACTS
            and stance.linear_constraints is None and q.dtype == np.float64):
        try:  # the same checks and verdict in one compiled call (forcedist.kernel)
            found: tuple[bool, dict[str, float], dict[str, float | None]] = compiled.check(
                stance.verification_matrix, q, 0, 1.0, None, stance.centroid_wrench,
                stance.mus, form[0], form[1], form[2], LOADED_FRACTION * scale,
                stance.max_normal_forces if stance.has_limits else None, scale, stance.size,
                tolerances.residual, tolerances.force)
        except (TypeError, ValueError, BufferError):  # an array the kernel cannot read
            pass
        else:
            return found
    if compiled is not None and form is not None and n <= KERNEL_CONTACTS:
        try:  # the same checks in compiled code (forcedist.kernel)
            (force_res, moment_res, max_force, sum_force, eps, min_normal, fric,
             limits) = compiled.verify(
                stance.verification_matrix, q, stance.centroid_wrench, stance.mus, form[0],
                form[1], form[2], LOADED_FRACTION * scale,
                stance.max_normal_forces if stance.has_limits else None)
        except (TypeError, ValueError, BufferError):  # an array the kernel cannot read
            pass
        else:
            force_res /= scale
            moment_res /= scale * max(stance.size, 1e-12)
            return _verdict(stance, F, scale, tolerances, fric, limits, max_force, sum_force,
                            eps, min_normal, force_res, moment_res)
    v = np.dot(stance.verification_matrix, q)
    if n <= SCALAR_CONTACTS:  # a few contacts: Python floats beat numpy's per-call cost
        sqrt = math.sqrt
        p = v.tolist()
        w0, w1, w2, w3, w4, w5 = stance.centroid_wrench.tolist()
        r0, r1, r2, r3, r4, r5 = p[0] - w0, p[1] - w1, p[2] - w2, p[3] - w3, p[4] - w4, p[5] - w5
        z = p[6:]
        normal = z[2::3]
        floor = LOADED_FRACTION * scale
        hypot = math.hypot
        mags: list[float] = []
        ratios: list[float] = []
        mag, ratio = mags.append, ratios.append
        fi, zi = iter(q.tolist()), iter(z)
        for a, b, c, x, y, w in zip(fi, fi, fi, zi, zi, zi, strict=True):
            mag(sqrt(a * a + b * b + c * c))
            if w > floor:
                ratio(hypot(x, y) / w)
        eps = max(ratios) if ratios else None
        min_normal = min(normal)
        max_force, sum_force = max(mags), math.fsum(mags)
        fric = friction.largest_violation(z, stance.mu_list)
        limits = 0.0
        if stance.has_limits:
            bounds = stance.max_normal_forces.tolist()
            limits = max(0.0, max([w - b for w, b in zip(normal, bounds, strict=True)]))
    else:
        v[:6] -= stance.centroid_wrench
        r0, r1, r2, r3, r4, r5 = v[:6].tolist()
        zeta = v[6:].reshape(n, 3)
        fn = zeta[:, 2]
        mags_a = np.sqrt(np.einsum("ij,ij->i", F, F))
        ft = np.sqrt(zeta[:, 0] * zeta[:, 0] + zeta[:, 1] * zeta[:, 1])
        loaded = fn > LOADED_FRACTION * scale
        eps = float((ft[loaded] / fn[loaded]).max()) if loaded.any() else None
        min_normal = float(fn.min())
        max_force, sum_force = float(mags_a.max()), math.fsum(mags_a.tolist())
        fric = float(friction.violation(zeta, stance.mus).max())
        limits = 0.0
        if stance.has_limits:
            limits = max(0.0, float(np.max(zeta[:, 2] - stance.max_normal_forces)))
    force_res = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2) / scale
    moment_res = math.sqrt(r3 * r3 + r4 * r4 + r5 * r5) / (scale * max(stance.size, 1e-12))
    return _verdict(stance, F, scale, tolerances, fric, limits, max_force, sum_force, eps,
                    min_normal, force_res, moment_res)


def _verdict(stance: Stance, F: NDArray[np.float64], scale: float, tolerances: Tolerances,
             fric: float, limits: float, max_force: float, sum_force: float,
             eps: float | None, min_normal: float, force_res: float, moment_res: float
             ) -> tuple[bool, dict[str, float], dict[str, float | None]]:
    """:func:`verify`'s result from its quantities (the linear constraints checked here)."""
    lc = stance.linear_constraints
    linear = lc.violation(F) if lc is not None else 0.0
    viol = {"friction": fric, "normal_limits": limits, "linear_constraints": linear}
    metrics: dict[str, float | None] = {
        "max_force": max_force, "sum_force": sum_force, "max_friction_ratio": eps,
        "min_normal_force": min_normal, "force_residual": force_res,
        "moment_residual": moment_res,
    }
    ok = (force_res <= tolerances.residual and moment_res <= tolerances.residual
          and max(fric, limits, linear) <= tolerances.force * scale)
    return bool(ok), viol, metrics


@quick_init
@dataclass(frozen=True, eq=False)
class Solution:
    """A force distribution, as ``docs/stance-format.md`` defines the solve output.

    Attributes
    ----------
    method, friction, solver
        Names; ``solver`` is ``None`` for a closed-form method.
    status
        One of :data:`STATUSES`.
    forces
        Contact forces (n, 3), world frame, contact order; ``None`` unless the
        status is ``optimal`` or ``inaccurate``.
    objective
        The method's objective value in its own units, or ``None``.
    metrics, verified, violations
        forcedist's own check of ``forces`` (empty and ``False`` without forces).
    solve_time_s, build_time_s
        Seconds spent solving and building the problem.
    extras
        What a method adds (margins, certificates, scale factors).
    message
        Why, for ``error`` (and any note from the solver).
    """

    method: str
    friction: str
    solver: str | None
    status: str
    forces: NDArray[np.float64] | None = None
    objective: float | None = None
    metrics: dict[str, float | None] = field(default_factory=dict)
    verified: bool = False
    violations: dict[str, float] = field(default_factory=dict)
    solve_time_s: float = 0.0
    build_time_s: float = 0.0
    extras: dict[str, Any] = field(default_factory=dict)
    message: str | None = None

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")

    @property
    def ok(self) -> bool:
        """True when the status is ``optimal`` and the forces are verified."""
        return self.status == "optimal" and self.verified

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``forcedist solve --json``."""
        d: dict[str, Any] = {
            "method": self.method,
            "friction": self.friction,
            "solver": self.solver,
            "status": self.status,
            "objective": _json_float(self.objective),
            "forces": None if self.forces is None else self.forces.tolist(),
            "metrics": {k: _json_float(v) for k, v in self.metrics.items()},
            "verified": self.verified,
            "violations": dict(self.violations),
            "solve_time_s": self.solve_time_s,
            "build_time_s": self.build_time_s,
            "extras": jsonable(self.extras),
        }
        if self.message is not None:
            d["message"] = self.message
        return d


def _json_float(x: float | None) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return float(x)


def jsonable(value: Any) -> Any:
    """A value as JSON values: arrays as lists, numpy scalars as Python's, non-finite
    floats as ``None`` (the solve output's and the study rows' extras)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float):
        return _json_float(value)
    return value
