"""Helpers of the report tests: a synthetic results table, its folder, page parsers, Chromium.

The synthetic table is built here, independently of the runner, with known numbers:
the paper's six methods under the pyramid, an injected objective and force difference
between two solvers, a stance the pyramid rejects and the cone accepts, a failing
solver, an uncertified answer, a second settings profile whose numbers must not leak
into the default tables.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import time
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

from forcedist.studies.results import schema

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
    ("interaction-lp", "pyramid", "inf", "clarabel", "default"),
    ("interaction-lp", "pyramid", "inf", "highs", "default"),
    ("min-max-force", "pyramid", "inf", "clarabel", "default"),
    ("min-max-force", "pyramid", "inf", "highs", "default"),
    ("min-max-force", "pyramid", "inf", "clarabel", "high_accuracy"),
    ("min-max-force", "cone", "inf", "clarabel", "default"),
    ("max-margin", "pyramid", "", "highs", "default"),
    ("feasibility", "pyramid", "", "clarabel", "default"),
    ("feasibility", "pyramid", "", "highs", "default"),
    ("feasibility", "cone", "", "clarabel", "default"),
    ("variable-compliance", "pyramid", "", "", "default"),
]
CASES = ("rough-0", "rough-1")
OBJECTIVE_GAP = 0.5     # N: highs vs clarabel on min-max-force/pyramid, stance 3
FORCE_GAP = 2.0         # N: highs vs clarabel, fx of leg L2, same stance
REJECTED = 6            # stance the pyramid calls infeasible, the cone optimal
FAILED = 5              # stance where highs raises on feasibility/pyramid
UNCERTIFIED = 2         # stance where interaction-lp/highs has no certificate


def _row(case: str, sid: int, variant: tuple[str, ...], repeat: int,
         robot: str) -> dict[str, object]:
    method, friction, norm, solver, settings = variant
    terrain, seed = case.split("-")
    t, event, leg, support = STANCES[sid]
    load = 31000.0 + 1000.0 * math.sin(sid) + 10.0 * int(seed)
    extras = "{}" if not solver else json.dumps(
        {"certified_by": f"{solver} (duals)", "tie_break": {"solver": "native:daqp"}})
    if method == "interaction-lp" and solver == "highs" and sid == UNCERTIFIED:
        extras = json.dumps({"kkt": {"certified": False}})
    row: dict[str, object] = dict(
        study="tiny", case=f"{robot}/{case}/wave", robot=robot, terrain=terrain,
        seed=int(seed), gait="wave", stance_id=sid, t=t, event=event, event_leg=leg,
        n_support=len(support), method=method, friction=friction, norm=norm, solver=solver,
        settings=settings, route=solver, repeat=repeat, load=load, status="optimal", verified=True,
        objective=math.nan, message="", build_time_s=1e-3 if solver else 0.0,
        solve_time_s=1e-4 * (1 + sid) * (1 + repeat) * (10 if solver else 1)
        * (1 + 0.3 * len(method)) * (1.2 if solver == "highs" else 1.0),
        solver_version="1.0" if solver else "", extras=extras, extras_times="{}")
    rng = np.random.default_rng([sid, len(method), len(friction), int(seed)])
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
    if method in ("min-max-force", "interaction-lp", "max-margin"):
        row["objective"] = float(fn.max()) * (1.05 if friction == "pyramid" else 1.0)
        row["objective"] += (OBJECTIVE_GAP if method == "min-max-force" and solver == "highs"
                             and sid == 3 else 0.0)
        row["objective"] += (100.0 if settings == "high_accuracy" else 0.0)
    if method == "feasibility":
        row["objective"] = 0.0
    if method == "min-max-force" and solver == "highs" and sid == 3:
        row["fx.L2"] = float(row["fx.L2"]) + FORCE_GAP  # type: ignore[arg-type]
    no_answer = None
    if friction == "pyramid" and solver and sid == REJECTED:
        no_answer = ("infeasible", "")
    if method == "feasibility" and solver == "highs" and sid == FAILED:
        no_answer = ("error", f"SolverError: solver highs: boom {sid}.{seed}")
    if no_answer:
        row.update(status=no_answer[0], message=no_answer[1], verified=False,
                   objective=math.nan, extras="{}")
        for key in [k for k in row if k[:3] in ("fx.", "fy.", "fz.", "fn.", "eps")]:
            row[key] = math.nan
        for key in ("max_force", "sum_force", "max_friction_ratio", "min_normal_force",
                    "force_residual", "moment_residual"):
            row[key] = math.nan
    return row


def synthetic_table(robot: str = "asv") -> pd.DataFrame:
    """The synthetic study's table, declared dtypes, sorted as a compacted table is."""
    rows = [_row(case, sid, v, rep, robot) for case in CASES for sid in range(len(STANCES))
            for v in VARIANTS for rep in ((0, 1) if v[0] == "equilibrating" else (0,))]
    table = pd.DataFrame(rows)
    declared = schema(LEGS)
    table = table[list(declared)]
    table = table.astype({c: ("str" if t == "str" else t) for c, t in declared.items()})
    keys = ["study", "case", "robot", "terrain", "seed", "gait", "stance_id", "t", "event",
            "event_leg", "n_support", "method", "friction", "norm", "solver", "settings",
            "repeat"]
    return table.sort_values(keys, kind="stable").reset_index(drop=True)


def write_study(folder: Path, table: pd.DataFrame, *, meta: dict | None = None,
                parts: int = 0) -> Path:
    """A study folder: ``results.parquet`` (``parts=0``) or a dataset of ``parts`` parts.

    Parts hold the table's cells in a shuffled order (rows in completion order, as a
    running study's dataset has them).
    """
    from forcedist.studies.dataset import DatasetWriter, conform, open_dataset

    folder.mkdir(parents=True, exist_ok=True)
    extra = {c: t for c, t in _dtypes(table).items() if c not in schema(LEGS)}
    columns = {**schema(LEGS), **extra}
    if parts:
        manifest = open_dataset(folder / "results", columns)
        writer = DatasetWriter(manifest, columns, part_rows=10**9, flush_s=1e9)
        cell = ["case", "method", "friction", "norm", "solver", "settings", "repeat"]
        groups = list(table.groupby(cell, sort=True))
        order = np.random.default_rng(7).permutation(len(groups))
        for chunk in np.array_split(order, parts):
            for i in chunk:
                key, rows = groups[i]
                arrow = pa.Table.from_pandas(rows[list(columns)], preserve_index=False)
                writer.add(conform(arrow, columns), [tuple(key)])
            writer.flush()
    else:
        table.to_parquet(folder / "results.parquet", index=False)
    base = {"spec": {"name": "tiny", "sha256": "abc123"}, "date": "2026-12-13T11:00:00Z",
            "versions": {"forcedist": "0.1.0", "numpy": np.__version__},
            "machine": {"cpu": "test machine"}, "legs": {"asv": list(LEGS)}}
    (folder / "meta.json").write_text(json.dumps(meta if meta is not None else base))
    return folder


def _dtypes(table: pd.DataFrame) -> dict[str, str]:
    out = {}
    for c, d in table.dtypes.items():
        kind = str(d)
        out[str(c)] = ("bool" if kind == "bool" else "int64" if kind.startswith("int")
                       else "float64" if kind.startswith("float") else "str")
    return out


# ----- the page -------------------------------------------------------------------
def table_rows(page: str, key: str) -> list[list[str]]:
    """The body rows of the page's table ``table-KEY``, as cell texts (HTML-unescaped)."""
    import html

    block = re.search(rf'<table id="table-{re.escape(key)}">(.*?)</table>', page, re.S)
    assert block is not None, key
    return [[html.unescape(c) for c in re.findall(r"<td[^>]*>(.*?)</td>", tr, re.S)]
            for tr in re.findall(r"<tr>(.*?)</tr>", block.group(1), re.S)[1:]]


def table_columns(page: str, key: str) -> list[str]:
    """The header cells of the page's table ``table-KEY``."""
    import html

    block = re.search(rf'<table id="table-{re.escape(key)}"><thead><tr>(.*?)</tr>', page, re.S)
    assert block is not None, key
    return [html.unescape(c) for c in re.findall(r"<th>(.*?)</th>", block.group(1))]


def cells(page: str, key: str, column: str) -> dict[str, str]:
    """One column of a table by its first cell."""
    at = table_columns(page, key).index(column)
    return {r[0]: r[at] for r in table_rows(page, key)}


class IdParser(HTMLParser):
    """Every ``id`` attribute of a page (HTML and inline SVG alike), and every reference."""

    def __init__(self) -> None:
        super().__init__()
        self.ids: list[str] = []
        self.refs: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        for name, value in attrs:
            if value is None:
                continue
            if name == "id":
                self.ids.append(value)
            if name in ("href", "xlink:href") and value.startswith("#"):
                self.refs.append(value[1:])
            for ref in re.findall(r"url\(#([^)]+)\)", value):
                self.refs.append(ref)

    handle_startendtag = handle_starttag


def page_ids(page: str) -> IdParser:
    """Parse a page's ids and internal references with :mod:`html.parser`."""
    parser = IdParser()
    parser.feed(page)
    parser.close()
    return parser


def strip_meta(text: str) -> str:
    """The page without its run-metadata header."""
    from forcedist.reports.report import META_BEGIN, META_END

    start, end = text.index(META_BEGIN), text.index(META_END)
    return text[:start] + text[end:]


# ----- in a real browser -------------------------------------------------------------
def chromium(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    """Headless Chromium (skips when it is not installed)."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("chromium not installed (make chromium installs Debian's package)")
    return subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu",
                           "--enable-logging=stderr", "--v=0", *args],
                          capture_output=True, text=True, timeout=timeout, check=False)


def console_messages(stderr: str) -> list[str]:
    """Lines of the page's console (Chromium logs them as ``CONSOLE``)."""
    return [line for line in stderr.splitlines() if ":CONSOLE" in line]


#: Injected into a copy of the page: the load time, then for the page as shown and for
#: each variant chosen in turn, every figure's box (an SVG must draw: width and height).
PROBE = """<script>addEventListener("load", () => {
  const t = performance.getEntriesByType("navigation")[0];
  const load = t ? t.loadEventStart : performance.now();
  const boxes = () => [...document.querySelectorAll("figure > svg")].map(e => {
    const b = e.getBoundingClientRect();
    return [e.closest("figure").className, b.width > 0 && b.height > 0 ? 1 : 0,
            Math.round(b.width), Math.round(b.height)].join(",");
  }).filter(b => !b.endsWith(",0,0"));
  const out = {load: load, shown: boxes(), variants: {}};
  for (const r of document.querySelectorAll("input.pick")) {
    r.checked = true;
    const panel = document.getElementById("variant-" + r.id.slice(5));
    const svg = panel.querySelector("figure > svg");
    const b = svg ? svg.getBoundingClientRect() : null;
    out.variants[panel.dataset.variant] = {visible: panel.offsetHeight > 0,
      figure: b ? [Math.round(b.width), Math.round(b.height)] : null};
  }
  document.documentElement.setAttribute("data-probe", JSON.stringify(out));
});</script>"""


def assert_screenshot_within(page: Path, tmp: Path, seconds: float) -> None:
    """Headless Chromium takes a screenshot of ``page`` within ``seconds``: no console
    message, an image of some size."""
    start = time.perf_counter()
    shot = tmp / "page.png"
    out = chromium("--window-size=1280,3000", f"--screenshot={shot}", "--hide-scrollbars",
                   page.as_uri())
    assert time.perf_counter() - start < seconds
    assert console_messages(out.stderr) == [] and shot.stat().st_size > 10_000


def probe(page: Path, tmp: Path, size: str = "--window-size=1280,2000") -> dict:
    """Load a copy of ``page`` with :data:`PROBE` in Chromium; its findings."""
    import html

    copy = tmp / "probe.html"
    copy.write_text(page.read_text().replace("</head>", PROBE + "</head>"))
    dom = chromium(size, "--dump-dom", copy.as_uri())
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert console_messages(dom.stderr) == [], console_messages(dom.stderr)
    found = re.search(r'data-probe="([^"]*)"', dom.stdout)
    assert found is not None, dom.stdout[:500]
    return dict(json.loads(html.unescape(found.group(1))))
