"""The benchmark's plumbing (no timing is asserted: ``forcedist bench`` is not a test)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import forcedist
from forcedist.bench import growth, perturbed, standard_stances
from forcedist.bench import solve as bsolve
from forcedist.bench.floor import direct_calls, instances


def test_standard_stances() -> None:
    stances = standard_stances()
    assert [s.n for s in stances.values()] == [6, 4]
    for stance in stances.values():
        assert forcedist.solve(stance, "feasibility").status == "optimal"
    six = stances["asv-six"]
    assert six.body is not None and six.body.mass == 3175.0
    moved = perturbed(six, 3, seed=1)
    assert len(moved) == 3 and all(s.n == 6 for s in moved)
    assert not np.allclose(moved[0].positions, six.positions)


@pytest.mark.parametrize(("method", "friction", "cls"), [
    ("min-max-force", "pyramid", "LP"), ("min-norm-friction", "pyramid", "QP"),
    ("min-max-force", "cone", "SOCP")])
def test_direct_calls_solve_the_same_problem(method: str, friction: str, cls: str) -> None:
    """Each back-end's direct call on the prebuilt data reaches forcedist's optimum."""
    stances = perturbed(standard_stances()["asv-six"], 2, seed=3)
    options = {} if method == "min-norm-friction" else {"tie_break": False}
    items = instances(stances, method, friction, **options)
    calls = direct_calls(items, cls)
    assert "clarabel" in calls and (cls == "SOCP" or "daqp" in calls)
    optimum = forcedist.solve(stances[0], method, friction=friction, **options)
    assert optimum.status == "optimal"
    if "daqp" in calls:
        _, value, flag, _ = calls["daqp"](0)
        assert flag == 1
        scale = {"N": stances[0].load_scale, "N^2": stances[0].load_scale**2}[
            forcedist.get_formulation(method).objective_unit]  # type: ignore[attr-defined]
        assert value * scale == pytest.approx(optimum.objective, rel=1e-6)


def test_direct_calls_take_an_infeasible_instance() -> None:
    """A stance that cannot hold its load (pushed sideways by twice its weight): every
    back-end's direct call returns (quadprog says so by raising, which its call takes)."""
    base = standard_stances()["asv-six"]
    wrench = np.asarray(base.wrench, dtype=float).copy()
    wrench[0] = 2.0 * abs(wrench[2])
    pushed = base.with_wrench(wrench)
    assert forcedist.solve(pushed, "min-norm-friction").status == "infeasible"
    items = instances([pushed], "min-norm-friction", "pyramid")
    calls = direct_calls(items, "QP")
    assert "quadprog" in calls
    for call in calls.values():
        call(0)


def test_bench_case_rows_and_targets() -> None:
    case = bsolve.Case("QP", "quadruped", "min-norm-friction", "pyramid")
    row = bsolve.bench_case(case, count=4, rounds=1, use_hpp=False)
    assert row.contacts == 4 and row.problem_class == "QP" and row.route.startswith("native:")
    assert row.statuses == {"optimal": 4} and row.floor_backend in row.direct_us
    assert row.native_ratio == row.native_us / row.floor_us
    assert bsolve.format_row(row).startswith("QP")
    lp = bsolve.bench_case(bsolve.CASES[0], count=3, rounds=1, use_hpp=False, scale=40)
    results = bsolve.targets([lp, row], None, None)
    names = [t["target"] for t in results]
    assert "LP (c) solve / fastest direct call" in names
    # the solve_many target over its own batch, threaded and on one thread, with the floor
    assert lp.scale is not None and lp.scale["stances"] == 40
    assert all(lp.scale[k] > 0 for k in ("many_us", "one_thread_us", "floor_us", "threads"))
    (batch,) = [t for t in results if t["target"].startswith("solve_many LP (c)")]
    assert batch["target"].startswith("solve_many LP (c) per stance over 40 stances")
    assert batch["value"] == lp.scale["many_us"] / lp.scale["floor_us"]
    assert all(t["met"] == (t["value"] <= t["bound"]) for t in results)
    data = json.loads(bsolve.to_json([row], {"targets": results}))
    assert data["rows"][0]["problem_class"] == "QP"
    # the QP on DAQP is timed against DAQP with forcedist's settings too (the stricter
    # reading of its target), a target line of its own
    assert row.route == "native:daqp" and row.tuned_us is not None and row.tuned_us > 0
    assert "QP: native / same back-end direct with forcedist's settings" in names
    assert data["rows"][0]["tuned_us"] == row.tuned_us


def test_daqp_with_forcedist_settings_solves_the_same_problem() -> None:
    """DAQP's tuned direct call (the session's settings: here the equality elimination
    off) reaches the optimum of its default call on six-contact QPs: x to 1e-9 (units of
    the load), the objective to 1e-12."""
    from forcedist.bench.floor import daqp_tuned

    stances = perturbed(standard_stances()["asv-six"], 3, seed=5)
    items = instances(stances, "min-norm-friction", "pyramid")
    plain, tuned = direct_calls(items, "QP")["daqp"], daqp_tuned(items)
    for i in range(len(items)):
        x, value, flag, _ = plain(i)
        x_t, value_t, flag_t, _ = tuned(i)
        assert flag == flag_t == 1
        np.testing.assert_allclose(x_t, x, rtol=0, atol=1e-9)
        assert value_t == pytest.approx(value, rel=1e-12)


def test_growth_rows() -> None:
    rows = growth.run(sizes=(4, 8), count=3, rounds=1)
    assert [r.contacts for r in rows] == [4, 8]
    assert set(rows[0].native_us) == set(growth.NATIVE)
    fastest = growth.fastest_by_size(rows)
    assert list(fastest) == [4, 8]
    assert all(fastest[r.contacts] == min(r.native_us, key=r.native_us.get) for r in rows)
    assert len(growth.format_rows(rows)) == 3


def test_cli_bench_writes_json(tmp_path, capsys) -> None:
    from forcedist.cli import main

    out = tmp_path / "bench.json"
    assert main(["bench", "--stances", "3", "--rounds", "1", "--method", "min-norm-friction",
                 "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "min-norm-friction" in text and "targets" in text and "floor" in text
    assert json.loads(out.read_text())["rows"][0]["method"] == "min-norm-friction"


def test_growth_target_compares_growth_factors() -> None:
    rows = [growth.GrowthRow(4, "native:daqp", 300.0, {"native:daqp": 300.0},
                             {"daqp": 50.0, "clarabel": 110.0}),
            growth.GrowthRow(64, "native:clarabel", 3300.0, {"native:clarabel": 3300.0},
                             {"daqp": 24000.0, "clarabel": 3200.0})]
    (t,) = growth.targets(rows)
    # ours x11 against the best direct call's x64 (50 -> 3200 us): met, by the ratio 11/64
    assert t["value"] == pytest.approx(11.0 / 64.0) and t["met"]
    assert "1.03x the best direct call" in t["note"]
    assert growth.targets(rows[:1]) == []
