"""The ``region`` column set: each row's support region under the row's friction model.

A spec (or one of its cases) that names ``columns = ["region"]`` gets, on every
solved row, the support region of the row's stance (Bretl & Lall's projection,
:func:`forcedist.support_region`) under the row's friction model, on the
horizontal plane through the CoM:

``region_status``
    ``"optimal"`` (converged), ``"inaccurate"`` (stopped at its solve budget),
    ``"empty"`` (no CoM position on the plane holds the load) or the name of the
    error that prevented it (e.g. ``"NoBodyError"``: a stance without a body).
``region_area_m2``, ``region_outer_area_m2``
    Areas of the inner (conservative) and outer polygons (m²).
``com_margin_m``
    Signed distance of the stance's CoM to the inner polygon's boundary (m):
    positive inside, negative outside, NaN when the region is empty.
``region_solves``, ``region_converged``
    Number of LP/SOCP solves the projection took, and whether it met its
    tolerance.

The region depends on the stance and the friction model, not on the method or
solver: it is computed once per (stance, friction model) in a process and
shared by every row of them.  Its run time is left out, so that the table
does not depend on how the rows were spread over workers.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from forcedist.errors import ForcedistError
from forcedist.model.batch import Solutions
from forcedist.model.stance import Stance
from forcedist.studies.columns import ColumnSet, register_columns
from forcedist.studies.variants import Variant

COLUMNS = {"region_status": "str", "region_area_m2": "float64",
           "region_outer_area_m2": "float64", "com_margin_m": "float64",
           "region_solves": "int64", "region_converged": "bool"}

#: Regions kept per process, most recently used last (a walk's stances x friction models).
CACHE_SIZE = 4096

_CACHE: OrderedDict[tuple[Stance, str], dict[str, Any]] = OrderedDict()


def stance_region(stance: Stance, friction: str) -> dict[str, Any]:
    """The region columns of one stance under ``friction`` (cached per process).

    Parameters
    ----------
    stance
        A stance with a body (its CoM and load, equation (1)).
    friction
        A friction model name (``pyramid``, ``polyhedral-K[-outer]``, ``cone``).

    Returns
    -------
    dict
        The values of :data:`COLUMNS`; a stance whose region cannot be computed
        has the error's class name as ``region_status`` and empty values.
    """
    key = (stance, friction)
    hit = _CACHE.get(key)
    if hit is not None:
        _CACHE.move_to_end(key)
        return hit
    from forcedist.regions import region_columns

    try:
        raw = region_columns(stance, friction=friction)
    except ForcedistError as exn:
        values: dict[str, Any] = {"region_status": type(exn).__name__,
                                  "region_area_m2": math.nan,
                                  "region_outer_area_m2": math.nan, "com_margin_m": math.nan,
                                  "region_solves": -1, "region_converged": False}
    else:
        values = {name: raw[name] for name in COLUMNS}
    _CACHE[key] = values
    if len(_CACHE) > CACHE_SIZE:
        _CACHE.popitem(last=False)
    return values


def _compute(stances: Sequence[Stance], solutions: Solutions,
             variant: Variant) -> Mapping[str, Any]:
    rows = [stance_region(s, variant.friction) for s in stances]
    out: dict[str, Any] = {}
    for name, dtype in COLUMNS.items():
        values = [r[name] for r in rows]
        out[name] = (np.array(values, dtype=object) if dtype == "str"
                     else np.array(values, dtype=dtype))
    return out


REGION = register_columns(ColumnSet(
    "region", "support region of the row's stance under its friction model: "
              "status, areas (m²), CoM margin (m), solves",
    columns=lambda legs: COLUMNS,
    compute=_compute))
