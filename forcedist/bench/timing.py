"""Interleaved timing: what is compared is timed in the same rounds, so a slow spell of a
shared machine falls on every variant alike.

:func:`interleave` runs each variant's call on stance k, then the next variant's on
stance k, ..., round after round, and keeps per-call wall times
(:func:`time.perf_counter`); the medians and their ratios are the benchmark's figures.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from typing import Any


def interleave(variants: dict[str, Callable[[Any], Any]], items: Sequence[Any],
               rounds: int = 3, warmup: int = 3) -> dict[str, float]:
    """Median seconds per call of each variant, the variants alternating item by item."""
    for call in variants.values():
        for item in items[:warmup]:
            call(item)
    times: dict[str, list[float]] = {name: [] for name in variants}
    clock = time.perf_counter
    for _ in range(rounds):
        for item in items:
            for name, call in variants.items():
                start = clock()
                call(item)
                times[name].append(clock() - start)
    return {name: statistics.median(values) for name, values in times.items()}


def median_of_passes(call: Callable[[], Any], passes: int = 3) -> float:
    """Median wall seconds of whole calls (a batch)."""
    out = []
    for _ in range(passes):
        start = time.perf_counter()
        call()
        out.append(time.perf_counter() - start)
    return statistics.median(out)
