"""forcedist region: the table, --json, --plot and bad input (one line, exit 2)."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

import forcedist
from forcedist import Stance
from forcedist.cli import main

EXAMPLE = str(Path(__file__).parents[2] / "forcedist" / "data" / "asv-uneven.json")


def test_table_and_json_match_the_api(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["region", EXAMPLE, "-f", "pyramid", "-f", "cone"]) == 0
    out = capsys.readouterr().out
    assert "5 contacts" in out and "\npyramid " in out and "\ncone " in out
    assert main(["region", EXAMPLE, "--friction", "cone", "--friction", "polyhedral-8-outer",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["friction"] for r in data["regions"]] == ["cone", "polyhedral-8-outer"]
    region = forcedist.support_region(Stance.from_json(EXAMPLE), friction="cone")
    assert data["regions"][0]["area_m2"] == pytest.approx(region.area, rel=1e-6)
    np.testing.assert_allclose(data["com"], region.com)
    assert data["regions"][0]["com_margin_m"] == pytest.approx(region.com_margin, abs=1e-6)


@pytest.mark.parametrize("suffix", ["svg", "png"])
def test_plot_draws_without_warnings(tmp_path: Path, suffix: str,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / f"region.{suffix}"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["region", EXAMPLE, "-f", "pyramid", "-f", "cone", "-f", "polyhedral-8",
                     "--plot", str(out)]) == 0
    assert f"drawing: {out}" in capsys.readouterr().out
    data = out.read_bytes()
    if suffix == "svg":
        text = data.decode()
        assert "<svg" in text and "<!-- x (m) -->" in text and "<!-- CoM -->" in text
        again = tmp_path / "again.svg"
        assert main(["region", EXAMPLE, "-f", "pyramid", "-f", "cone", "-f", "polyhedral-8",
                     "--plot", str(again)]) == 0
        assert again.read_text() == text  # deterministic
    else:
        assert data[:8] == b"\x89PNG\r\n\x1a\n"


def test_empty_and_unbounded_regions_draw(tmp_path: Path) -> None:
    from regions.rcases import square

    from forcedist.regions.plot import save

    stance = square(acceleration=(0.4 * 9.80665, 0.0, 0.0))
    regions = [forcedist.support_region(stance, friction=f) for f in ("pyramid", "cone")]
    assert regions[0].empty
    assert save(regions, tmp_path / "r.svg").stat().st_size > 1000


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["/no/such/file.json"], "cannot read stance file"),
        (["WRENCH", "-f", "pyramid"], "no body"),
        ([EXAMPLE, "-f", "triangle"], "unknown friction model 'triangle'"),
        ([EXAMPLE, "-f", "cone", "-s", "highs"], "cannot solve SOCP"),
        ([EXAMPLE, "--tol", "2"], "argument --tol: must be a number in (0, 1)"),
        ([EXAMPLE, "--height", "nan"], "argument --height"),
        ([EXAMPLE, "-f", "cone", "-s", "warp"], "unknown solver 'warp'"),
        ([EXAMPLE, "--plot", "region.gif"], "give a .svg, .png or .pdf path"),
        ([EXAMPLE, "--plot", "/no/such/dir/r.svg"], "the folder of '/no/such/dir/r.svg'"),
    ],
)
def test_bad_input_exits_2_with_one_line(args: list[str], message: str, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    if args[0] == "WRENCH":
        wrench = tmp_path / "wrench.json"
        Stance.from_json(EXAMPLE).with_wrench(Stance.from_json(EXAMPLE).wrench).to_json(wrench)
        args = [str(wrench), *args[1:]]
    assert main(["region", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1
