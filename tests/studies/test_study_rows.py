"""Rows built from Solutions arrays equal rows computed one solution at a time."""

from __future__ import annotations

import json
import math

import numpy as np
import pyarrow as pa
from studies.study_helpers import ASV_STANCE

import forcedist
from forcedist.model.metrics import friction_ratios
from forcedist.studies.cases import CaseSource
from forcedist.studies.results import METRIC_COLUMNS, schema
from forcedist.studies.rows import CaseArrays, CellRows, case_block, to_json, to_json_many, to_table

BASE = forcedist.Stance.from_json(ASV_STANCE)
LEGS = ["L1", "L2", "L3", "R1", "R2", "R3"]  # R2 in no stance: its columns stay NaN


def _stances() -> list[forcedist.Stance]:
    """Five and four contacts, different loads (the padding of Solutions.forces is used)."""
    out = []
    for i in range(6):
        contacts = BASE.contacts if i % 2 == 0 else BASE.contacts[1:]
        wrench = np.array(BASE.wrench) * (1 + 0.05 * i)
        wrench[0] += 200.0 * i
        out.append(forcedist.Stance(contacts, wrench=wrench, mu=BASE.mu))
    return out


def _case(stances: list[forcedist.Stance]) -> CaseSource:
    n = len(stances)
    return CaseSource("stances/mixed", "asv", "", -1, "", tuple(LEGS),
                      tuple(0.1 * i for i in range(n)), ("file",) * n, ("",) * n,
                      tuple(s.n for s in stances), folder=tuple(stances))


def _expected(method: str, stance: forcedist.Stance, legs: list[str]) -> dict[str, object]:
    sol = forcedist.solve(stance, method)
    row: dict[str, object] = {"status": sol.status, "verified": sol.verified,
                              "objective": math.nan if sol.objective is None else sol.objective,
                              "load": stance.load}
    for name in METRIC_COLUMNS:
        value = sol.metrics.get(name)
        row[name] = math.nan if value is None else value
    eps = friction_ratios(stance, sol.forces)
    for leg in legs:
        for q in ("fx", "fy", "fz", "fn", "eps"):
            row[f"{q}.{leg}"] = math.nan
    for i, name in enumerate(stance.names):
        f = sol.forces[i]
        row.update({f"fx.{name}": f[0], f"fy.{name}": f[1], f"fz.{name}": f[2],
                    f"fn.{name}": float(f @ stance.normals[i]), f"eps.{name}": eps[i]})
    return row


def test_the_block_of_two_cells_equals_solutions_one_at_a_time() -> None:
    stances = _stances()
    case = _case(stances)
    arrays = CaseArrays(case, LEGS, stances)
    rows = np.arange(len(stances))
    keys = {"study": "s", "case": case.name, "robot": "asv", "terrain": "", "seed": -1,
            "gait": "", "method": "", "friction": "pyramid", "norm": "", "solver": "",
            "settings": "default", "repeat": 0, "solver_version": ""}
    eq = forcedist.solve_many(stances, "equilibrating")
    solved = np.array([0, 2, 3, 5])  # the second cell: stances 1 and 4 failed
    vc = forcedist.solve_many([stances[i] for i in solved], "variable-compliance")
    cells = [CellRows({**keys, "method": "equilibrating"}, eq, rows),
             CellRows({**keys, "method": "variable-compliance", "repeat": 1}, vc, solved,
                      {1: "RuntimeError: boom", 4: "time limit of 1 s exceeded"})]
    table = to_table([case_block(arrays, rows, cells)], schema(LEGS))
    assert isinstance(table, pa.Table) and table.schema.names == list(schema(LEGS))
    frame = table.to_pandas()
    assert len(frame) == 12 and list(frame["repeat"]) == [0] * 6 + [1] * 6
    assert list(frame["stance_id"]) == list(range(6)) * 2
    np.testing.assert_allclose(frame["t"], [0.1 * i for i in range(6)] * 2)
    for k, row in frame.iterrows():
        method, i = str(row["method"]), int(row["stance_id"])
        if method == "variable-compliance" and i in (1, 4):
            assert row["status"] == "error" and not row["verified"]
            assert row["message"] == {1: "RuntimeError: boom",
                                      4: "time limit of 1 s exceeded"}[i]
            assert all(math.isnan(row[c]) for c in ("objective", "fz.L2", "max_force"))
            np.testing.assert_allclose(row["load"], stances[i].load)
            continue
        expected = _expected(method, stances[i], LEGS)
        for column, value in expected.items():
            if isinstance(value, float) and math.isnan(value):
                assert math.isnan(row[column]), (k, column)
            elif isinstance(value, float):
                np.testing.assert_allclose(row[column], value, rtol=1e-9, atol=1e-9,
                                           err_msg=f"{k} {column}")
            else:
                assert row[column] == value, (k, column)
        assert row["n_support"] == stances[i].n and row["message"] == ""
        extras = forcedist.solve(stances[i], method).extras  # batched: same to 1e-9
        _close(json.loads(row["extras"]), json.loads(json.dumps(extras, default=list)))
    assert frame["fz.R2"].isna().all()


def _close(got: object, expected: object) -> None:
    if isinstance(expected, dict):
        assert isinstance(got, dict) and set(got) == set(expected)
        for key in expected:
            _close(got[key], expected[key])
    elif isinstance(expected, list):
        assert isinstance(got, list) and len(got) == len(expected)
        for a, b in zip(got, expected, strict=True):
            _close(a, b)
    elif isinstance(expected, float):
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9)  # type: ignore[arg-type]
    else:
        assert got == expected


def test_json_of_many_extras_equals_one_at_a_time() -> None:
    values = [{"b": [1, 2.5], "a": {"z": 'x, "y"', "a": None}}, {},
              {"n": np.float64(2.0), "arr": np.arange(3), "flag": np.bool_(True)},
              {"list": ["\x00row\x00", 1]}, {"s": "\x00row\x00"}]
    assert to_json_many(values) == [to_json(v) for v in values]
    assert to_json(values[0]) == json.dumps(values[0], sort_keys=True)
    assert to_json_many([{"x": math.nan}, {"y": math.inf}]) == ['{"x": null}', '{"y": null}']
