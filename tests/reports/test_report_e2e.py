"""The report of a tiny real study: the ASV's walk (1 s), three formulations, two solvers.

``forcedist study`` runs it and renders the report at its end; the page's
numbers are checked against the results table the runner wrote.
"""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
import pytest

from forcedist.cli import main
from forcedist.reports.data import fmt
from forcedist.reports.report import META_BEGIN, META_END, render

SPEC = """
name = "report-e2e"
solvers = ["clarabel", "highs"]
settings = ["default"]
repeats = 1
time_limit_s = 60

[[cases]]
robot = "asv"
terrain = "rough"
seeds = [0]
gaits = ["wave"]
trajectory = "paper"
duration = 1.0
mu = 0.4
events = ["liftoff-before", "liftoff-after", "touchdown-before", "touchdown-after"]

[[formulations]]
method = "equilibrating"
friction = ["pyramid"]

[[formulations]]
method = "min-max-force"
friction = ["pyramid", "cone"]
norms = ["inf"]
options = { tie_break = true }

[[formulations]]
method = "feasibility"
friction = ["pyramid", "cone"]
"""


@pytest.fixture(scope="module")
def real_study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("e2e")
    spec = folder / "report-e2e.toml"
    spec.write_text(SPEC)
    out = folder / "out"
    assert main(["study", str(spec), "--out", str(out), "--workers", "0"]) == 0
    return out


def _rows(page: str, key: str) -> list[list[str]]:
    block = re.search(rf'<table id="table-{key}">(.*?)</table>', page, re.S)
    assert block is not None
    return [re.findall(r"<td[^>]*>(.*?)</td>", tr)
            for tr in re.findall(r"<tr>(.*?)</tr>", block.group(1), re.S)[1:]]


def _cells(page: str, key: str) -> dict[str, list[str]]:
    return {r[1] if key == "summary" else r[0]: r for r in _rows(page, key)}


def test_study_ends_with_a_report_of_its_table(real_study: Path) -> None:
    page = (real_study / "index.html").read_text()
    table = pd.read_parquet(real_study / "results.parquet")
    assert (real_study / "summary.md").is_file()
    variants = {(m, f, n) for m, f, n in zip(table["method"], table["friction"], table["norm"],
                                             strict=True)}
    assert len(variants) == 5
    for kind in ("fig4-force", "fig4-epsilon"):
        assert len(re.findall(rf'<figure class="{kind}"', page)) == len(variants)
    links = re.findall(r"""\b(?:src|href)\s*=\s*["']([^"']*)["']""", page)
    assert not [u for u in links if re.match(r"^([a-z][a-z0-9+.-]*:|//)", u, re.I)
                and not u.startswith("data:")]
    # the summary's peak force of method (a), recomputed from the table
    peak_load = table["load"].max()
    eq = table[table["method"] == "equilibrating"]
    summary = _cells(page, "summary")["equilibrating / pyramid"]
    assert summary[6] == fmt(eq["max_force"].max() / peak_load)
    assert summary[7] == fmt(eq["max_friction_ratio"].max())
    # Table 2: method (c) measured with 4 and 5 legs, beside the paper's 0.647 s and 1.13 s
    t2 = {k[:3]: v for k, v in _cells(page, "table2").items()}
    mmf = table[(table["method"] == "min-max-force") & (table["friction"] == "pyramid")
                & (table["solver"] == t2["(c)"][2])]
    for n, col in ((4, 4), (5, 6)):
        expected = 1e3 * mmf.loc[mmf["n_support"] == n, "solve_time_s"].median()
        assert t2["(c)"][col] == fmt(expected)
    assert t2["(c)"][8:10] == ["0.647", "1.13"]
    # the pyramid is inscribed in the cone: it never accepts what the cone rejects
    pc = {(r[0], r[2]): r for r in _rows(page, "pyramid-cone")}
    assert pc[("min-max-force", "pyramid")][10] == "0"
    # a tighter feasible set cannot lower the minimum (1 mN of solver tolerance)
    assert float(pc[("min-max-force", "pyramid")][5]) >= -1e-3


def test_rerender_changes_only_the_header(real_study: Path, tmp_path: Path) -> None:
    first = (real_study / "index.html").read_text()
    render(real_study, tmp_path)
    second = (tmp_path / "index.html").read_text()

    def body(text: str) -> str:
        return text[:text.index(META_BEGIN)] + text[text.index(META_END):]

    assert body(first) == body(second)
