"""Growth with the contact count, and the crossovers of the default LP route.

LP (c) (``min-max-force``, pyramid, norm inf, no tie-break) on ring stances of
4, 8, 16, 32 and 64 contacts: :func:`forcedist.solve` on the default route and
on each native route, beside each back-end called directly.  The fastest native
route at each size is what the LP default follows
(:data:`forcedist.solvers.routes.DEFAULTS` records the measured crossovers).

The native route that is the default at a size is not timed a second time: the
routes share their kept sessions, and HiGHS's keeps its basis (forcedist's
simplex its last answer), so a second solve of the stance just solved costs
nothing (0.9 against 5.2 ms at 64 contacts, measured): the default's own time
stands for it.  Each other native route is timed in a pair with the default, the
back-ends' direct calls among themselves: one loop over all of them cooled the
caches of forcedist's Python between two solves (the default, forcedist's
simplex, 197 us a solve at 4 contacts in that loop, 139-148 in a pair with any
one of them and 144 alone; measured 2026-12-22).
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import forcedist
from forcedist.bench.floor import direct_calls, instances
from forcedist.bench.solve import _indexed
from forcedist.bench.stances import perturbed, ring
from forcedist.bench.timing import interleave

SIZES = (4, 8, 16, 32, 64)
NATIVE = ("native:simplex", "native:daqp", "native:highs", "native:clarabel")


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
        own = _route(None, opts)
        native_us: dict[str, float] = {}
        default_runs = []
        for route in NATIVE:
            if route != default:  # the default's own time stands for it (module docstring)
                pair = interleave({"default": own, route: _route(route, opts)}, stances,
                                  rounds=rounds, warmup=2)
                native_us[route] = 1e6 * pair[route]
                default_runs.append(1e6 * pair["default"])
        default_us = statistics.median(default_runs) if default_runs else 1e6 * interleave(
            {"default": own}, stances, rounds=rounds, warmup=2)["default"]
        native_us[default] = default_us
        directs = interleave({name: _indexed(call, index) for name, call in direct.items()},
                             stances, rounds=rounds, warmup=2)
        rows.append(GrowthRow(n, default, default_us, {r: native_us[r] for r in NATIVE},
                              {k: 1e6 * v for k, v in directs.items()}))
    return rows


def _route(route: str | None, opts: dict[str, Any]) -> Callable[[Any], Any]:
    return lambda s: forcedist.solve(s, "min-max-force", solver=route, **opts)


def fastest_by_size(rows: Sequence[GrowthRow]) -> dict[int, str]:
    """The fastest native route (forcedist.solve) at each size measured."""
    return {r.contacts: min(r.native_us, key=r.native_us.__getitem__) for r in rows}


def format_rows(rows: Sequence[GrowthRow]) -> list[str]:
    lines = [f"{'contacts':>8}  {'default':<14}{'default':>9}"
             + "".join(f"{r.split(':')[1]:>10}" for r in NATIVE)
             + "".join(f"{'d:' + k:>12}" for k in rows[0].direct_us) + "   (us)"]
    for r in rows:
        lines.append(f"{r.contacts:>8}  {r.default_route:<14}{r.default_us:>9.0f}"
                     + "".join(f"{r.native_us[k]:>10.0f}" for k in NATIVE)
                     + "".join(f"{v:>12.0f}" for v in r.direct_us.values()))
    return lines


def targets(rows: Sequence[GrowthRow]) -> list[dict[str, Any]]:
    """The issue's growth target: from the smallest size to the largest, the default's
    time grows by no more than the best direct back-end's (each size's fastest)."""
    if len(rows) < 2:
        return []
    first = min(rows, key=lambda r: r.contacts)
    last = max(rows, key=lambda r: r.contacts)
    ours = last.default_us / first.default_us
    best = last.best_direct / first.best_direct
    ratio = ours / best
    return [{"target": f"growth {first.contacts} -> {last.contacts} contacts: default / best "
                       "direct call's", "value": ratio, "bound": 1.0, "met": ratio <= 1.0,
             "note": f"default x{ours:.1f} ({first.default_us:.0f} -> {last.default_us:.0f} us), "
                     f"best direct x{best:.1f} ({first.best_direct:.0f} -> "
                     f"{last.best_direct:.0f} us); at {last.contacts} contacts "
                     f"{last.default_us / last.best_direct:.2f}x the best direct call"}]
