"""The forcedist command: solve (table and JSON), methods, and bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from forcedist import Stance
from forcedist.cli import main

EXAMPLE = str(Path(__file__).parents[1] / "forcedist" / "data" / "asv-uneven.json")
FORMAT_KEYS = {"method", "friction", "solver", "status", "objective", "forces", "metrics",
               "verified", "violations", "solve_time_s", "build_time_s", "extras"}


def test_solve_json_matches_the_format_field_for_field(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", EXAMPLE, "--method", "equilibrating", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == FORMAT_KEYS
    assert out["method"] == "equilibrating" and out["solver"] is None
    assert out["friction"] == "pyramid" and out["status"] == "optimal"
    assert set(out["metrics"]) == {"max_force", "sum_force", "max_friction_ratio",
                                   "min_normal_force", "force_residual", "moment_residual"}
    assert set(out["violations"]) == {"friction", "normal_limits", "linear_constraints"}
    stance = Stance.from_json(EXAMPLE)
    F = np.array(out["forces"])
    np.testing.assert_allclose(F.sum(axis=0), stance.force, rtol=1e-9)
    np.testing.assert_allclose(np.cross(stance.positions, F).sum(axis=0), stance.moment,
                               rtol=1e-9, atol=1e-6)


def test_solve_table_and_methods(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", EXAMPLE, "-m", "variable-compliance"]) == 0
    out = capsys.readouterr().out
    assert "variable-compliance / pyramid / -: optimal" in out and "L2" in out
    assert main(["methods"]) == 0
    out = capsys.readouterr().out
    assert "equilibrating" in out and "eqs. (6)-(9)" in out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["solve", EXAMPLE, "-m", "nope"], "unknown method 'nope'; valid methods:"),
        (["solve", "/no/such/file.json", "-m", "equilibrating"], "cannot read stance file"),
        (["solve", EXAMPLE, "-m", "equilibrating", "-f", "triangle"], "unknown friction model"),
        (["solve", EXAMPLE, "-m", "equilibrating", "-o", "x=1"], "has no option(s) x"),
    ],
)
def test_bad_input_exits_2_with_one_line(
    args: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1


def test_malformed_file_through_the_installed_command(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"contacts": [], "mu": 0.4, "wrench": [0, 0, 1, 0, 0, 0], "oops": 1}')
    run = subprocess.run([sys.executable, "-m", "forcedist", "solve", str(bad), "-m",
                          "pseudo-inverse"], capture_output=True, text=True, check=False)
    assert run.returncode == 2
    assert "unknown key(s): oops" in run.stderr and "Traceback" not in run.stderr


def test_region_table_columns_never_run_together() -> None:
    """Huge areas (a stance of far-apart feet) go to scientific notation in their column."""
    from forcedist.cli import _fixed

    assert _fixed(7.2166, 9) == "7.2166" and _fixed(-1.207, 13, "+") == "-1.2070"
    assert _fixed(72172788190.39317, 9) == "7.217e+10"
    assert _fixed(119444.2079, 13, "+") == "+119444.2079"
    assert len(_fixed(1e300, 13, "+")) <= 13
