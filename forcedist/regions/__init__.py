"""Support regions: where the centre of mass may go (Bretl & Lall 2008's iterative projection).

>>> import forcedist
>>> region = forcedist.support_region(stance, friction="cone")   # doctest: +SKIP
>>> region.area, region.contains(region.com), region.com_margin   # doctest: +SKIP
"""

from forcedist.regions.plane import Load, NoBodyError, Plane
from forcedist.regions.problem import ROUTES, clear_cache, route_for
from forcedist.regions.region import Region
from forcedist.regions.support import region_columns, support_region

__all__ = [
    "ROUTES",
    "Load",
    "NoBodyError",
    "Plane",
    "Region",
    "clear_cache",
    "region_columns",
    "route_for",
    "support_region",
]
