"""Growth with the contact count, and the crossover of the default LP route.

LP (c) (``min-max-force``, pyramid, norm inf, no tie-break) on ring stances of
4, 8, 16, 32 and 64 contacts: :func:`forcedist.solve` on the default route and
on each native route, beside each back-end called directly.  The LP default
switches from DAQP (an active-set method, fastest on small problems) to HiGHS
where HiGHS becomes faster (:data:`forcedist.solvers.routes.DEFAULTS` records
the measured crossover).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import forcedist
from forcedist.bench.floor import direct_calls, instances
from forcedist.bench.solve import _indexed
from forcedist.bench.stances import perturbed, ring
from forcedist.bench.timing import interleave

SIZES = (4, 8, 16, 32, 64)
NATIVE = ("native:daqp", "native:highs", "native:clarabel")


@dataclass
class GrowthRow:
    """One size's medians (us)."""

    contacts: int
    default_route: str
    default_us: float
    native_us: dict[str, float]
    direct_us: dict[str, float]

    @property
    def best_direct(self) -> float:
        return min(self.direct_us.values())


def run(sizes: Sequence[int] = SIZES, count: int = 30, rounds: int = 2) -> list[GrowthRow]:
    opts: dict[str, Any] = {"norm": "inf", "tie_break": False}
    rows = []
    for n in sizes:
        stances = perturbed(ring(n), count, seed=n)
        default = forcedist.solve(stances[0], "min-max-force", **opts).solver or ""
        items = instances(stances, "min-max-force", "pyramid", **opts)
        direct = direct_calls(items, "LP")
        index = {id(s): i for i, s in enumerate(stances)}
        variants: dict[str, Callable[[Any], Any]] = {"default": _route(None, opts)}
        for route in NATIVE:
            variants[route] = _route(route, opts)
        for name, call in direct.items():
            variants[f"direct:{name}"] = _indexed(call, index)
        medians = interleave(variants, stances, rounds=rounds, warmup=2)
        rows.append(GrowthRow(n, default, 1e6 * medians["default"],
                              {r: 1e6 * medians[r] for r in NATIVE},
                              {k.split(":", 1)[1]: 1e6 * v for k, v in medians.items()
                               if k.startswith("direct:")}))
    return rows


def _route(route: str | None, opts: dict[str, Any]) -> Callable[[Any], Any]:
    return lambda s: forcedist.solve(s, "min-max-force", solver=route, **opts)


def crossover(rows: Sequence[GrowthRow]) -> int | None:
    """The largest size at which native:daqp is still faster than native:highs."""
    faster = [r.contacts for r in rows if r.native_us["native:daqp"] <= r.native_us["native:highs"]]
    return max(faster) if faster else None


def format_rows(rows: Sequence[GrowthRow]) -> list[str]:
    lines = [f"{'contacts':>8}  {'default':<14}{'default':>9}"
             + "".join(f"{r.split(':')[1]:>10}" for r in NATIVE)
             + "".join(f"{'d:' + k:>12}" for k in rows[0].direct_us) + "   (us)"]
    for r in rows:
        lines.append(f"{r.contacts:>8}  {r.default_route:<14}{r.default_us:>9.0f}"
                     + "".join(f"{r.native_us[k]:>10.0f}" for k in NATIVE)
                     + "".join(f"{v:>12.0f}" for v in r.direct_us.values()))
    return lines
