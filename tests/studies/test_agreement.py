"""Issue 11's acceptance on the shipped paper study's own formulations and solvers.

"No two ``optimal`` rows of one variant and stance whose objectives differ by more than
1e-5 relative": every formulation entry of ``kumar-waldron-1990.toml`` across every
installed route, on six stances of its walks (one per case, the worst instants of the
shipped study: a lift-off just after, a touch-down just before), solved by the study
runner.  Relative to the larger of the two objectives, or to 1 % of the objective's
unit (the load for forces, its square for squared forces, 1 for ratios) when both are
smaller: an objective of 33 N on a 31 kN load is certified to 1e-7 of the load, not of
itself.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

from forcedist import get_formulation
from forcedist.studies import run_study
from forcedist.studies.cases import plan_cases
from forcedist.studies.spec import SPEC_DIR, load_spec

AGREEMENT = 1e-5
#: (case, stance_id) of the shipped study: its largest disagreements before the fix
STANCES = [("asv/rough-0/wave", 28), ("asv/rough-1/wave", 24), ("asv/rough-2/wave", 45),
           ("asv/rough-3/wave", 10), ("asv/rough-4/wave", 33), ("asv/flat-0/wave", 25)]


def _toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    return repr(value)


def test_no_two_optimal_rows_of_a_variant_and_stance_differ(tmp_path: Path) -> None:
    shipped = tomllib.loads((SPEC_DIR / "kumar-waldron-1990.toml").read_text())
    cases = {c.name: c for c in plan_cases(load_spec("kumar-waldron-1990"))}
    folder = tmp_path / "stances"
    folder.mkdir()
    for k, (case, i) in enumerate(STANCES):
        cases[case].stances()[i].to_json(folder / f"stance-{k}.json")
    lines = ['name = "agreement"', 'solvers = "all"', "time_limit_s = 60", "",
             "[[cases]]", 'name = "worst"', 'stances = "stances"', ""]
    for entry in shipped["formulations"]:
        lines.append("[[formulations]]")
        lines += [f"{key} = {_toml_value(value)}" for key, value in entry.items()]
        lines.append("")
    spec = tmp_path / "agreement.toml"
    spec.write_text("\n".join(lines), encoding="utf-8")
    table = run_study(spec, tmp_path / "out", workers=0, progress=False).table
    ok = table[(table.status == "optimal") & (table.solver != "")].copy()
    assert len(ok) > 0.6 * (table.solver != "").sum()  # most rows are certified optima
    power = {"N": 1, "N^2": 2, "1": 0}
    ok["floor"] = [1e-2 * load ** power[get_formulation(m).objective_unit]
                   for m, load in zip(ok.method, ok.load, strict=True)]
    worst = []
    for key, rows in ok.groupby(["stance_id", "method", "friction", "norm"]):
        values = rows.objective.to_numpy()
        top, bottom = values.max(), values.min()
        rel = (top - bottom) / max(abs(top), abs(bottom), rows.floor.iloc[0])
        if rel > AGREEMENT:
            worst.append((key, rel, dict(zip(rows.solver, values, strict=True))))
    assert not worst, worst
    assert np.isfinite(ok.objective).all()
