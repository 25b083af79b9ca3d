"""The study report from a small synthetic results table (tests/reports/report_helpers.py).

Every number on the page is recomputed here from the table with pandas (or by brute
force over pairs of rows) and compared with what the page shows, formatted alike.
"""

from __future__ import annotations

import html
import itertools
import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from reports.report_helpers import (
    CASES,
    FAILED,
    FORCE_GAP,
    LEGS,
    OBJECTIVE_GAP,
    REJECTED,
    STANCES,
    UNCERTIFIED,
    cells,
    page_ids,
    strip_meta,
    synthetic_table,
    table_columns,
    table_rows,
    write_study,
)

from forcedist.errors import InputError
from forcedist.reports import data as report_data
from forcedist.reports.data import REFERENCE_SOLVERS, fmt, pct
from forcedist.reports.report import render

PEAK_FRACTION = "peak force / peak load"


@pytest.fixture(scope="module")
def table() -> pd.DataFrame:
    return synthetic_table()


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory, table: pd.DataFrame) -> Path:
    folder = write_study(tmp_path_factory.mktemp("tiny"), table)
    render(folder)
    return folder


@pytest.fixture(scope="module")
def page(study: Path) -> str:
    return (study / "index.html").read_text()


def _default(table: pd.DataFrame) -> pd.DataFrame:
    return table[(table["settings"] == "default") & (table["repeat"] == 0)]


def _reference(table: pd.DataFrame, method: str, friction: str, norm: str) -> str:
    """The reference solver by the report's rule, recomputed: most verified, then preference."""
    rows = _default(table)
    rows = rows[(rows["method"] == method) & (rows["friction"] == friction)
                & (rows["norm"] == norm)]
    verified = rows.groupby("solver")["verified"].sum()
    return min(verified.index, key=lambda s: (-verified[s], REFERENCE_SOLVERS.index(s)
                                              if s in REFERENCE_SOLVERS else 9, s))


def test_page_is_self_contained_and_each_variant_drawn_once(page: str,
                                                            table: pd.DataFrame) -> None:
    links = re.findall(r"""\b(?:src|href)\s*=\s*["']([^"']*)["']""", page)
    assert links, "the page has internal links (navigation)"
    external = [u for u in links if re.match(r"^([a-z][a-z0-9+.-]*:|//)", u, re.I)
                and not u.startswith("data:")]
    assert external == []
    assert "<script" not in page and "@import" not in page
    assert set(re.findall(r"""https?://[^"'<> ]*""", page)) <= {
        "http://www.w3.org/2000/svg", "http://www.w3.org/1999/xlink"}
    # Fig. 4: the paper's six methods in one grid (force and epsilon), then every other
    # variant of the first case drawn once, the six linked to Fig. 4
    assert page.count('data-figure="fig4-force"') == page.count('data-figure="fig4-epsilon"') == 1
    first = table[table["case"] == table["case"].iloc[0]]
    variants = {report_data.variant_label(m, f, n) for m, f, n in
                zip(first["method"], first["friction"], first["norm"], strict=True)}
    drawn = re.findall(r'<figure class="variant-figure" data-variant="([^"]+)"', page)
    linked = re.findall(r'<div class="variant" id="variant-\d+" data-variant="([^"]+)">'
                        r"<h3>[^<]*</h3><p class=\"note\">[^<]*Drawn in", page)
    assert len(drawn) == len(set(drawn)) and not set(drawn) & set(linked)
    assert set(drawn) | set(linked) == variants and len(linked) == 6
    assert {"min-max-force / cone / inf-norm", "feasibility / cone"} == set(drawn)
    svgs = page.count("<svg")
    assert f'<meta name="forcedist-figures" content="{svgs}">' in page


def test_no_element_id_repeats_and_every_reference_resolves(page: str) -> None:
    parsed = page_ids(page)
    repeated = sorted({i for i in parsed.ids if parsed.ids.count(i) > 1})
    assert repeated == []
    assert len(parsed.ids) > 50  # the SVGs keep the ids their clip paths refer to
    assert set(parsed.refs) <= set(parsed.ids) | {"summary.md"}


def test_overview_numbers(page: str, table: pd.DataFrame) -> None:
    default = _default(table)
    peaks = table.groupby("case")["load"].max()
    columns = table_columns(page, "overview")
    rows = {r[0]: dict(zip(columns, r, strict=True)) for r in table_rows(page, "overview")}
    assert list(rows)[:6] == ["(a) equilibrating", "(b) interaction-lp", "(c) min-max-force",
                              "(d) max-margin", "(e) feasibility", "(f) variable-compliance"]
    for name, (method, friction, norm) in {
            "(c) min-max-force": ("min-max-force", "pyramid", "inf"),
            "(b) interaction-lp": ("interaction-lp", "pyramid", "inf"),
            "(a) equilibrating": ("equilibrating", "pyramid", "")}.items():
        solver = _reference(table, method, friction, norm)
        every = default[(default["method"] == method) & (default["friction"] == friction)
                        & (default["norm"] == norm)]
        ref = every[every["solver"] == solver]
        row = rows[name]
        assert row["reference solver"] == (solver or "closed form")
        assert row["norm"] == (norm or "-") and row["friction"] == friction
        assert row[PEAK_FRACTION] == fmt((ref["max_force"] / ref["case"].map(peaks)).max())
        assert row["peak epsilon"] == fmt(ref["max_friction_ratio"].max())
        timed = table[(table["settings"] == "default") & (table["method"] == method)
                      & (table["friction"] == friction) & (table["norm"] == norm)
                      & (table["solver"] == solver)]
        assert row["median solve (ms)"] == fmt(1e3 * timed["solve_time_s"].median())
        assert row["verified (%)"] == pct(ref["verified"].mean())
        assert row["verified, all solvers (%)"] == pct(every["verified"].mean())
        if solver:
            certified = ref["extras"].str.contains('"certified_by"') & (ref["status"]
                                                                        == "optimal")
            assert row["certified (%)"] == pct(certified.mean())
        else:
            assert row["certified (%)"] == "-"  # a closed form has no certificate
    # interaction-lp/highs lacks one certificate: the all-solver rate says so
    b = default[default["method"] == "interaction-lp"]
    certified = b["extras"].str.contains('"certified_by"') & (b["status"] == "optimal")
    assert rows["(b) interaction-lp"]["certified, all solvers (%)"] == pct(certified.mean())
    assert certified.mean() < b["status"].eq("optimal").mean()


def _mean_total(rows: pd.DataFrame) -> float:
    return float((rows["build_time_s"] + rows["solve_time_s"]).mean())


def test_table2_and_the_claims_page_show_the_same_ratios(page: str,
                                                         table: pd.DataFrame) -> None:
    every = table[table["settings"] == "default"]
    averages = {}
    for scheme, (method, norm) in {"a": ("equilibrating", ""), "b": ("interaction-lp", "inf"),
                                   "c": ("min-max-force", "inf"), "d": ("max-margin", ""),
                                   "e": ("feasibility", ""),
                                   "f": ("variable-compliance", "")}.items():
        solver = _reference(table, method, "pyramid", norm)
        rows = every[(every["method"] == method) & (every["friction"] == "pyramid")
                     & (every["norm"] == norm) & (every["solver"] == solver)]
        averages[scheme] = _mean_total(rows)
        t4 = rows[rows["n_support"] == 4]
        assert cells(page, "table2", "solve 4 legs (ms)")[next(
            k for k in cells(page, "table2", "solver") if k.startswith(f"({scheme})"))] == fmt(
            1e3 * t4["solve_time_s"].median())
    ours_a = {k[1]: v for k, v in cells(page, "table2", "ours / (a)").items()}
    ours_c = {k[1]: v for k, v in cells(page, "table2", "ours / (c)").items()}
    claims = cells(page, "claims", "forcedist")
    for num, den in (("b", "c"), ("d", "c"), ("e", "c"), ("c", "a"), ("f", "a")):
        expected = fmt(averages[num] / averages[den])
        table2 = (ours_a if den == "a" else ours_c)[num]
        claim = claims[f"Table 2: average time of ({num}) over that of ({den})"]
        assert table2 == claim == expected, (num, den, table2, claim, expected)
    # the paper's own ratios, from its Table 2 averages
    assert cells(page, "claims", "paper")["Table 2: average time of (c) over that of (a)"] == \
        fmt(0.794 / 0.018)


def test_claims_have_one_unit_each(page: str) -> None:
    columns = table_columns(page, "claims")
    assert columns == ["claim", "unit", "paper", "forcedist", "band", "verdict", "why"]
    rows = table_rows(page, "claims")
    assert all(r[1] and r[1] != "-" for r in rows)
    c = next(r for r in rows if r[0].startswith("(c) minimising the largest component"))
    assert c[1] == "ratio (c)/(a) of peak forces" and c[2].startswith("< 0.875")
    assert "The paper's number 0.875 is" in c[6]   # ours beside the paper's, in the why
    stable = next(r for r in rows if r[0].startswith("(e)"))
    assert stable[1] == "% of stances found feasible" and stable[2].startswith("100")
    # the pyramid rejects one of the seven stances of each synthetic seed: 6 / 7
    assert stable[3] == f"{100 * 6 / 7:.3g} on every seed"


def _pairwise(rows: pd.DataFrame, value: str, scale: float) -> float:
    """The largest relative difference over every pair of rows (brute force)."""
    best = 0.0
    for a, b in itertools.combinations(rows[value].to_numpy(dtype=float), 2):
        if np.isfinite(a) and np.isfinite(b):
            best = max(best, abs(a - b) / max(abs(a), abs(b), scale))
    return best


def test_agreement_against_every_pair_of_rows(page: str, table: pd.DataFrame) -> None:
    default = _default(table)
    solved = default[(default["solver"] != "") & (default["status"] == "optimal")]
    columns = table_columns(page, "agreement")
    shown = {r[0]: dict(zip(columns, r, strict=True)) for r in table_rows(page, "agreement")}
    comps = [f"{q}.{leg}" for leg in LEGS for q in ("fx", "fy", "fz")]
    breaking = []
    for (m, f, n), rows in solved.groupby(["method", "friction", "norm"]):
        variant = report_data.variant_label(m, f, n)
        worst_obj = worst_force = 0.0
        compared = 0
        for _, stance in rows.groupby(["case", "stance_id"]):
            if len(stance) < 2:
                continue
            compared += 1
            worst_obj = max(worst_obj, _pairwise(stance, "objective",
                                                      1e-2 * stance["load"].iloc[0]))
            for c in comps:
                worst_force = max(worst_force, _pairwise(stance, c, stance["load"].iloc[0]))
        row = shown[variant]
        assert int(row["stances compared"]) == compared
        if compared:
            assert row["objective: largest relative difference"] == fmt(worst_obj), variant
            assert row["forces: largest relative difference"] == fmt(worst_force), variant
            if max(worst_obj, worst_force) > 1e-5:
                breaking.append(variant)
    gap = shown["min-max-force / pyramid / inf-norm"]
    assert "#3: highs vs clarabel" in gap["where (solvers)"]
    assert gap["objective: absolute"] == fmt(OBJECTIVE_GAP)
    assert gap["forces: absolute (N)"] == fmt(FORCE_GAP) and "fx.L2" in gap["where (component)"]
    assert gap["objective within 1e-05"] == "no"
    assert shown["feasibility / pyramid"]["stances with differing statuses"] == str(len(CASES))
    verdict = re.search(r'<p class="verdict fails">(.*?)</p>', page, re.S)
    assert verdict is not None and "does not hold" in verdict.group(1)
    assert breaking == ["min-max-force / pyramid / inf-norm"]
    assert "min-max-force / pyramid / inf-norm" in verdict.group(1)


def test_pyramid_vs_cone_at_one_norm(page: str, table: pd.DataFrame) -> None:
    default = _default(table)
    rows = {(r[0], r[1], r[2]): r for r in table_rows(page, "pyramid-cone")}
    assert set(rows) == {("min-max-force", "inf", "pyramid"), ("feasibility", "-", "pyramid")}
    mmf = rows[("min-max-force", "inf", "pyramid")]
    columns = table_columns(page, "pyramid-cone")
    mmf_row = dict(zip(columns, mmf, strict=True))
    lin = default[(default["method"] == "min-max-force") & (default["friction"] == "pyramid")
                  & (default["solver"] == _reference(table, "min-max-force", "pyramid", "inf"))]
    cone = default[(default["method"] == "min-max-force") & (default["friction"] == "cone")]
    both = lin.merge(cone, on=["case", "stance_id"], suffixes=("_l", "_c"))
    ok = both[(both["status_l"] == "optimal") & (both["status_c"] == "optimal")]
    diff = ok["objective_l"] - ok["objective_c"]
    assert mmf_row["both optimal"] == str(len(ok)) == str(len(CASES) * (len(STANCES) - 1))
    assert mmf_row["median difference"] == fmt(diff.median())
    assert mmf_row["largest |difference|"] == fmt(diff.abs().max())
    assert mmf_row["median relative"] == fmt((diff / ok["objective_c"].abs()).median())
    assert mmf_row["rejected, cone accepts"] == str(len(CASES))  # stance REJECTED per case
    assert mmf_row["accepted, cone rejects"] == "0"
    assert mmf_row["tie-break (lin / cone)"] == "100 % / 100 %"
    assert REJECTED in set(both.loc[both["status_l"] == "infeasible", "stance_id"])


def test_failures_grouped_by_reason(page: str) -> None:
    rows = table_rows(page, "failures")
    assert rows == [["highs", "feasibility / pyramid", "error",
                     f"SolverError: solver highs: boom {FAILED}.0", str(len(CASES))]]


def test_second_settings_profile_does_not_leak(page: str, table: pd.DataFrame) -> None:
    assert "Settings profile shown: &#x27;default&#x27;" in page
    high = table[table["settings"] == "high_accuracy"]
    assert high["objective"].min() > 100  # its objectives are 100 N off: none on the page
    agreement = cells(page, "agreement", "objective: absolute")
    assert float(agreement["min-max-force / pyramid / inf-norm"]) < 1.0


def test_summary_md_has_the_same_numbers(study: Path, page: str) -> None:
    md = (study / "summary.md").read_text()
    for key in ("overview", "table2", "claims", "agreement", "pyramid-cone"):
        for row in table_rows(page, key)[:3]:
            line = "| " + " | ".join(c.replace("|", "\\|") for c in row) + " |"
            assert line in md, (key, line)


def test_captions_and_claims_follow_the_robot(tmp_path: Path, page: str) -> None:
    assert "Paper (Fig. 4a, the ASV)" in page
    quad = write_study(tmp_path / "quad", synthetic_table(robot="quadruped"))
    other = render(quad).read_text()
    assert "Paper (Fig. 4" not in other
    assert not [q for q in report_data.PAPER_FIG4.values() if html.escape(q) in other]
    assert 'id="table-claims"' not in other
    text = html.unescape(other)
    assert "no case whose robot is the paper's ASV" in text
    assert "this study's robots: quadruped" in text


def test_render_twice_differs_only_in_header(study: Path, tmp_path: Path) -> None:
    meta = json.loads((study / "meta.json").read_text())
    meta.update(date="2027-01-01T00:00:00Z", machine={"cpu": "another machine"})
    shutil.copy(study / "results.parquet", tmp_path / "results.parquet")
    (tmp_path / "meta.json").write_text(json.dumps(meta))
    render(tmp_path)
    first, second = (study / "index.html").read_text(), (tmp_path / "index.html").read_text()
    assert first != second and "another machine" in second and "Study report: tiny" in first
    assert strip_meta(first) == strip_meta(second)
    md1, md2 = (study / "summary.md").read_text(), (tmp_path / "summary.md").read_text()
    assert md1 != md2 and strip_meta(md1) == strip_meta(md2)


def test_a_dataset_read_in_small_batches_gives_the_same_page(
        study: Path, table: pd.DataFrame, tmp_path: Path,
        monkeypatch: pytest.MonkeyPatch) -> None:
    # the table as a running study's dataset: parts of shuffled cells, read 13 rows a batch
    monkeypatch.setattr(report_data, "BATCH_ROWS", 13)
    folder = write_study(tmp_path / "parts", table, parts=5)
    shutil.copy(study / "meta.json", folder / "meta.json")
    assert not (folder / "results.parquet").exists()
    other = render(folder).read_text()
    assert strip_meta(other) == strip_meta((study / "index.html").read_text())


def test_claims_json_is_rendered(study: Path, tmp_path: Path) -> None:
    shutil.copy(study / "results.parquet", tmp_path / "results.parquet")
    claims = {"claims": [{"claim": "(c) peak force below (a)", "paper": "35 % vs 40 %",
                          "forcedist": "31 %", "holds": True, "note": "seed 0"}]}
    (tmp_path / "claims.json").write_text(json.dumps(claims))
    render(tmp_path)
    rows = table_rows((tmp_path / "index.html").read_text(), "claims")
    assert rows == [["(c) peak force below (a)", "-", "35 % vs 40 %", "31 %", "-", "holds",
                     "seed 0"]]
    assert "(c) peak force below (a)" in (tmp_path / "summary.md").read_text()
    (tmp_path / "claims.json").write_text('{"claims": {"not": "a list"}}')
    with pytest.raises(InputError, match="claims.json: expected"):
        render(tmp_path)


def test_report_command_says_what_it_does(study: Path, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    from forcedist.cli import main

    rows = len(synthetic_table())
    assert main(["report", str(study), "--out", str(tmp_path / "page")]) == 0
    captured = capsys.readouterr()
    assert (tmp_path / "page" / "index.html").is_file()
    assert "index.html" in captured.out
    assert f"report: loading {rows:,} rows" in captured.err
    assert "report: drawing Fig. 4" in captured.err
    size = (tmp_path / "page" / "index.html").stat().st_size / 1e6
    assert f"report: writing index.html ({size:.1f} MB)" in captured.err
    assert re.search(r"report: done in \d+\.\d s", captured.err)
    assert "Traceback" not in captured.err and "Warning" not in captured.err
    assert main(["report", str(tmp_path / "nothing-here")]) == 2
    assert "no such folder" in capsys.readouterr().err


def test_certified_and_uncertified_rows_are_told_apart(table: pd.DataFrame,
                                                       tmp_path: Path) -> None:
    folder = write_study(tmp_path / "c", table)
    data = report_data.load_report_data(folder)
    b = data.table[(data.table["method"] == "interaction-lp")
                   & (data.table["solver"] == "highs") & (data.table["repeat"] == 0)]
    keys = zip(b["case"].astype(str), b["stance_id"], strict=True)
    flags = dict(zip(keys, b["certified"], strict=True))
    for case in CASES:
        name = f"asv/{case}/wave"
        assert not flags[(name, UNCERTIFIED)] and not flags[(name, REJECTED)]
        assert flags[(name, 0)]
    assert math.isclose(data.table["certified"].mean(), (
        table["extras"].str.contains('"certified_by"') & (table["status"] == "optimal")).mean())
