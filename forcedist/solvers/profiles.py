"""Settings profiles mapped onto each back-end's own option names.

Two profiles, as in qpbenchmark: ``default`` (the back-end's defaults, plus
the quirk fixes commented below) and ``high_accuracy`` (tolerances near 1e-9,
so that answers pass forcedist's own 1e-6 checks comfortably).  A profile
also sets the solver layer's own gates: ``feasibility_tol`` (largest
constraint violation, relative to the constraint's magnitude) and
``gap_tol`` (largest duality gap relative to 1 + |objective|) that a claimed
``optimal`` must meet.

Option keys are per route family (``profile_key`` of a route): cvxpy's
interface sometimes names or filters options differently from the back-end
(cvxpy's ProxQP takes only ``eps_abs``, ``eps_rel`` and ``max_iter``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from forcedist.errors import OptionError

PROFILES = ("default", "high_accuracy")


@dataclass(frozen=True)
class Family:
    """Options of one route family.

    Attributes
    ----------
    default, high_accuracy
        Back-end options of each profile.
    time_limit
        The back-end's option name for a per-solve time limit in seconds,
        ``None`` when it has none.
    """

    default: dict[str, Any] = field(default_factory=dict)
    high_accuracy: dict[str, Any] = field(default_factory=dict)
    time_limit: str | None = None


_HIGHS_TOL = {
    "primal_feasibility_tolerance": 1e-10,
    "dual_feasibility_tolerance": 1e-10,
    "ipm_optimality_tolerance": 1e-10,
}
_CLARABEL_TOL = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10,
                 "tol_ktratio": 1e-8}

FAMILIES: dict[str, Family] = {
    # accept_unknown: a Clarabel "InsufficientProgress" stop with an iterate is
    # then cvxpy's optimal_inaccurate (checked by forcedist) instead of an error.
    "cvxpy:clarabel": Family({"accept_unknown": True},
                             {"accept_unknown": True, **_CLARABEL_TOL}, "time_limit"),
    "cvxpy:ecos": Family({}, {"abstol": 1e-10, "reltol": 1e-10, "feastol": 1e-10}),
    "cvxpy:scs": Family({}, {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 200_000},
                        "time_limit_secs"),
    # HiGHS prints its banner unless told not to.
    "cvxpy:highs": Family({"output_flag": False}, {"output_flag": False, **_HIGHS_TOL},
                          "time_limit"),
    "cvxpy:osqp": Family({}, {"eps_abs": 1e-8, "eps_rel": 1e-8,
                              "polishing": True}, "time_limit"),
    "cvxpy:piqp": Family({}, {"eps_abs": 1e-10, "eps_rel": 1e-10}),
    # cvxpy 1.9.3's PROXQP warm start re-solves through QP.update(ub=...), a keyword
    # proxsuite 0.8 rejects (TypeError on the second solve of a parametrised problem).
    "cvxpy:proxqp": Family({"warm_start": False},
                           {"warm_start": False, "eps_abs": 1e-10, "eps_rel": 0.0}),
    "cvxpy:daqp": Family({}, {"primal_tol": 1e-10, "dual_tol": 1e-10}),
    "qpsolvers:clarabel": Family({}, _CLARABEL_TOL, "time_limit"),
    "qpsolvers:daqp": Family({}, {"primal_tol": 1e-10, "dual_tol": 1e-10}, "time_limit"),
    "qpsolvers:highs": Family({"output_flag": False}, {"output_flag": False, **_HIGHS_TOL},
                              "time_limit"),
    "qpsolvers:osqp": Family({}, {"eps_abs": 1e-8, "eps_rel": 1e-8,
                                  "polishing": True}, "time_limit"),
    "qpsolvers:piqp": Family({}, {"eps_abs": 1e-10, "eps_rel": 1e-10}),
    # ProxQP stops "solved" with a large duality gap unless asked to check it
    # (its check_duality_gap is off by default).
    "qpsolvers:proxqp": Family({"check_duality_gap": True},
                               {"check_duality_gap": True, "eps_abs": 1e-10, "eps_rel": 0.0,
                                "eps_duality_gap_abs": 1e-10, "eps_duality_gap_rel": 0.0}),
    "qpsolvers:quadprog": Family(),
    # Native routes: tolerances tight enough for forcedist's certificate (1e-7).
    "native:daqp": Family({"primal_tol": 1e-9}, {"primal_tol": 1e-11}, "time_limit"),
    "native:highs": Family({}, {k: v for k, v in _HIGHS_TOL.items()}, "time_limit"),
    "native:clarabel": Family({}, _CLARABEL_TOL, "time_limit"),
    "native:piqp": Family({}, {"eps_abs": 1e-11, "eps_rel": 1e-11,
                               "eps_duality_gap_abs": 1e-12, "eps_duality_gap_rel": 1e-12}),
    # ProxQP's infeasibility test (eps_primal_inf, default 1e-4) calls feasible
    # six-contact LPs infeasible; at 1e-10 it does not.
    "native:proxqp": Family({"eps_abs": 1e-9, "eps_rel": 0.0, "eps_primal_inf": 1e-10,
                             "eps_dual_inf": 1e-10},
                            {"eps_abs": 1e-10, "eps_rel": 0.0, "eps_primal_inf": 1e-12,
                             "eps_dual_inf": 1e-12}),
    "native:osqp": Family({"polishing": True, "eps_abs": 1e-6, "eps_rel": 1e-6},
                          {"polishing": True, "eps_abs": 1e-9, "eps_rel": 1e-9,
                           "max_iter": 100_000}, "time_limit"),
    "native:quadprog": Family(),
    # Exact vertices: no tolerance to tighten.
    "native:simplex": Family(),
    "scipy:highs": Family({}, {"primal_feasibility_tolerance": 1e-10,
                               "dual_feasibility_tolerance": 1e-10,
                               "ipm_optimality_tolerance": 1e-10}, "time_limit"),
}

#: The solver layer's own gates per profile (see the module docstring).
GATES = {
    "default": {"feasibility_tol": 1e-4, "gap_tol": 1e-4, "certificate_tol": 1e-7},
    # HiGHS's QP solver leaves gaps near 3e-7 relative whatever its tolerances.
    "high_accuracy": {"feasibility_tol": 1e-7, "gap_tol": 1e-6, "certificate_tol": 1e-9},
}


def settings_for(
    profile_key: str, profile: str, overrides: dict[str, Any]
) -> tuple[dict[str, Any], dict[str, float]]:
    """Back-end options and solver-layer gates for a solve.

    Parameters
    ----------
    profile_key
        The route family (``"cvxpy:clarabel"`` ...).
    profile
        ``"default"`` or ``"high_accuracy"``.
    overrides
        Caller's settings: back-end option names pass through unchanged;
        ``time_limit`` (seconds) is renamed to the back-end's own option and
        dropped, with a warning in the returned gates' ``notes``, when it has
        none; ``feasibility_tol`` and ``gap_tol`` replace the gates.

    Raises
    ------
    OptionError
        For an unknown profile name.
    """
    if profile not in PROFILES:
        raise OptionError(f"unknown settings profile {profile!r}; valid: {', '.join(PROFILES)}")
    family = FAMILIES.get(profile_key, Family())
    options = dict(getattr(family, profile))
    gates = dict(GATES[profile])
    for key, value in overrides.items():
        if key in gates:
            gates[key] = float(value)
        elif key == "time_limit":
            if family.time_limit is None:
                gates["time_limit_ignored"] = float(value)
            else:
                options[family.time_limit] = float(value)
        else:
            options[key] = value
    return options, gates
