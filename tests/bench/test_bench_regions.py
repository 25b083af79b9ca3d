"""forcedist.bench.regions runs, counts and reports (no timing is asserted)."""

from __future__ import annotations

import json

import pytest
from regions.rcases import square

from forcedist.bench import regions as bench_regions
from forcedist.errors import OptionError


def test_rows_targets_and_json() -> None:
    stances = {"square": square(), "quadruped": bench_regions.quadruped()}
    rows, peers = bench_regions.run(repeats=2, frictions=("pyramid", "cone", "polyhedral-6"),
                                    solvers=["highs", "clarabel"], stances=stances)
    keys = {(r.stance, r.friction, r.solver) for r in rows}
    assert ("square", "pyramid", "highs") in keys and ("square", "cone", "clarabel") in keys
    assert ("square", "cone", "highs") not in keys  # HiGHS takes no SOCP
    for row in rows:
        assert row.solves >= 4 and row.repeats == 2 and row.median_ms >= row.min_ms > 0
        assert (row.target_ms is None) == (row.friction == "polyhedral-6")
        assert row.area_m2 == pytest.approx(4.0 if row.stance == "square" else 0.3165, rel=1e-3)
        assert bench_regions.format_row(row).startswith(row.stance)
    summary = bench_regions.target(rows)
    assert summary["rows"] == 6 and isinstance(summary["met"], bool)
    data = json.loads(bench_regions.to_json(rows, peers, {"repeats": 2}))
    assert len(data["rows"]) == len(rows) and data["meta"] == {"repeats": 2}
    if bench_regions.pypoman_installed():
        assert [p["stance"] for p in peers] == ["square", "quadruped"]
        for p in peers:  # the same pyramid problem, written out for pypoman
            assert abs(p["area_vs_forcedist"]) < 1e-3 and p["median_ms"] > 0
    else:
        assert peers == []


def test_standard_stances_have_bodies() -> None:
    stances = bench_regions.standard_stances()
    assert {s.n for s in stances.values()} == {4, 6}
    assert all(s.body is not None for s in stances.values())
    assert stances["asv-walk-four"].linear_constraints is not None


def test_bad_arguments() -> None:
    with pytest.raises(OptionError, match="repeats"):
        bench_regions.run(repeats=0)
    with pytest.raises(OptionError, match="no friction model"):
        bench_regions.run(repeats=1, frictions=("cone",), solvers=["highs"],
                          stances={"square": square()})
