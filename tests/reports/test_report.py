"""The study report from a small synthetic results table (the schema of helpers/schema.md).

The table is built here, independently of the runner, with known numbers:
an injected objective difference between two solvers, a stance the pyramid
rejects and the cone accepts, a failing solver, a second settings profile
whose numbers must not leak into the default tables.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from forcedist.errors import InputError
from forcedist.reports.data import fmt
from forcedist.reports.report import META_BEGIN, META_END, render

LEGS = ("L1", "L2", "L3", "R1", "R2", "R3")
FIVE = ("L1", "L2", "L3", "R1", "R2")
#: (t, event, event_leg, support) of the synthetic walk's stances.
STANCES = [
    (0.0, "grid", "", FIVE),
    (0.4, "liftoff-before", "L1", FIVE),
    (0.4, "liftoff-after", "L1", ("L2", "L3", "R1", "R2")),
    (0.9, "touchdown-before", "L1", ("L2", "L3", "R1", "R2")),
    (0.9, "touchdown-after", "L1", FIVE),
    (1.5, "liftoff-before", "R2", FIVE),
    (1.5, "liftoff-after", "R2", ("L1", "L2", "L3", "R1")),
    (2.0, "touchdown-after", "R2", FIVE),
]
#: (method, friction, norm, solver, settings) of the synthetic study.
VARIANTS = [
    ("equilibrating", "pyramid", "", "", "default"),
    ("min-max-force", "pyramid", "inf", "clarabel", "default"),
    ("min-max-force", "pyramid", "inf", "highs", "default"),
    ("min-max-force", "pyramid", "inf", "clarabel", "high_accuracy"),
    ("min-max-force", "cone", "inf", "clarabel", "default"),
    ("feasibility", "pyramid", "", "clarabel", "default"),
    ("feasibility", "pyramid", "", "highs", "default"),
    ("feasibility", "cone", "", "clarabel", "default"),
]
OBJECTIVE_GAP = 0.5     # N: highs vs clarabel on min-max-force/pyramid, stance 3
FORCE_GAP = 2.0         # N: highs vs clarabel, fx of leg L2, same stance
REJECTED = 6            # stance the pyramid calls infeasible, the cone optimal
FAILED = 5              # stance where highs raises on feasibility/pyramid


def _row(sid: int, variant: tuple[str, ...], repeat: int) -> dict[str, object]:
    method, friction, norm, solver, settings = variant
    t, event, leg, support = STANCES[sid]
    load = 31000.0 + 1000.0 * math.sin(sid)
    row: dict[str, object] = dict(
        study="tiny", case="asv/rough-0/wave", robot="asv", terrain="rough", seed=0,
        gait="wave", stance_id=sid, t=t, event=event, event_leg=leg, n_support=len(support),
        method=method, friction=friction, norm=norm, solver=solver, settings=settings,
        repeat=repeat, load=load, status="optimal", verified=True, objective=math.nan,
        message="", build_time_s=1e-3 if solver else 0.0,
        solve_time_s=1e-4 * (1 + sid) * (1 + repeat) * (10 if solver else 1),
        solver_version="1.0" if solver else "", extras="{}")
    rng = np.random.default_rng([sid, len(method), len(friction)])
    fn = load / len(support) * rng.uniform(0.7, 1.3, len(support))
    eps = rng.uniform(0.05, 0.5 if friction == "cone" else 0.28, len(support))
    for name in LEGS:
        for q in ("fx", "fy", "fz", "fn", "eps"):
            row[f"{q}.{name}"] = math.nan
    for name, n, e in zip(support, fn, eps, strict=True):
        row.update({f"fx.{name}": e * n, f"fy.{name}": 0.0, f"fz.{name}": n,
                    f"fn.{name}": n, f"eps.{name}": e})
    row.update(max_force=float(np.max(fn * np.hypot(1, eps))),
               sum_force=float(np.sum(fn * np.hypot(1, eps))),
               max_friction_ratio=float(eps.max()), min_normal_force=float(fn.min()),
               force_residual=1e-12, moment_residual=1e-12)
    if method == "min-max-force":
        row["objective"] = float(fn.max()) * (1.05 if friction == "pyramid" else 1.0)
        row["objective"] += (OBJECTIVE_GAP if solver == "highs" and sid == 3 else 0.0)
        row["objective"] += (100.0 if settings == "high_accuracy" else 0.0)
    if method == "feasibility":
        row["objective"] = 0.0
    if method == "min-max-force" and solver == "highs" and sid == 3:
        row["fx.L2"] = float(row["fx.L2"]) + FORCE_GAP  # type: ignore[arg-type]
    no_answer = None
    if friction == "pyramid" and method != "equilibrating" and sid == REJECTED:
        no_answer = ("infeasible", "")
    if method == "feasibility" and solver == "highs" and sid == FAILED:
        no_answer = ("error", "SolverError: solver highs: boom")
    if no_answer:
        row.update(status=no_answer[0], message=no_answer[1], verified=False,
                   objective=math.nan)
        for key in [k for k in row if k[:3] in ("fx.", "fy.", "fz.", "fn.", "eps")]:
            row[key] = math.nan
        for key in ("max_force", "sum_force", "max_friction_ratio", "min_normal_force",
                    "force_residual", "moment_residual"):
            row[key] = math.nan
    return row


def write_table(folder: Path) -> pd.DataFrame:
    """Write results.parquet, results.csv and meta.json of the synthetic study."""
    rows = [_row(sid, v, rep) for sid in range(len(STANCES)) for v in VARIANTS
            for rep in ((0, 1) if v[0] == "equilibrating" else (0,))]
    table = pd.DataFrame(rows)
    ints = ("seed", "stance_id", "n_support", "repeat")
    strings = [c for c in table.columns if table[c].dtype == object and c != "verified"]
    table = table.astype({**{c: "int64" for c in ints}, **{c: "str" for c in strings},
                          "verified": "bool"})
    keys = ["study", "case", "robot", "terrain", "seed", "gait", "stance_id", "t", "event",
            "event_leg", "n_support", "method", "friction", "norm", "solver", "settings",
            "repeat"]
    table = table.sort_values(keys, kind="stable").reset_index(drop=True)
    folder.mkdir(parents=True, exist_ok=True)
    table.to_parquet(folder / "results.parquet", index=False)
    table.to_csv(folder / "results.csv", index=False)
    meta = {"spec": {"name": "tiny", "sha256": "abc123"}, "date": "2026-12-13T11:00:00Z",
            "versions": {"forcedist": "0.1.0", "numpy": np.__version__},
            "machine": {"cpu": "test machine"}, "legs": {"asv": list(LEGS)}}
    (folder / "meta.json").write_text(json.dumps(meta))
    return table


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, pd.DataFrame]:
    folder = tmp_path_factory.mktemp("tiny")
    table = write_table(folder)
    render(folder)
    return folder, table


def _strip_meta(text: str) -> str:
    start, end = text.index(META_BEGIN), text.index(META_END)
    return text[:start] + text[end:]


def _table_rows(page: str, key: str) -> list[list[str]]:
    block = re.search(rf'<table id="table-{key}">(.*?)</table>', page, re.S)
    assert block is not None, key
    return [re.findall(r"<td[^>]*>(.*?)</td>", tr)
            for tr in re.findall(r"<tr>(.*?)</tr>", block.group(1), re.S)[1:]]


def test_page_is_self_contained_and_complete(study: tuple[Path, pd.DataFrame]) -> None:
    folder, _ = study
    page = (folder / "index.html").read_text()
    links = re.findall(r"""\b(?:src|href)\s*=\s*["']([^"']*)["']""", page)
    assert links, "the page has internal links (navigation)"
    external = [u for u in links if re.match(r"^([a-z][a-z0-9+.-]*:|//)", u, re.I)
                and not u.startswith("data:")]
    assert external == []
    assert "<script" not in page and "@import" not in page
    # no URL anywhere else either, apart from the SVG and XLink namespace names
    assert set(re.findall(r"""https?://[^"'<> ]*""", page)) <= {
        "http://www.w3.org/2000/svg", "http://www.w3.org/1999/xlink"}
    assert set(re.findall(r"url\((.)", page)) <= {"#"}  # SVG clip paths: internal ids
    variants = ["equilibrating / pyramid", "feasibility / cone", "feasibility / pyramid",
                "min-max-force / cone / inf-norm", "min-max-force / pyramid / inf-norm"]
    for kind in ("fig4-force", "fig4-epsilon"):
        found = re.findall(rf'<figure class="{kind}" data-variant="([^"]+)"><svg', page)
        assert sorted(found) == variants
    assert 'id="table-table2"' in page and 'id="table-timing"' in page
    assert page.count('<figure class="table2-ratios"><svg') == 1
    assert 'id="paper-claims"' in page and "claims cannot be checked here" in page
    assert "Settings profile shown: &#x27;default&#x27;" in page
    md = (folder / "summary.md").read_text()
    assert "Table 2" in md and "Pyramid vs cone" in md and "Solver agreement" in md


def test_numbers_match_the_table(study: tuple[Path, pd.DataFrame]) -> None:
    folder, table = study
    page = (folder / "index.html").read_text()
    default = table[(table["settings"] == "default") & (table["repeat"] == 0)]
    peak_load = table["load"].max()
    summary = {r[1]: r for r in _table_rows(page, "summary")}
    ref = default[(default["method"] == "min-max-force") & (default["friction"] == "pyramid")
                  & (default["solver"] == "clarabel")]
    assert summary["min-max-force / pyramid / inf-norm"][2] == "clarabel"
    assert summary["min-max-force / pyramid / inf-norm"][6] == fmt(ref["max_force"].max()
                                                                    / peak_load)
    assert summary["min-max-force / pyramid / inf-norm"][7] == fmt(
        ref["max_friction_ratio"].max())
    # feasibility/pyramid: highs failed once, so clarabel (more verified) is the reference
    assert summary["feasibility / pyramid"][2] == "clarabel"
    agreement = {r[0]: r for r in _table_rows(page, "agreement")}
    assert agreement["min-max-force / pyramid / inf-norm"][3] == fmt(OBJECTIVE_GAP)
    assert "#3" in agreement["min-max-force / pyramid / inf-norm"][5]
    assert agreement["feasibility / pyramid"][6] == "1"          # error vs optimal on #5
    assert agreement["min-max-force / pyramid / inf-norm"][7] == fmt(FORCE_GAP)
    assert agreement["feasibility / pyramid"][7] == "0"
    pc = {(r[0], r[2]): r for r in _table_rows(page, "pyramid-cone")}
    mmf = pc[("min-max-force", "pyramid")]
    assert mmf[9] == "1" and mmf[10] == "0" and mmf[4] == str(len(STANCES) - 1)
    assert pc[("feasibility", "pyramid")][9] == "1"
    cone = default[(default["method"] == "min-max-force") & (default["friction"] == "cone")]
    both = ref.merge(cone, on="stance_id").dropna(subset=["objective_x", "objective_y"])
    assert mmf[6] == fmt((both["objective_x"] - both["objective_y"]).abs().max())
    eq0 = default[default["method"] == "equilibrating"]
    caption = re.search(r'fig4-force" data-variant="equilibrating / pyramid">.*?'
                        r"<figcaption>(.*?)</figcaption>", page, re.S)
    assert caption is not None
    peak_fn = eq0[[f"fn.{leg}" for leg in LEGS]].max().max() / peak_load
    assert f"largest normal force {fmt(peak_fn)} of the peak load" in caption.group(1)
    assert "Paper (Fig. 4a): peak leg load 40 %" in caption.group(1)
    failures = _table_rows(page, "failures")
    assert failures == [["highs", "feasibility / pyramid", "error",
                         "SolverError: solver highs: boom", "1"]]
    t2 = {r[0][:3]: r for r in _table_rows(page, "table2")}
    eq = table[table["method"] == "equilibrating"]
    assert t2["(a)"][4] == fmt(1e3 * eq.loc[eq["n_support"] == 4, "solve_time_s"].median())
    assert t2["(a)"][6] == fmt(1e3 * eq.loc[eq["n_support"] == 5, "solve_time_s"].median())
    assert t2["(a)"][9] == "0.0200" and t2["(b)"][2] == "not run"
    assert t2["(c)"][3] == fmt(1e3 * ref.loc[ref["n_support"] == 4, "build_time_s"].max())
    ours_c = 1e3 * (ref["build_time_s"] + ref["solve_time_s"]).mean()
    ours_a = 1e3 * (eq["build_time_s"] + eq["solve_time_s"]).mean()
    assert t2["(c)"][11] == fmt(ours_c / ours_a) and t2["(c)"][12] == fmt(0.794 / 0.018)
    # highs failed once on feasibility/pyramid: the fastest verified solver is clarabel
    feas = default[(default["method"] == "feasibility") & (default["friction"] == "pyramid")
                   & (default["solver"] == "clarabel")]
    avg = 1e3 * (feas["build_time_s"] + feas["solve_time_s"]).mean()
    assert t2["(e)"][15] == f"clarabel: {fmt(avg)}" and t2["(a)"][15] == "-"


def test_render_twice_differs_only_in_header(study: tuple[Path, pd.DataFrame],
                                             tmp_path: Path) -> None:
    folder, _ = study
    meta = json.loads((folder / "meta.json").read_text())
    meta.update(date="2027-01-01T00:00:00Z", machine={"cpu": "another machine"})
    shutil.copy(folder / "results.parquet", tmp_path / "results.parquet")
    (tmp_path / "meta.json").write_text(json.dumps(meta))
    render(tmp_path)
    first, second = (folder / "index.html").read_text(), (tmp_path / "index.html").read_text()
    assert first != second and "another machine" in second and "Study report: tiny" in first
    assert _strip_meta(first) == _strip_meta(second)
    md1, md2 = (folder / "summary.md").read_text(), (tmp_path / "summary.md").read_text()
    assert md1 != md2 and _strip_meta(md1) == _strip_meta(md2)


def test_claims_json_is_rendered(study: tuple[Path, pd.DataFrame], tmp_path: Path) -> None:
    folder, _ = study
    shutil.copy(folder / "results.parquet", tmp_path / "results.parquet")
    claims = {"claims": [{"claim": "(c) peak force below (a)", "paper": "35 % vs 40 %",
                          "forcedist": "31 %", "holds": True, "note": "seed 0"}]}
    (tmp_path / "claims.json").write_text(json.dumps(claims))
    render(tmp_path)
    rows = _table_rows((tmp_path / "index.html").read_text(), "claims")
    assert rows == [["(c) peak force below (a)", "35 % vs 40 %", "31 %", "holds", "seed 0"]]
    assert "(c) peak force below (a)" in (tmp_path / "summary.md").read_text()
    (tmp_path / "claims.json").write_text('{"claims": {"not": "a list"}}')
    with pytest.raises(InputError, match="claims.json: expected"):
        render(tmp_path)


# ----- in a real browser -------------------------------------------------------
def chromium(*args: str) -> subprocess.CompletedProcess[str]:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("chromium not installed (make chromium installs Debian's package)")
    return subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu",
                           "--enable-logging=stderr", "--v=0", *args],
                          capture_output=True, text=True, timeout=60, check=False)


def console_messages(stderr: str) -> list[str]:
    """Lines of the page's console (Chromium logs them as ``CONSOLE``)."""
    return [line for line in stderr.splitlines() if ":CONSOLE" in line]


def test_console_check_catches_an_error(tmp_path: Path) -> None:
    page = tmp_path / "bad.html"
    page.write_text('<!DOCTYPE html><html><head><link rel="icon" href="data:,"></head>'
                    '<body><img src="missing.png"><script>console.error("boom")</script>'
                    "</body></html>")
    out = chromium("--dump-dom", page.as_uri())
    assert any("boom" in line for line in console_messages(out.stderr)), out.stderr[-2000:]


RECTS_SCRIPT = """<script>addEventListener("load", () => {
  const r = [...document.querySelectorAll("figure[class^=fig4] > svg")].map(e => {
    const b = e.getBoundingClientRect();
    return [b.left, b.top + scrollY, b.width, b.height].map(Math.round).join(",");
  });
  document.documentElement.setAttribute("data-rects", r.join(";"));
});</script>"""


def test_browser_loads_the_page_and_draws_the_plots(study: tuple[Path, pd.DataFrame],
                                                    tmp_path: Path) -> None:
    import matplotlib.image

    from forcedist.reports.figures import LEG_COLOURS

    folder, _ = study
    page = (folder / "index.html").read_text()
    size = "--window-size=1280,8000"
    dom = chromium(size, "--dump-dom", (folder / "index.html").as_uri())
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert console_messages(dom.stderr) == []
    assert dom.stdout.count("<svg") == page.count("<svg") == 11  # 10 Fig. 4 + Table 2
    # where the figures are: the same page plus a script that records their boxes
    probe = tmp_path / "index.html"
    probe.write_text(page.replace("</head>", RECTS_SCRIPT + "</head>"))
    rects_dom = chromium(size, "--dump-dom", probe.as_uri())
    found = re.search(r'data-rects="([^"]*)"', rects_dom.stdout)
    assert found is not None, rects_dom.stdout[:500]
    rects = [[int(v) for v in r.split(",")] for r in found.group(1).split(";")]
    assert len(rects) == 10
    shot = tmp_path / "page.png"
    out = chromium(size, f"--screenshot={shot}", "--hide-scrollbars",
                   (folder / "index.html").as_uri())
    assert console_messages(out.stderr) == [] and shot.is_file(), out.stderr[-2000:]
    rgb = matplotlib.image.imread(shot)[..., :3]
    colours = [np.array([int(c[k:k + 2], 16) / 255 for k in (1, 3, 5)]) for c in LEG_COLOURS]
    for left, top, width, height in rects:
        assert width > 300 and height > 120 and top + height <= rgb.shape[0]
        area = rgb[top:top + height, left:left + width]
        assert (area.min(axis=-1) < 0.9).mean() > 0.02     # drawn, not a blank box
        drawn = [int((np.abs(area - c).max(axis=-1) < 0.06).sum()) for c in colours[:5]]
        assert min(drawn) > 20, drawn                       # every supporting leg's curve


def test_report_command(study: tuple[Path, pd.DataFrame], tmp_path: Path,
                        capsys: pytest.CaptureFixture[str]) -> None:
    from forcedist.cli import main

    folder, _ = study
    assert main(["report", str(folder), "--out", str(tmp_path / "page")]) == 0
    assert (tmp_path / "page" / "index.html").is_file()
    assert "index.html" in capsys.readouterr().out
    assert main(["report", str(tmp_path / "nothing-here")]) == 2
    assert "no results.parquet" in capsys.readouterr().err
