"""The report of a table shaped like the shipped paper study: its size, its load in a browser.

Running ``kumar-waldron-1990`` takes ten minutes, so the table is made here with its
exact shape: the spec's cases (six walks of 50 instants, the legs in support of each),
every variant it expands to (every method, friction model, norm and installed solver
route: 73,800 rows on the development machine) and extras like the runner's, with
smooth per-leg forces.  The page's size depends on that shape (how many variants are
drawn, how many instants each curve has, how many table rows), not on the values.
The shipped study itself, measured: docs/report.md.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from reports.report_helpers import assert_screenshot_within, page_ids, probe

from forcedist.reports.report import render
from forcedist.robots import load, walk_instants
from forcedist.studies.cases import plan_cases
from forcedist.studies.results import schema
from forcedist.studies.spec import load_spec
from forcedist.studies.variants import expand

MAX_MB = 3.0

EXTRAS = json.dumps({
    "certified_by": "native:highs (dual bound)",
    "kkt": {"achieved": 0.2654315434016805, "by": "native:highs", "certified": True,
            "gap": 3.1e-07, "kind": "cross", "optimum": 0.26543114848746596,
            "reference_status": "optimal", "tol": 1e-06},
    "scale": {"force_N": 31286.174567297236, "length_m": 2.0841295657798344,
              "origin_m": [0.018564841962050903, 0.2466582197660451, -0.010519790264173014]},
    "tie_break": {"solver": "native:daqp", "status": "optimal"}})


def shipped_table() -> tuple[pd.DataFrame, dict]:
    """A table of the shipped spec's shape, and its meta.json."""
    spec = load_spec("kumar-waldron-1990")
    cases = plan_cases(spec)
    variants = expand(spec)
    legs = list(cases[0].legs)
    robot = load("asv")
    entry = spec.cases[0]
    supports = [i.support for i in walk_instants(robot, gait="wave", trajectory="paper",
                                                 duration=entry.duration)
                if i.event in entry.events]
    frames = []
    for k, case in enumerate(cases):
        n = case.n
        t = np.array(case.times)
        load_n = 31000.0 + 300.0 * np.sin(t + k)
        base = {"study": spec.name, "case": case.name, "robot": case.robot,
                "terrain": case.terrain, "seed": case.seed, "gait": case.gait,
                "stance_id": np.arange(n), "t": t, "event": list(case.events),
                "event_leg": list(case.event_legs), "n_support": list(case.n_support),
                "load": load_n}
        for j, variant in enumerate(variants):
            rows = dict(base)
            phase = 0.1 * j
            rows.update(method=variant.method, friction=variant.friction, norm=variant.norm,
                        solver=variant.solver, settings=variant.settings,
                        route=variant.solver, repeat=0,
                        status="optimal", verified=True,
                        objective=load_n * (0.3 + 0.01 * np.sin(t + phase)), message="",
                        build_time_s=np.where(np.arange(n) < 2, 2e-3, 0.0) if variant.solver
                        else 0.0, solve_time_s=1e-3 * (1 + 0.1 * np.cos(t + phase)),
                        solver_version="1" if variant.solver else "",
                        extras=EXTRAS if variant.solver else "{}", extras_times="{}")
            peak = np.zeros(n)
            for i, leg in enumerate(legs):
                on = np.array([leg in s for s in supports[:n]])
                fn = np.where(on, load_n / 4.5 * (1 + 0.3 * np.sin(2 * t + i + phase)), np.nan)
                eps = np.where(on, 0.2 + 0.1 * np.sin(3 * t + i + phase), np.nan)
                rows.update({f"fx.{leg}": eps * fn, f"fy.{leg}": 0.1 * eps * fn,
                             f"fz.{leg}": fn, f"fn.{leg}": fn, f"eps.{leg}": eps})
                peak = np.fmax(peak, fn * np.hypot(1, eps))
            rows.update(max_force=peak, sum_force=peak * 4, max_friction_ratio=0.3,
                        min_normal_force=peak / 3, force_residual=1e-12, moment_residual=1e-12)
            frames.append(pd.DataFrame(rows))
    table = pd.concat(frames, ignore_index=True)
    declared = schema(legs)
    table = table[list(declared)].astype(declared)
    meta = {"spec": {"name": spec.name, "description": spec.description,
                     "source": str(spec.source), "sha256": spec.digest},
            "date": "2026-12-15T00:00:00Z", "machine": {"cpu": "test"}, "legs": {"asv": legs},
            "cases": {c.name: c.n for c in cases}}
    return table, meta


@pytest.fixture(scope="module")
def shipped(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, float, int]:
    folder = tmp_path_factory.mktemp("shipped")
    table, meta = shipped_table()
    table.to_parquet(folder / "results.parquet", index=False)
    (folder / "meta.json").write_text(json.dumps(meta))
    start = time.perf_counter()
    page = render(folder)
    return page, time.perf_counter() - start, len(table)


def test_the_page_is_at_most_3_mb(shipped: tuple[Path, float, int]) -> None:
    page, seconds, rows = shipped
    size = page.stat().st_size / 1e6
    assert rows > 50_000
    assert size <= MAX_MB, f"{size:.2f} MB for {rows:,} rows"
    text = page.read_text()
    assert text.count('<div class="variant" id="variant-') == 28  # every variant, once
    ids = page_ids(text).ids
    assert len(ids) == len(set(ids))
    assert seconds < 60, seconds


def test_the_page_loads_in_seconds(shipped: tuple[Path, float, int], tmp_path: Path) -> None:
    page, _, _ = shipped
    found = probe(page, tmp_path)
    assert found["load"] < 5000, found["load"]  # ms, from navigation to the load event
    assert found["shown"] and all(b.split(",")[1] == "1" for b in found["shown"])
    assert all(v["visible"] for v in found["variants"].values())
    assert all(v["figure"] is None or v["figure"][1] > 150 for v in found["variants"].values())
    assert_screenshot_within(page, tmp_path, 10.0)
