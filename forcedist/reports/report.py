"""The study report: ``index.html`` and ``summary.md`` from a study's results dataset.

``forcedist report RESULTS_DIR`` renders, from the results dataset (read
through :func:`forcedist.studies.load`, column-pruned) and ``meta.json``, a
self-contained page (inline CSS and SVG, no script, no external URL):

1. an overview per method (peaks, median solve time, verified and certified rates);
2. the paper's Fig. 4: methods (a)-(f) in one grid, legs in separate panels;
3. every other variant (friction models, norms) behind a selector (CSS radio
   buttons: one variant shown at a time, each drawn once), with its solvers;
4. Table 2 beside the paper's, the paper's claims, solver agreement, pyramid vs
   cone, support regions, failures and every variant's timing.

Every number comes from :mod:`forcedist.reports.numbers`, once, and ``summary.md``
prints the same tables.  The run's metadata (spec, versions, machine, date) sits
in a header between ``<!-- run-meta:begin -->`` and ``<!-- run-meta:end -->``: two
renders of one table differ nowhere else.  See ``docs/report.md``.
"""

from __future__ import annotations

import html
import json
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from string import Template
from typing import Any

import pandas as pd

from forcedist.errors import InputError
from forcedist.reports import numbers, tables
from forcedist.reports.data import (
    PAPER_FIG4,
    PAPER_ROBOT,
    PAPER_SCHEMES,
    Progress,
    ReportData,
    _quiet,
    case_order,
    fmt,
    from_frame,
    load_report_data,
    method_order,
    peak_loads,
    release_memory,
    scheme_label,
    variant_label,
    variant_order,
)
from forcedist.reports.paper import PAPER_METHODS, evaluate_claims
from forcedist.reports.regions import RegionSection, region_inputs, region_section
from forcedist.reports.tables import Table

log = logging.getLogger(__name__)
TEMPLATES = Path(__file__).parent / "templates"
META_BEGIN, META_END = "<!-- run-meta:begin -->", "<!-- run-meta:end -->"
MD_META_BEGIN, MD_META_END = META_BEGIN, META_END


def _esc(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _is_text(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return cell != "-"
    return False


def html_table(table: Table, *, heading: bool = True) -> str:
    """A :class:`Table` as an HTML ``<table>`` with its title and note."""
    head = "".join(f"<th>{_esc(c)}</th>" for c in table.columns)
    body = "\n".join(
        "<tr>" + "".join(f'<td class="text">{_esc(c)}</td>' if _is_text(c) else
                         f"<td>{_esc(c)}</td>" for c in row) + "</tr>"
        for row in table.rows)
    empty = "" if table.rows else '<p class="note">No rows in this study.</p>'
    note = f'<p class="note">{_esc(table.note)}</p>' if table.note else ""
    title = f"<h3>{_esc(table.title)}</h3>\n" if heading else ""
    return (f'{title}<div class="scroll"><table id="table-{_esc(table.key)}">'
            f"<thead><tr>{head}</tr></thead>\n<tbody>\n{body}\n</tbody></table></div>\n"
            f"{empty}{note}")


def md_table(table: Table) -> str:
    """A :class:`Table` as a Markdown (GitHub) table with its title and note."""
    def line(cells: tuple[str, ...]) -> str:
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

    lines = [f"### {table.title}", "", line(table.columns),
             "|" + "---|" * len(table.columns), *(line(r) for r in table.rows)]
    if table.note:
        lines += ["", table.note]
    return "\n".join(lines) + "\n"


def _flatten(meta: dict[str, Any], prefix: str = "") -> list[tuple[str, str]]:
    items: list[tuple[str, str]] = []
    for key in sorted(meta):
        value = meta[key]
        if isinstance(value, dict) and value:
            items += _flatten(value, f"{prefix}{key}.")
        else:
            items.append((f"{prefix}{key}", value if isinstance(value, str)
                          else json.dumps(value, sort_keys=True)))
    return items


def header_html(meta: dict[str, Any], name: str) -> str:
    """The run's header: spec, versions, machine and date, from ``meta.json``."""
    items = [(k, v) for k, v in _flatten(meta) if not k.startswith("runs")]
    rows = "\n".join(f"<dt>{_esc(k)}</dt><dd>{_esc(v)}</dd>" for k, v in items)
    found = dict(items)
    brief = " · ".join(_esc(found[k]) for k in ("date", "machine.cpu", "spec.sha256")
                       if found.get(k))
    runs = meta.get("runs")
    more = f" ({len(runs)} runs)" if isinstance(runs, list) and len(runs) > 1 else ""
    return (f'<header id="run-meta"><h1>Study report: {_esc(name)}</h1>\n'
            f"<p>{brief or 'meta.json missing'}{more}</p>\n"
            f"<details><summary>Run metadata: spec, versions, machine, run</summary>\n"
            f"<dl>\n{rows}\n</dl></details></header>")


def load_claims(results_dir: str | Path) -> dict[str, Any] | None:
    """The optional ``claims.json`` of a results folder (overrides the computed claims)."""
    path = Path(results_dir) / "claims.json"
    if not path.is_file():
        return None
    try:
        claims = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exn:
        raise InputError(f"{path}: not valid JSON ({exn})") from exn
    entries = claims.get("claims") if isinstance(claims, dict) else None
    if not isinstance(entries, list) or not all(isinstance(c, dict) for c in entries):
        raise InputError(f'{path}: expected {{"claims": [{{"claim": ..., "paper": ..., '
                         f'"forcedist": ..., "holds": true|false|null, "note": ...}}, ...]}}')
    return claims


# ----- what the page shows ---------------------------------------------------------
@dataclass
class Computed:
    """Every number of the report, computed once (both pages read these)."""

    overview: list[numbers.OverviewRow]
    table2: numbers.Table2
    agreement: numbers.Agreement
    friction: list[numbers.FrictionRow]
    claims: dict[str, Any] | None
    statuses: pd.DataFrame
    failures: pd.DataFrame
    solvers: pd.DataFrame
    regions: RegionSection | None
    timings: dict[str, float] = field(default_factory=dict)


def compute(data: ReportData, claims: dict[str, Any] | None = None,
            progress: Progress = _quiet) -> Computed:
    """Every number of the report (:mod:`forcedist.reports.numbers`), once.

    The support regions (``regions``) are computed later, once the table is let go.
    """
    clock: dict[str, float] = {}

    def timed(name: str, fn: Callable[[], Any]) -> Any:
        start = time.perf_counter()
        out = fn()
        release_memory()
        clock[name] = time.perf_counter() - start
        return out

    progress("computing the overview, Table 2, agreement, pyramid vs cone...")
    over = timed("overview", lambda: numbers.overview(data))
    t2 = timed("table2", lambda: numbers.table2(data))
    agree = timed("agreement", lambda: numbers.agreement(data))
    friction = timed("pyramid-cone", lambda: numbers.pyramid_vs_cone(data))
    progress("checking the paper's claims...")
    found = timed("claims", lambda: claims if claims is not None
                  else _table_claims(data, t2))
    statuses = timed("statuses", lambda: numbers.status_counts(data))
    failed = timed("failures", lambda: numbers.failure_groups(data))
    solvers = timed("solvers", lambda: numbers.solver_stats(data))
    return Computed(over, t2, agree, friction, found, statuses, failed, solvers, None, clock)


def _table_claims(data: ReportData, t2: numbers.Table2) -> dict[str, Any] | None:
    claims = evaluate_claims(data, t2)
    if not any(c["values"] for c in claims["claims"]):
        return None
    return claims


# ----- figures -----------------------------------------------------------------------
@dataclass
class Drawn:
    """The figures' HTML and which variants they draw."""

    fig4: str = ""
    fig4_variants: set[str] = field(default_factory=set)
    variants: str = ""
    count: int = 0


class _Ids:
    """Figure id prefixes, in page order (deterministic)."""

    def __init__(self) -> None:
        self.n = 0

    def __call__(self) -> str:
        self.n += 1
        return f"f{self.n}"


@dataclass
class FigureInputs:
    """What the figures read of the table (the drawn case's rows), before it is let go."""

    case: str
    robot: str
    peak: float
    variants: list[str]
    solvers: dict[str, str]
    by_variant: dict[str, pd.DataFrame]
    legs: list[str]


def figure_inputs(data: ReportData, case: str | None) -> FigureInputs | None:
    """The drawn case's reference rows with their per-leg forces and friction ratios.

    The case: the spec's first case when known (``case``), else the first
    uneven-terrain one.
    """
    cases = case_order(data.table)
    if case not in cases:
        case = cases[0] if cases else None
    if case is None:
        return None
    ref = data.reference_rows()
    ref = ref[(ref["case"] == case).to_numpy()]
    robot = str(ref["robot"].iloc[0]) if len(ref) else ""
    peak = peak_loads(data.table)[case]
    variants = sorted({str(v) for v in ref["variant"].unique()}, key=variant_order)
    cols = ["t", "stance_id", "event", "event_leg", "variant", "status", "max_force"]
    rows = ref[cols].join(data.take(data.leg_columns(("fn.", "eps.")), ref))
    rows = rows.sort_values(["variant", "t", "stance_id"], kind="stable")
    by_variant = {str(v): g for v, g in rows.groupby("variant", sort=False, observed=True)}
    return FigureInputs(case, robot, peak, variants, {v: data.reference[v] for v in variants},
                        by_variant, _legs_of(rows, data.legs))


def _legs_of(rows: pd.DataFrame, legs: list[str]) -> list[str]:
    return [leg for leg in legs if f"fn.{leg}" in rows and rows[f"fn.{leg}"].notna().any()]


def _robot_caption(robot: str, variant: str) -> str:
    """The paper's words for Fig. 4 of a method: for the paper's robot and variant only.

    The paper's variant is its pyramid at the method's own norm
    (:data:`forcedist.reports.paper.PAPER_METHODS`); other robots, friction models
    and norms get no quote.
    """
    method = variant.split(" / ")[0]
    letter = PAPER_SCHEMES.get(method)
    if not letter or robot != PAPER_ROBOT:
        return ""
    if variant != variant_label(method, "pyramid", PAPER_METHODS[letter][1]):
        return ""
    return f" Paper (Fig. 4{letter}, the ASV): {PAPER_FIG4[letter]}."


def draw_figures(inputs: FigureInputs | None, computed: Computed, ids: _Ids,
                 progress: Progress = _quiet) -> Drawn:
    """Fig. 4 (methods (a)-(f) in one grid) and every other variant, of the drawn case."""
    from forcedist.reports.figures import draw_grid

    if inputs is None:
        return Drawn()
    case, robot, peak, legs = inputs.case, inputs.robot, inputs.peak, inputs.legs
    by_variant, solvers = inputs.by_variant, inputs.solvers
    drawn = Drawn()
    # Fig. 4: the paper's methods under the pyramid, each at its own norm
    grid = []
    for letter, (method, norm) in PAPER_METHODS.items():
        variant = variant_label(method, "pyramid", norm)
        if variant in by_variant:
            grid.append((letter, variant))
    if grid:
        progress(f"drawing Fig. 4 ({len(grid)} methods x {len(legs)} legs)...")
        columns = [(f"({letter}) {variant.split(' / ')[0]}", by_variant[variant])
                   for letter, variant in grid]
        force = draw_grid(columns, legs, "fn", peak, "normal force / peak load", ids(),
                          zero_in_swing=True, markers=False)
        eps = draw_grid(columns, legs, "eps", 1.0, "friction ratio ε", ids(),
                        zero_in_swing=False, markers=False)
        drawn.fig4_variants = {v for _, v in grid}
        drawn.count += 2
        notes = []
        for letter, variant in grid:
            sel = by_variant[variant]
            fn = sel[[f"fn.{leg}" for leg in legs]].max().max() / peak
            ep = sel[[f"eps.{leg}" for leg in legs]].max().max()
            notes.append(f"<li>({letter}) {_esc(variant)} through "
                         f"{_esc(solvers[variant] or 'its closed form')}: largest normal "
                         f"force {fmt(fn)} of the peak load, largest epsilon {fmt(ep)}."
                         f"{_esc(_robot_caption(robot, variant))}</li>")
        drawn.fig4 = (
            f'<figure class="fig4" data-figure="fig4-force">{force}<figcaption>Normal force '
            f"per leg (rows) over time as a fraction of the peak load "
            f"({peak:.1f} N), for each method (columns), case {_esc(case)}."
            "</figcaption></figure>\n"
            f'<figure class="fig4" data-figure="fig4-epsilon">{eps}<figcaption>Friction '
            "ratio epsilon (tangential over normal force) per leg over time, same "
            "layout.</figcaption></figure>\n"
            f'<ul class="captions">{"".join(notes)}</ul>')
    # every other variant, behind a selector
    progress(f"drawing {len(inputs.variants) - len(drawn.fig4_variants)} other variants...")
    drawn.variants = _variant_selector(inputs, computed, drawn, ids)
    return drawn


def _variant_selector(inputs: FigureInputs, computed: Computed, drawn: Drawn,
                      ids: _Ids) -> str:
    """Radio buttons (one per variant) and one panel per variant, only the chosen one shown."""
    from forcedist.reports.figures import draw_variant

    variants, by_variant, legs = inputs.variants, inputs.by_variant, inputs.legs
    peak, robot, case = inputs.peak, inputs.robot, inputs.case
    if not variants:
        return ""
    methods = sorted({v.split(" / ")[0] for v in variants}, key=method_order)
    combos = sorted({" / ".join(v.split(" / ")[1:]) for v in variants},
                    key=lambda c: (c.split(" / ")[0] != "pyramid", c))
    index = {v: i for i, v in enumerate(variants)}
    radios, panels = [], []
    first = next((v for v in variants if v not in drawn.fig4_variants), variants[0])
    for v in variants:
        i = index[v]
        checked = " checked" if v == first else ""
        radios.append(f'<input type="radio" name="variant" id="pick-{i}" class="pick"'
                      f'{checked} aria-label="{_esc(v)}">')
    head = "".join(f"<th>{_esc(c) or 'closed form'}</th>" for c in combos)
    body = []
    for m in methods:
        cells = []
        for c in combos:
            v = " / ".join([m, c]) if c else m
            if v in index:
                mark = " *" if v in drawn.fig4_variants else ""
                cells.append(f'<td><label for="pick-{index[v]}">{_esc(c or m)}{mark}'
                             "</label></td>")
            else:
                cells.append("<td></td>")
        letter = PAPER_SCHEMES.get(m)
        name = f"({letter}) {m}" if letter else m
        body.append(f'<tr><th class="text">{_esc(name)}</th>{"".join(cells)}</tr>')
    picker = (f'<div class="picker scroll"><table><thead><tr><th>method</th>{head}</tr>'
              f'</thead><tbody>{"".join(body)}</tbody></table></div>')
    for v in variants:
        i = index[v]
        sel = by_variant[v]
        solver = inputs.solvers.get(v, "")
        stats = tables.variant_solvers(computed.solvers, v, solver)
        fn = sel[[f"fn.{leg}" for leg in legs]].max().max() / peak
        ep = sel[[f"eps.{leg}" for leg in legs]].max().max()
        words = (f"{_esc(scheme_label(v))} through {_esc(solver or 'its closed form')}, "
                 f"case {_esc(case)}: largest normal force {fmt(fn)} of the peak load, "
                 f"largest epsilon {fmt(ep)}.{_esc(_robot_caption(robot, v))}")
        if v in drawn.fig4_variants:
            figure = (f'<p class="note">{words} Drawn in <a href="#fig4">Figure 4</a> '
                      "above (each variant is drawn once).</p>")
        else:
            svg = draw_variant(sel, legs, peak, ids())
            release_memory()
            drawn.count += 1
            figure = (f'<figure class="variant-figure" data-variant="{_esc(v)}">{svg}'
                      f"<figcaption>Per leg (rows): normal force over the peak load "
                      f"({peak:.1f} N) and friction ratio epsilon over time: {words}"
                      "</figcaption></figure>")
        panels.append(f'<div class="variant" id="variant-{i}" data-variant="{_esc(v)}">'
                      f"<h3>{_esc(scheme_label(v))}</h3>{figure}"
                      f"{html_table(stats, heading=False)}</div>")
    return (f'{"".join(radios)}\n{picker}\n<div class="variant-panels">\n'
            + "\n".join(panels) + "\n</div>")


def selector_css(count: int) -> str:
    """The CSS that shows the chosen variant's panel and marks its label."""
    show = ",\n".join(f"#pick-{i}:checked ~ .variant-panels #variant-{i}" for i in range(count))
    mark = ",\n".join(f'#pick-{i}:checked ~ .picker label[for="pick-{i}"]'
                      for i in range(count))
    focus = ",\n".join(f'#pick-{i}:focus-visible ~ .picker label[for="pick-{i}"]'
                       for i in range(count))
    if not count:
        return ""
    return (f"{show} {{ display: block; }}\n{mark} {{ background: #1f77b4; color: #fff; }}\n"
            f"{focus} {{ outline: 2px solid #1f77b4; }}")


# ----- sections ------------------------------------------------------------------------
def _overview_text(data: ReportData, computed: Computed) -> str:
    t = data.table
    cases = t["case"].nunique()
    solvers = sorted({str(s) for s in t["solver"].unique() if str(s)})
    claims = computed.claims.get("claims", []) if computed.claims else []
    asserted = [c for c in claims if c.get("holds") is not None]
    held = sum(1 for c in asserted if c.get("holds"))
    parts = [f"{len(t):,} rows: {cases} cases, {t['variant'].nunique()} variants (method, "
             f"friction model, norm), {len(solvers)} solver routes, settings "
             f"{data.settings!r} shown."]
    if asserted:
        parts.append(f"The paper's claims: {held} of {len(asserted)} hold "
                     '(<a href="#paper-claims">details</a>).')
    parts.append(_esc(tables.agreement_verdict(computed.agreement, brief=True))
                 + ' (<a href="#agreement">details</a>)')
    return "<p>" + " ".join(parts) + "</p>"


def _regions_html(section: RegionSection | None, ids: _Ids) -> tuple[str, list[Table], int]:
    from forcedist.reports.figures import margin_figure, regions_figure

    if section is None:
        return "", [], 0
    if not section.instants:
        return (f'<p class="placeholder">No support regions: {_esc(section.note)}.</p>', [],
                0)
    names = ", ".join(r.friction for r in section.instants[0][1])
    svg = regions_figure(section.instants, ids())
    parts = [f'<figure class="regions" data-figure="regions">{svg}<figcaption>Support regions '
             f"(where the CoM may go, on the horizontal plane through it) of "
             f"{len(section.instants)} instants of {_esc(section.case)}: {_esc(names)}, each "
             "model's inner (conservative) polygon outlined, the pyramid's filled. The "
             "instants: spread over "
             "the walk, and the one with the smallest CoM margin under the pyramid."
             "</figcaption></figure>"]
    count = 1
    if len(section.series):
        msvg = margin_figure(section.series, ids())
        count += 1
        source = ("the table's region columns" if section.source == "columns"
                  else "regions computed while rendering (the table has no region columns)")
        parts.append(f'<figure class="margins" data-figure="margins">{msvg}<figcaption>CoM '
                     "margin (signed distance of the CoM to the region's boundary; negative: "
                     f"outside) over the walk, per friction model, from {source}."
                     "</figcaption></figure>")
    loss = [tables.regions_loss(section.loss)] if len(section.loss) else []
    return "\n".join(parts), loss, count


def build(data: ReportData | pd.DataFrame, meta: dict[str, Any] | None = None,
          name: str = "study", claims: dict[str, Any] | None = None,
          progress: Progress = _quiet, *, regions: bool = True) -> tuple[str, str]:
    """The page and the Markdown summary of a results table (both as text)."""
    if isinstance(data, pd.DataFrame):
        data = from_frame(data, meta)
    if meta is not None:
        data.meta = meta
    computed = compute(data, claims, progress)
    # what the figures and the regions read of the table, then the table goes: the walk
    # and matplotlib take its room
    region_in = region_inputs(data) if regions else None
    progress("reading the per-leg forces of the case drawn...")
    figure_in = figure_inputs(data, region_in.name if region_in else None)
    overview_text = _overview_text(data, computed)
    timing = tables.timing_all(data)
    profiles = sorted({str(s) for s in data.table["settings"].unique()})
    robots = sorted({str(r) for r in data.table["robot"].unique()})
    variant_count = len(data.table["variant"].unique())
    settings = data.settings
    data.release()
    release_memory()
    if region_in is not None:
        start = time.perf_counter()
        computed.regions = region_section(region_in, progress)
        computed.timings["regions"] = time.perf_counter() - start
        release_memory()
    ids = _Ids()
    drawn = draw_figures(figure_in, computed, ids, progress)
    release_memory()
    overview = tables.overview(computed.overview, settings)
    t2 = tables.table2(computed.table2)
    claim_table = tables.claims(computed.claims)
    agree = tables.agreement(computed.agreement)
    statuses = tables.solver_statuses(computed.statuses)
    failures = tables.failures(computed.failures)
    friction = tables.pyramid_vs_cone(computed.friction)
    region_html, region_tables, region_count = _regions_html(computed.regions, ids)
    sections = [("overview", "Overview"), ("fig4", "Figure 4"), ("variants", "Every variant"),
                ("table2", "Table 2"), ("paper-claims", "Paper vs forcedist"),
                ("agreement", "Solver agreement"), ("pyramid-cone", "Pyramid vs cone"),
                ("regions", "Support regions"), ("timing", "Timing")]
    nav = "".join(f'<a href="#{a}">{_esc(h)}</a>' for a, h in sections)
    nav += '<a href="summary.md">summary.md</a>'
    shown = (f" Settings profile shown: {settings!r} (run: "
             f"{', '.join(map(repr, profiles))})." if len(profiles) > 1 else "")
    body = [f"<nav>{nav}</nav>",
            '<section id="overview"><h2>Overview</h2>', overview_text,
            html_table(overview, heading=False), "</section>"]
    body.append('<section id="fig4"><h2>Figure 4: force distribution over the walk</h2>')
    if drawn.fig4:
        body += ['<p class="note">As the paper lays it out: methods (a)-(f) under the '
                 "pyramid, each at its own norm, in columns; one row per leg. In each leg's "
                 "row: its swing shaded (no force), its lift-off dashed, its touch-down "
                 "dotted; the strip above names every event (↑ lift-off, ↓ touch-down). "
                 "Each variant's reference solver is the one with most verified answers "
                 f"(ties: highs, clarabel, scipy:highs).{_esc(shown)}</p>", drawn.fig4]
    else:
        body.append('<p class="placeholder">This study has none of the paper\'s methods '
                    "(a)-(f) under the pyramid: see every variant below.</p>")
    body.append("</section>")
    body += ['<section id="variants"><h2>Every variant</h2>',
             '<p class="note">Choose a variant (method and friction model / norm; * drawn '
             "in Figure 4): its per-leg normal force and friction ratio over the walk "
             "through its reference solver, and every solver's answers. Same case as "
             "Figure 4.</p>", drawn.variants, "</section>"]
    t2_figure = ""
    ours = {k: r.average for k, r in computed.table2.rows.items() if r.run}
    if "a" in ours and len(ours) >= 2:
        from forcedist.reports.figures import timing_figure as draw_timing

        paper = {k: r.paper_average for k, r in computed.table2.rows.items()}
        t2_figure = ('<figure class="table2-ratios" data-figure="table2">'
                     + draw_timing(ours, paper, ids()) +
                     "<figcaption>Average time per solve relative to method (a), measured "
                     "here and in the paper's Table 2 (log scale).</figcaption></figure>")
    robot_note = ("" if robots == [PAPER_ROBOT] else
                  f'<p class="note">The paper\'s times are for the ASV on a VAX 8500; this '
                  f"study's robots: {_esc(', '.join(robots) or '-')}.</p>")
    body += ['<section id="table2"><h2>Table 2: time per solve</h2>', t2_figure, robot_note,
             html_table(t2, heading=False), "</section>"]
    body.append('<section id="paper-claims"><h2>Paper vs forcedist</h2>')
    if claim_table is None:
        why = ("no case whose robot is the paper's ASV" if PAPER_ROBOT not in robots else
               "no ASV case with all of the paper's methods (a)-(f) under the pyramid")
        body.append(f'<p class="placeholder">Paper vs forcedist: this study has {why}, so '
                    "the paper's claims cannot be checked here (see docs/paper.md).</p>")
    else:
        body.append(html_table(claim_table, heading=False))
    body.append("</section>")
    verdict = tables.agreement_verdict(computed.agreement)
    body += ['<section id="agreement"><h2>Solver agreement</h2>',
             f'<p class="verdict {"holds" if computed.agreement.holds else "fails"}">'
             f"{_esc(verdict)}</p>", html_table(agree), html_table(statuses),
             f"<details><summary>Failures and their reasons: {len(failures.rows)} groups of "
             f"{sum(int(r[4]) for r in failures.rows)} rows shown</summary>",
             html_table(failures, heading=False), "</details>", "</section>"]
    body += ['<section id="pyramid-cone"><h2>Pyramid vs cone</h2>', html_table(friction),
             "</section>"]
    body += ['<section id="regions"><h2>Support regions</h2>', region_html,
             *(html_table(t) for t in region_tables), "</section>"]
    body += ['<section id="timing"><h2>Timing of every variant and solver</h2>',
             f"<details><summary>{len(timing.rows)} rows</summary>",
             html_table(timing, heading=False), "</details></section>"]
    count = drawn.count + (1 if t2_figure else 0) + region_count
    css = (TEMPLATES / "report.css").read_text().strip()
    css += "\n" + selector_css(variant_count if drawn.variants else 0)
    page = Template((TEMPLATES / "report.html").read_text()).substitute(
        title=_esc(f"forcedist study report: {name}"), header=header_html(data.meta, name),
        css=css, body="\n".join(body), figures=str(count))
    md = [MD_META_BEGIN, f"# Study report: {name}", "",
          *(f"- {k}: {v}" for k, v in _flatten(data.meta) if not k.startswith("runs")),
          MD_META_END, "", "## Overview", "", _strip_tags(overview_text),
          "", md_table(overview), "## Table 2", "", md_table(t2)]
    if claim_table is not None:
        md += ["## Paper vs forcedist", "", md_table(claim_table)]
    md += ["## Solver agreement", "", verdict, "", md_table(agree), md_table(statuses),
           md_table(failures), "## Pyramid vs cone", "", md_table(friction)]
    if region_tables:
        md += ["## Support regions", "", *(md_table(t) for t in region_tables)]
    return page, "\n".join(md)


def _strip_tags(text: str) -> str:
    import re

    return html.unescape(re.sub(r"<[^>]+>", "", text))


def render(results_dir: str | Path, out_dir: str | Path | None = None,
           progress: Progress | None = None) -> Path:
    """Write ``index.html`` and ``summary.md`` for a study; returns the page's path.

    ``progress`` receives one line per step (the command line prints them on stderr).
    """
    say = progress or _quiet
    start = time.perf_counter()
    results_dir = Path(results_dir)
    data = load_report_data(results_dir, say)
    spec = data.meta.get("spec")
    name = str((spec.get("name") if isinstance(spec, dict) else spec)
               or data.meta.get("spec_name") or results_dir.resolve().name)
    page, md = build(data, None, name, load_claims(results_dir), say)
    out = Path(out_dir) if out_dir is not None else results_dir
    out.mkdir(parents=True, exist_ok=True)
    say(f"writing index.html ({len(page.encode()) / 1e6:.1f} MB) and summary.md...")
    (out / "index.html").write_text(page, encoding="utf-8")
    (out / "summary.md").write_text(md, encoding="utf-8")
    log.info("report written to %s in %.1f s", out / "index.html", time.perf_counter() - start)
    return out / "index.html"
