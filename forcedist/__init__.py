"""forcedist: force distribution for walking vehicles and grasps.

>>> import forcedist
>>> stance = forcedist.Stance.from_json(forcedist.data.path("asv-uneven.json"))
>>> forcedist.solve(stance, "equilibrating").forces.shape
(5, 3)

Stance files: ``docs/stance-format.md`` (the format, its limits, the solve output).
"""

from forcedist import data, errors
from forcedist.formulations.base import get_formulation, method_names
from forcedist.model import (
    Contact,
    FrictionModel,
    LinearConstraints,
    RigidBody,
    Solution,
    Stance,
    Tolerances,
    get_friction,
)
from forcedist.model.batch import Solutions
from forcedist.model.stance_batch import StanceBatch
from forcedist.regions import Region, support_region
from forcedist.solve import solve, solve_many

__version__ = "0.1.0"

__all__ = [
    "Contact",
    "FrictionModel",
    "LinearConstraints",
    "Region",
    "RigidBody",
    "Solution",
    "Solutions",
    "Stance",
    "StanceBatch",
    "Tolerances",
    "__version__",
    "data",
    "errors",
    "get_formulation",
    "get_friction",
    "method_names",
    "solve",
    "solve_many",
    "support_region",
]
