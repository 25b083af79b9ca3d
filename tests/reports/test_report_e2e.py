"""The report of a tiny real study: the ASV's walk (1 s), the paper's six methods, two solvers.

``forcedist study`` runs it and renders the report at its end; the page's numbers
are checked against the results table the runner wrote, its support regions against
the ``region`` columns (made here from :func:`forcedist.regions.region_columns`, as the
study's column set writes them), and the page in headless Chromium.
"""

from __future__ import annotations

import html
import json
import shutil
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from reports.report_helpers import (
    assert_screenshot_within,
    cells,
    chromium,
    console_messages,
    page_ids,
    probe,
    strip_meta,
    table_rows,
)

from forcedist.cli import main
from forcedist.regions import region_columns
from forcedist.reports import regions as report_regions
from forcedist.reports.data import REGION_COLUMNS, fmt, load_report_data, pct
from forcedist.reports.report import render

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
method = "interaction-lp"
friction = ["pyramid"]
norms = ["inf"]
solvers = ["highs"]

[[formulations]]
method = "min-max-force"
friction = ["pyramid", "cone"]
norms = ["inf"]
options = { tie_break = true }

[[formulations]]
method = "max-margin"
friction = ["pyramid"]
solvers = ["highs"]

[[formulations]]
method = "feasibility"
friction = ["pyramid", "cone"]

[[formulations]]
method = "variable-compliance"
friction = ["pyramid"]
"""


@pytest.fixture(scope="module")
def real_study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("e2e")
    spec = folder / "report-e2e.toml"
    spec.write_text(SPEC)
    out = folder / "out"
    assert main(["study", str(spec), "--out", str(out), "--workers", "0"]) == 0
    return out


@pytest.fixture(scope="module")
def with_regions(real_study: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The same study with the ``region`` columns, filled for its first (only) case."""
    from forcedist.studies.cases import plan_cases
    from forcedist.studies.spec import load_spec

    meta = json.loads((real_study / "meta.json").read_text())
    case = plan_cases(load_spec(meta["spec"]["source"]))[0]
    stances = case.stances()
    table = pd.read_parquet(real_study / "results.parquet")
    found = {(i, f): region_columns(s, friction=f) for i, s in enumerate(stances)
             for f in ("pyramid", "cone")}
    empty = {"region_status": "", "region_area_m2": np.nan, "region_outer_area_m2": np.nan,
             "com_margin_m": np.nan, "region_solves": -1, "region_converged": False}
    values = [found.get((sid, f), empty) if c == case.name else empty
              for c, sid, f in zip(table["case"], table["stance_id"], table["friction"],
                                   strict=True)]
    for column in REGION_COLUMNS:
        table[column] = [v[column] for v in values]
    folder = tmp_path_factory.mktemp("regions")
    table.astype({"region_solves": "int64", "region_converged": "bool"}).to_parquet(
        folder / "results.parquet", index=False)
    shutil.copy(real_study / "meta.json", folder / "meta.json")
    render(folder)
    return folder


def test_study_ends_with_a_report_of_its_table(real_study: Path) -> None:
    page = (real_study / "index.html").read_text()
    table = pd.read_parquet(real_study / "results.parquet")
    assert (real_study / "summary.md").is_file()
    assert page.count('data-figure="fig4-force"') == 1
    variants = {(m, f, n) for m, f, n in zip(table["method"], table["friction"], table["norm"],
                                             strict=True)}
    panels = page.count('<div class="variant" id="variant-')
    assert panels == len(variants) == 8
    # the overview's peak force of method (a), recomputed from the table
    peak_load = table["load"].max()
    eq = table[table["method"] == "equilibrating"]
    overview = cells(page, "overview", "peak force / peak load")
    assert overview["(a) equilibrating"] == fmt(eq["max_force"].max() / peak_load)
    assert cells(page, "overview", "peak epsilon")["(a) equilibrating"] == fmt(
        eq["max_friction_ratio"].max())
    # Table 2: method (c) measured with 4 and 5 legs, beside the paper's 0.647 s and 1.13 s
    solver = next(v for k, v in cells(page, "table2", "solver").items() if k.startswith("(c)"))
    mmf = table[(table["method"] == "min-max-force") & (table["friction"] == "pyramid")
                & (table["solver"] == solver)]
    for n, col in ((4, "solve 4 legs (ms)"), (5, "solve 5 legs (ms)")):
        row = next(v for k, v in cells(page, "table2", col).items() if k.startswith("(c)"))
        assert row == fmt(1e3 * mmf.loc[mmf["n_support"] == n, "solve_time_s"].median())
    # the pyramid is inscribed in the cone: it never accepts what the cone rejects
    pc = {(r[0], r[2]): r for r in table_rows(page, "pyramid-cone")}
    assert pc[("min-max-force", "pyramid")][12] == "0"
    # a tighter feasible set cannot lower the minimum (1 mN of solver tolerance)
    assert float(pc[("min-max-force", "pyramid")][7]) >= -1e-3
    # the paper's claims are checked on this ASV case; Table 2's ratios are the claims'
    claims = cells(page, "claims", "forcedist")
    ratio = next(v for k, v in cells(page, "table2", "ours / (a)").items() if k.startswith("(c)"))
    assert claims["Table 2: average time of (c) over that of (a)"] == ratio
    ids = page_ids(page).ids
    assert len(ids) == len(set(ids))


def test_certified_rates_match_the_extras(real_study: Path) -> None:
    page = (real_study / "index.html").read_text()
    table = pd.read_parquet(real_study / "results.parquet")
    rows = table[(table["method"] == "min-max-force") & (table["friction"] == "pyramid")]
    certified = rows["extras"].map(lambda e: "certified_by" in json.loads(e)) & (
        rows["status"] == "optimal")
    assert cells(page, "overview", "certified, all solvers (%)")["(c) min-max-force"] == pct(
        certified.mean())


def test_rerender_changes_only_the_header(real_study: Path, tmp_path: Path) -> None:
    first = (real_study / "index.html").read_text()
    render(real_study, tmp_path)
    assert strip_meta(first) == strip_meta((tmp_path / "index.html").read_text())


def test_support_regions_from_the_region_columns(with_regions: Path) -> None:
    page = (with_regions / "index.html").read_text()
    table = pd.read_parquet(with_regions / "results.parquet")
    assert page.count('data-figure="regions"') == 1 and page.count('data-figure="margins"') == 1
    assert "from the table's region columns" in html.unescape(page)
    per = table[table["region_status"] == "ok"].drop_duplicates(["stance_id", "friction"])
    area = per.pivot(index="stance_id", columns="friction", values="region_area_m2")
    lost = 1.0 - area["pyramid"] / area["cone"]
    loss = {r[0]: r for r in table_rows(page, "region-loss")}
    assert loss["pyramid"][1] == str(len(area))
    assert loss["pyramid"][5] == pct(lost.median())
    assert loss["pyramid"][6] == pct(lost.min()) and loss["pyramid"][7] == pct(lost.max())
    assert loss["cone"][5] == "0"
    margin = per[per["friction"] == "pyramid"]["com_margin_m"].min()
    assert loss["pyramid"][8] == fmt(100 * margin)
    assert (lost > 0).all()  # the pyramid is inscribed in the cone: its region is smaller


def test_the_region_section_takes_under_5_s(with_regions: Path, real_study: Path) -> None:
    for folder in (with_regions, real_study):  # from the columns, and computed here
        data = load_report_data(folder)
        inputs = report_regions.region_inputs(data)
        start = time.perf_counter()
        section = report_regions.region_section(inputs)
        elapsed = time.perf_counter() - start
        assert len(section.instants) >= 3 and all(len(r) == 4 for _, r in section.instants)
        assert elapsed < 5.0, f"{folder.name}: {elapsed:.1f} s"


def test_browser_loads_the_page_and_draws_every_figure(with_regions: Path,
                                                       tmp_path: Path) -> None:
    page = with_regions / "index.html"
    text = page.read_text()
    found = probe(page, tmp_path)
    assert found["load"] < 5000, found["load"]  # ms, from navigation to the load event
    shown = [b.split(",") for b in found["shown"]]
    svgs = int(text.split('name="forcedist-figures" content="')[1].split('"')[0])
    hidden = text.count('<figure class="variant-figure"') - 1  # one variant shown at a time
    assert len(shown) == svgs - hidden and all(b[1] == "1" for b in shown), shown
    drawn = {b[0] for b in shown}
    assert {"fig4", "regions", "margins", "table2-ratios", "variant-figure"} <= drawn
    # every variant, chosen in turn: its panel shows, its figure (when it has one) draws
    assert len(found["variants"]) == text.count('<div class="variant" id="variant-')
    for variant, seen in found["variants"].items():
        assert seen["visible"], variant
        if seen["figure"] is not None:
            assert seen["figure"][0] > 300 and seen["figure"][1] > 150, variant
    assert_screenshot_within(page, tmp_path, 10.0)


def test_console_check_catches_an_error(tmp_path: Path) -> None:
    page = tmp_path / "bad.html"
    page.write_text('<!DOCTYPE html><html><head><link rel="icon" href="data:,"></head>'
                    '<body><img src="missing.png"><script>console.error("boom")</script>'
                    "</body></html>")
    out = chromium("--dump-dom", page.as_uri())
    assert any("boom" in line for line in console_messages(out.stderr)), out.stderr[-2000:]
