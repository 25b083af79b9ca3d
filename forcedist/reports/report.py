"""The study report: ``index.html`` and ``summary.md`` from a study's results table.

``forcedist report RESULTS_DIR`` renders, from ``results.parquet`` and
``meta.json`` alone, a self-contained page (inline CSS and SVG, no external
URL) holding the paper's Fig. 4 panels per variant, Table 2 as measured
beside the paper's, solver agreement, pyramid vs cone and a summary table.
The run's metadata (spec, versions, machine, date) sits in a header between
``<!-- run-meta:begin -->`` and ``<!-- run-meta:end -->``: two renders of one
table differ nowhere else.  ``summary.md`` holds the same tables.

A later "paper vs forcedist" page plugs in through
:func:`paper_claims_section`, which renders ``claims.json`` when the results
folder has one.
"""

from __future__ import annotations

import html
import json
import logging
from pathlib import Path
from string import Template
from typing import Any

import pandas as pd

from forcedist.errors import InputError
from forcedist.reports import tables
from forcedist.reports.data import (
    PAPER_FIG4,
    PAPER_SCHEMES,
    add_variant,
    case_legs,
    chosen_settings,
    fmt,
    load_results,
    peak_loads,
    scheme_label,
    variant_order,
)
from forcedist.reports.data import reference_rows as _reference_rows
from forcedist.reports.figures import epsilon_figure, force_figure, timing_figure
from forcedist.reports.paper import evaluate_claims
from forcedist.reports.tables import Table

log = logging.getLogger(__name__)
TEMPLATES = Path(__file__).parent / "templates"
META_BEGIN, META_END = "<!-- run-meta:begin -->", "<!-- run-meta:end -->"
MD_META_BEGIN, MD_META_END = "<!-- run-meta:begin -->", "<!-- run-meta:end -->"


def _esc(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _is_text(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return cell != "-"
    return False


def html_table(table: Table) -> str:
    """A :class:`Table` as an HTML ``<table>`` with its title and note."""
    head = "".join(f"<th>{_esc(c)}</th>" for c in table.columns)
    body = "\n".join(
        "<tr>" + "".join(f'<td class="text">{_esc(c)}</td>' if _is_text(c) else
                         f"<td>{_esc(c)}</td>" for c in row) + "</tr>"
        for row in table.rows)
    empty = "" if table.rows else '<p class="note">No rows in this study.</p>'
    note = f'<p class="note">{_esc(table.note)}</p>' if table.note else ""
    return (f'<h3>{_esc(table.title)}</h3>\n<table id="table-{_esc(table.key)}">'
            f"<thead><tr>{head}</tr></thead>\n<tbody>\n{body}\n</tbody></table>\n{empty}{note}")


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
    items = _flatten(meta)
    rows = "\n".join(f"<dt>{_esc(k)}</dt><dd>{_esc(v)}</dd>" for k, v in items)
    found = dict(items)
    brief = " · ".join(_esc(found[k]) for k in ("date", "machine.cpu", "spec.sha256")
                       if found.get(k))
    return (f'<header id="run-meta"><h1>Study report: {_esc(name)}</h1>\n'
            f"<p>{brief or 'meta.json missing'}</p>\n"
            f"<details><summary>Run metadata: spec, versions, machine, run</summary>\n"
            f"<dl>\n{rows}\n</dl></details></header>")


def figures_html(table: pd.DataFrame) -> str:
    """Fig. 4 panels: per case and variant, normal forces and friction ratios."""
    rows = _reference_rows(table)
    peaks = peak_loads(table)
    parts = []
    drawn: set[tuple[str, str]] = set()
    by_case = list(rows.groupby("case", sort=True))
    # uneven terrain first: the paper's Fig. 4 is its rough-terrain walk
    by_case.sort(key=lambda g: str(g[1]["terrain"].iloc[0]) == "flat")
    for case, case_rows in by_case:
        # Fig. 4 for the first case (lowest seed) of each robot and terrain: further
        # seeds add a page's worth of figures each and enter the tables and claims only.
        kind = (str(case_rows["robot"].iloc[0]), str(case_rows["terrain"].iloc[0]))
        if kind in drawn:
            continue
        drawn.add(kind)
        legs = case_legs(table[table["case"] == case])
        parts.append(f"<h3>Case {_esc(case)} (peak load {peaks[str(case)]:.1f} N)</h3>")
        groups = dict(list(case_rows.groupby("variant", sort=True)))
        for variant in sorted(groups, key=lambda v: variant_order(str(v))):
            sel = groups[variant]
            solver = sel["solver"].iloc[0] or "closed form"
            title = f"{scheme_label(str(variant))} ({solver})"
            peak_fn = sel[[f"fn.{leg}" for leg in legs]].max().max() / peaks[str(case)]
            peak_eps = sel[[f"eps.{leg}" for leg in legs]].max().max()
            letter = PAPER_SCHEMES.get(str(variant).split(" / ")[0])
            paper = f" Paper (Fig. 4{letter}): {PAPER_FIG4[letter]}." if letter else ""
            parts.append(
                f'<div class="panels" data-variant="{_esc(variant)}">\n'
                f'<figure class="fig4-force" data-variant="{_esc(variant)}">'
                f"{force_figure(sel, legs, peaks[str(case)], title)}"
                f"<figcaption>Normal force per leg over time as a fraction of the peak load: "
                f"{_esc(title)}. Here: largest normal force {fmt(peak_fn)} of the peak load."
                f"{_esc(paper)}</figcaption></figure>\n"
                f'<figure class="fig4-epsilon" data-variant="{_esc(variant)}">'
                f"{epsilon_figure(sel, legs, title)}"
                f"<figcaption>Friction ratio epsilon per leg over time: {_esc(title)}. "
                f"Here: largest epsilon {fmt(peak_eps)}.</figcaption></figure>\n</div>")
    return "\n".join(parts)


def table2_figure_html(table: pd.DataFrame) -> str:
    """The Table 2 ratios as bars (empty when method (a) was not run)."""
    ours = {k: v[2] for k, v in tables.measure_table2(table).items()}
    if "a" not in ours or len(ours) < 2:
        return ""
    paper = {k: v[4] for k, v in tables.PAPER_TABLE2.items()}
    return ('<figure class="table2-ratios">' + timing_figure(ours, paper) +
            "<figcaption>Average time per solve relative to method (a), measured here "
            "and in the paper's Table 2 (log scale).</figcaption></figure>")


def load_claims(results_dir: str | Path) -> dict[str, Any] | None:
    """The optional ``claims.json`` of a results folder (the paper-vs-forcedist page)."""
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


def claims_table(claims: dict[str, Any] | None) -> Table | None:
    """``claims.json`` (``{"claims": [{"claim", "paper", "forcedist", "holds", "note"}]}``)."""
    if not claims:
        return None
    verdict = {True: "holds", False: "does not hold", None: "open"}
    rows = tuple((str(c.get("claim", "")), str(c.get("paper", "")), str(c.get("forcedist", "")),
                  verdict.get(c.get("holds"), "open"), str(c.get("note", "")))
                 for c in claims.get("claims", []))
    return Table("claims", "Paper vs forcedist", ("claim", "paper", "forcedist", "verdict",
                                                  "note"), rows, str(claims.get("note", "")))


def table_claims(table: pd.DataFrame) -> dict[str, Any] | None:
    """The paper's claims measured on ``table`` (:mod:`forcedist.reports.paper`), if it has them.

    ``None`` when the table holds no case with all of the paper's methods (a)-(f)
    under the pyramid.
    """
    claims = evaluate_claims(table)
    if not any(c["values"] for c in claims["claims"]):
        return None
    return claims


def paper_claims_section(table: pd.DataFrame, claims: dict[str, Any] | None = None) -> str:
    """The "paper vs forcedist" page: each claim, the paper's number, ours, holds or not.

    ``claims`` defaults to :func:`table_claims` of the results table; a
    ``claims.json`` beside the table overrides it.
    """
    content = claims_table(claims if claims is not None else table_claims(table))
    if content is None:
        return ('<p class="placeholder">Paper vs forcedist: this study has no case with all '
                "of the paper's methods (a)-(f) under the pyramid, so its claims cannot be "
                "checked here (see docs/paper.md).</p>")
    return html_table(content)


def report_tables(table: pd.DataFrame) -> list[tuple[str, str, list[Table]]]:
    """The report's sections of tables: (anchor, heading, tables)."""
    return [
        ("table2", "Table 2 as measured", [tables.table2(table), tables.timing_all(table)]),
        ("agreement", "Solver agreement", [tables.agreement(table),
                                           tables.solver_statuses(table),
                                           tables.failures(table)]),
        ("pyramid-cone", "Pyramid vs cone", [tables.pyramid_vs_cone(table)]),
        ("summary", "Summary per method", [tables.summary(table)]),
    ]


def build(table: pd.DataFrame, meta: dict[str, Any], name: str,
          claims: dict[str, Any] | None = None) -> tuple[str, str]:
    """The page and the Markdown summary of a results table (both as text)."""
    table = add_variant(table)
    sections = report_tables(table)
    nav = "".join(f'<a href="#{a}">{_esc(h)}</a>' for a, h in
                  [("fig4", "Figure 4"), *((a, h) for a, h, _ in sections),
                   ("paper-claims", "Paper vs forcedist"), ("summary.md", "summary.md")])
    nav = nav.replace('href="#summary.md"', 'href="summary.md"')
    profiles = sorted(set(table["settings"]))
    shown = (f" Settings profile shown: {chosen_settings(table)!r} (run: "
             f"{', '.join(map(repr, profiles))})." if len(profiles) > 1 else "")
    body = [f"<nav>{nav}</nav>",
            '<section id="fig4"><h2>Figure 4: force distribution over the walk</h2>',
            '<p class="note">Dashed lines: lift-off instants; dotted: touch-down; labels '
            "name the leg. Each variant's reference solver is the one with most verified "
            f"answers (ties: clarabel, then highs, then by name).{_esc(shown)}</p>",
            figures_html(table), "</section>"]
    md = [MD_META_BEGIN, f"# Study report: {name}", "",
          *(f"- {k}: {v}" for k, v in _flatten(meta)), MD_META_END, ""]
    for anchor, heading, items in sections:
        body.append(f'<section id="{anchor}"><h2>{_esc(heading)}</h2>')
        if anchor == "table2":
            body.append(table2_figure_html(table))
        body += [html_table(t) for t in items]
        body.append("</section>")
        md += [f"## {heading}", "", *(md_table(t) for t in items)]
    body.append('<section id="paper-claims"><h2>Paper vs forcedist</h2>')
    if claims is None:
        claims = table_claims(table)
    body.append(paper_claims_section(table, claims))
    body.append("</section>")
    extra = claims_table(claims)
    if extra is not None:
        md += ["## Paper vs forcedist", "", md_table(extra)]
    page = Template((TEMPLATES / "report.html").read_text()).substitute(
        title=_esc(f"forcedist study report: {name}"), header=header_html(meta, name),
        css=(TEMPLATES / "report.css").read_text().strip(), body="\n".join(body))
    return page, "\n".join(md)


def render(results_dir: str | Path, out_dir: str | Path | None = None) -> Path:
    """Write ``index.html`` and ``summary.md`` for a study; returns the page's path."""
    results_dir = Path(results_dir)
    table, meta = load_results(results_dir)
    spec = meta.get("spec")
    name = str((spec.get("name") if isinstance(spec, dict) else spec) or meta.get("spec_name")
               or results_dir.resolve().name)
    page, md = build(table, meta, name, load_claims(results_dir))
    out = Path(out_dir) if out_dir is not None else results_dir
    out.mkdir(parents=True, exist_ok=True)
    (out / "index.html").write_text(page, encoding="utf-8")
    (out / "summary.md").write_text(md, encoding="utf-8")
    log.info("report written to %s", out / "index.html")
    return out / "index.html"
