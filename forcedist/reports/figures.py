"""The study report's figures: Fig. 4 as the paper laid it out, each variant, timing, regions.

Figures are drawn with matplotlib's object API (no pyplot state) inside
:data:`forcedist.reports.svg.RC` and returned as inline SVG
(:func:`forcedist.reports.svg.to_svg`: ids prefixed, deterministic).

Legs are drawn in separate small panels, one row per leg: a leg's lift-off
(dashed) and touch-down (dotted) lines and its swing (shaded) are in its own
row, so they need no label.  The instants of every event are also named in a
strip above the panels, the labels of events close in time stacked on rows
(:func:`stack_labels`) so that no two overlap.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import matplotlib as mpl
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from forcedist.regions.plot import fit_axes
from forcedist.reports.data import has_forces
from forcedist.reports.svg import RC, to_svg

#: Leg colours (matplotlib's tab10), in the robot's leg order.
LEG_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
               "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")
#: Friction model colours in the region figures (pyramid, polyhedral-8, -outer, cone).
MODEL_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
EVENT_STYLE = {"liftoff": "--", "touchdown": ":"}
EVENT_MARK = {"liftoff": "↑", "touchdown": "↓"}
SWING = "0.93"
#: Font size (pt) of the event labels, and the height (in) of one row of them.
STRIP_FONT = 6.5
STRIP_ROW_IN = 0.13
#: Fixed margins (in): no layout engine (constrained layout cost 0.6 s a figure).
RIGHT_IN, BOTTOM_IN, TOP_IN = 0.08, 0.62, 0.08
#: A band's pitch over its height (the gap between two legs' bands), and how far (pt)
#: left of the axes a band's leg name sits (beyond the tick labels).
BAND_PITCH = 1.22
LEG_LABEL_PT = 22.0


def events(rows: pd.DataFrame) -> list[tuple[float, str, tuple[str, ...]]]:
    """(time, kind, legs) of the lift-off and touch-down instants of a case's rows."""
    found = set()
    for t, event, leg in zip(rows["t"], rows["event"].astype(str),
                             rows["event_leg"].astype(str), strict=True):
        for kind in ("liftoff", "touchdown"):
            if event.startswith(kind):
                found.add((float(t), kind, tuple(x for x in leg.split("+") if x)))
    return sorted(found)


def leg_matches(contact: str, leg: str) -> bool:
    """True when ``contact`` (a per-leg column's name) belongs to the gait's ``leg``."""
    if contact == leg:
        return True
    return contact.startswith(leg) and not contact[len(leg):len(leg) + 1].isalnum()


def swings(evts: list[tuple[float, str, tuple[str, ...]]], contact: str, t0: float,
           t1: float) -> list[tuple[float, float]]:
    """The intervals in which ``contact`` is in the air, from its lift-off and touch-down."""
    mine = [(t, kind) for t, kind, legs in evts if any(leg_matches(contact, x) for x in legs)]
    out, start = [], None
    for t, kind in mine:
        if kind == "liftoff":
            start = t
        elif kind == "touchdown":
            out.append((t0 if start is None else start, t))
            start = None
    if start is not None:
        out.append((start, t1))
    return out


def clamp_labels(xs: Sequence[float], widths: Sequence[float], lo: float,
                 hi: float) -> list[float]:
    """Label centres moved inside [lo, hi] (a label never sticks out of its panel)."""
    return [min(max(x, lo + w / 2), hi - w / 2) if w < hi - lo else (lo + hi) / 2
            for x, w in zip(xs, widths, strict=True)]


def stack_labels(xs: Sequence[float], widths: Sequence[float], gap: float) -> list[int]:
    """A row for each label (``xs`` their centres, ``widths`` in x units) so none overlap.

    Greedy, in the order of ``xs``: each label goes on the lowest row whose last
    label ends, with ``gap`` to spare, before this one starts.
    """
    ends: list[float] = []
    order = sorted(range(len(xs)), key=lambda k: xs[k])
    placed = [0] * len(xs)
    for k in order:
        x, w = xs[k], widths[k]
        left = x - w / 2
        for row, end in enumerate(ends):
            if end + gap <= left:
                ends[row] = x + w / 2
                placed[k] = row
                break
        else:
            ends.append(x + w / 2)
            placed[k] = len(ends) - 1
    return placed


def _event_strip(fig: Figure, ax: Axes, evts: list[tuple[float, str, tuple[str, ...]]]
                 ) -> int:
    """Name each event above the panels (``↑L1``: L1 lifts off), stacked without overlap.

    Returns the number of rows of labels.
    """
    ax.set_axis_off()
    if not evts:
        return 0
    texts = [f"{EVENT_MARK[kind]}{'+'.join(legs) or '?'}" for _, kind, legs in evts]
    renderer = FigureCanvasAgg(fig).get_renderer()
    probe = [ax.text(t, 0, s, fontsize=STRIP_FONT, ha="center", va="bottom")
             for (t, _, _), s in zip(evts, texts, strict=True)]
    inv = ax.transData.inverted()
    widths = []
    for artist in probe:
        box = artist.get_window_extent(renderer)
        (x0, _), (x1, _) = inv.transform([(box.x0, box.y0), (box.x1, box.y1)])
        widths.append(abs(x1 - x0))
        artist.remove()
    lo, hi = ax.get_xlim()
    xs = clamp_labels([e[0] for e in evts], widths, lo, hi)
    rows = stack_labels(xs, widths, 0.004 * (hi - lo))
    depth = max(rows) + 1
    ax.set_ylim(0, depth)
    for (_, kind, _), x, label, row in zip(evts, xs, texts, rows, strict=True):
        ax.text(x, depth - 1 - row + 0.1, label, fontsize=STRIP_FONT, ha="center",
                va="bottom", color="0.25" if kind == "liftoff" else "0.45")
    return depth


def _strip_rows(evts: list[tuple[float, str, tuple[str, ...]]], width_in: float,
                span: float) -> int:
    """The rows of event labels a strip ``width_in`` inches wide needs (an upper bound)."""
    if not evts:
        return 0
    per_char = 0.66 * STRIP_FONT / 72.0  # inches per character, generous
    widths = [(1 + len("+".join(legs))) * per_char * span / width_in for _, _, legs in evts]
    lo = min(e[0] for e in evts) - 0.01 * span
    xs = clamp_labels([e[0] for e in evts], widths, lo, lo + 1.02 * span)
    return max(stack_labels(xs, widths, 0.004 * span)) + 1


def nice_top(value: float) -> float:
    """A round upper limit for a band: 1, 2, 2.5 or 5 times a power of ten, >= ``value``."""
    if not np.isfinite(value) or value <= 0:
        return 1.0
    power = 10.0 ** np.floor(np.log10(value))
    for step in (1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0):
        if step * power >= value * (1 - 1e-12):
            return float(step * power)
    return float(10 * power)


def _values(rows: pd.DataFrame, column: str, scale: float, zero_in_swing: bool) -> np.ndarray:
    """A leg's quantity over the rows: NaN without an answer, 0 in swing for forces."""
    answered = has_forces(rows)
    y = (rows[column].to_numpy(dtype=float) / scale if column in rows
         else np.full(len(rows), np.nan))
    if zero_in_swing:  # a leg in the air carries no force
        y = np.where(answered & np.isnan(y), 0.0, y)
    return np.where(answered, y, np.nan)


def _bands(ax: Axes, col: Column, legs: Sequence[str], top: float,
           evts: list[tuple[float, str, tuple[str, ...]]], markers: bool,
           labels: bool) -> None:
    """One band per leg (top to bottom) in one axes: the leg's curve, swing, its events."""
    from matplotlib.patches import Rectangle

    rows = col.rows
    n = len(legs)
    pitch = top * BAND_PITCH
    t = rows["t"].to_numpy(dtype=float)
    lo, hi = (float(t.min()), float(t.max())) if len(t) else (0.0, 1.0)
    answered = has_forces(rows)
    ticks, names = [], []
    for i, leg in enumerate(legs):
        base = (n - 1 - i) * pitch
        for a, b in swings(evts, leg, lo, hi):
            ax.add_patch(Rectangle((a, base), b - a, top, color=SWING, linewidth=0,
                                   zorder=0))
        for kind in ("liftoff", "touchdown"):
            when = [w for w, k, legs_ in evts
                    if k == kind and any(leg_matches(leg, x) for x in legs_)]
            if when:
                ax.vlines(when, base, base + top, colors="0.45",
                          linestyles="dashed" if kind == "liftoff" else "dotted",
                          linewidth=0.7, zorder=1)
        ax.axhline(base, color="0.6", linewidth=0.6, zorder=1)
        y = _values(rows, f"{col.quantity}.{leg}", col.scale, col.zero_in_swing)
        ax.plot(t, base + y, color=LEG_COLOURS[i % len(LEG_COLOURS)], linewidth=1.1,
                zorder=3, marker="o" if markers else None, markersize=1.8)
        if (~answered).any():
            ax.plot(t[~answered], np.full(int((~answered).sum()), base), "x", color="k",
                    markersize=3, zorder=4)
        ticks += [base, base + top]
        names += ["0", f"{top:g}"]
        if labels:
            ax.annotate(leg, xy=(0, base + top / 2), xycoords=("axes fraction", "data"),
                        xytext=(-LEG_LABEL_PT, 0), textcoords="offset points", ha="right",
                        va="center", fontsize=8, color=LEG_COLOURS[i % len(LEG_COLOURS)])
    ax.set_yticks(ticks, names if labels else [""] * len(ticks))
    ax.set_ylim(-0.04 * top, (n - 1) * pitch + top * 1.04)
    ax.set_xlim(lo - 0.01 * (hi - lo or 1), hi + 0.01 * (hi - lo or 1))
    ax.spines[["top", "right"]].set_visible(False)
    ax.tick_params(length=2, pad=1.5)
    ax.set_title(col.title, fontsize=8, loc="left", pad=2)


def _legend_handles(evts: list[Any], no_answer: bool) -> list[Any]:
    handles: list[Any] = [
        Line2D([], [], color="0.45", linestyle="--", linewidth=0.8,
               label="lift-off of the band's leg (↑ above)"),
        Line2D([], [], color="0.45", linestyle=":", linewidth=0.8,
               label="touch-down (↓ above)"),
        Patch(color=SWING, label="in swing: no force")]
    if no_answer:
        handles.append(Line2D([], [], color="k", marker="x", linestyle="", markersize=4,
                              label="no forces (status not optimal)"))
    return handles if evts else handles[3:]


@dataclass(frozen=True)
class Column:
    """One column of small multiples: a title, the rows, which quantity, its scale."""

    title: str
    rows: pd.DataFrame
    quantity: str
    scale: float
    zero_in_swing: bool


def small_multiples(columns: Sequence[Column], legs: Sequence[str], *, width: float,
                    band: float, share_y: bool, markers: bool, ylabel: str = "",
                    per_row: int | None = None) -> Figure:
    """One panel per :class:`Column` (``per_row`` to a row), one band per leg in each.

    Each panel has a strip of event labels on top (its own time axis).  A fixed
    layout (margins in inches, no layout engine): a strip is as tall as its rows
    of labels need.
    """
    n = max(1, len(legs))
    per_row = per_row or max(1, len(columns))
    m = min(per_row, max(1, len(columns)))
    blocks = -(-max(1, len(columns)) // per_row)
    first = columns[0].rows if columns else pd.DataFrame()
    evts = events(first) if len(first) else []
    t = first["t"].to_numpy(dtype=float) if len(first) else np.zeros(1)
    span = float(t.max() - t.min()) or 1.0
    longest = max((len(leg) for leg in legs), default=2)
    left = 0.42 + 0.065 * longest + (0.18 if ylabel else 0.0)
    col_gap = 0.14 if share_y else 0.42 + 0.065 * longest
    panel_w = (width - left - RIGHT_IN - col_gap * (m - 1)) / m
    strip_rows = _strip_rows(evts, panel_w, span)
    strip = STRIP_ROW_IN * strip_rows + (0.04 if strip_rows else 0.0)
    title_h, block_gap = 0.2, 0.36
    panel_h = n * band
    block_h = strip + title_h + panel_h
    no_answer = any(bool((~has_forces(c.rows)).any()) for c in columns)
    legend_h = 0.22 if evts or no_answer else 0.0
    height = TOP_IN + blocks * block_h + (blocks - 1) * block_gap + BOTTOM_IN + legend_h
    fig = Figure(figsize=(width, height))

    def box(x: float, y_top: float, w: float, h: float) -> tuple[float, float, float, float]:
        """An axes rectangle in figure fractions from inches (y from the top)."""
        return (x / width, 1.0 - (y_top + h) / height, w / width, h / height)

    tops = [nice_top(float(np.max(np.nan_to_num(np.concatenate(
        [_values(c.rows, f"{c.quantity}.{leg}", c.scale, c.zero_in_swing) for leg in legs]
        + [np.zeros(1)]), nan=0.0)))) for c in columns]
    if share_y and tops:
        tops = [max(tops)] * len(tops)
    share_x: Axes | None = None
    for k, col in enumerate(columns):
        b, j = divmod(k, per_row)
        x = left + j * (panel_w + col_gap)
        y0 = TOP_IN + b * (block_h + block_gap)
        ax = fig.add_axes(box(x, y0 + strip + title_h, panel_w, panel_h), sharex=share_x)
        share_x = share_x or ax
        _bands(ax, col, legs, tops[k], evts, markers, labels=j == 0 or not share_y)
        if b < blocks - 1 and k + per_row < len(columns):
            ax.tick_params(labelbottom=False)
        if strip_rows:
            _event_strip(fig, fig.add_axes(box(x, y0, panel_w, strip), sharex=share_x), evts)
    bottom_y = height - BOTTOM_IN - legend_h
    files = set(first["event"].astype(str)) <= {"file"} if len(first) else False
    fig.text((left + (width - left - RIGHT_IN) / 2) / width, 1.0 - (bottom_y + 0.36) / height,
             "stance (file order)" if files else "time t (s)", ha="center", va="center",
             fontsize=8)
    if ylabel:
        fig.text(0.1 / width, 1.0 - (TOP_IN + (bottom_y - TOP_IN) / 2) / height, ylabel,
                 rotation=90, ha="center", va="center", fontsize=8)
    handles = _legend_handles(evts, no_answer)
    if handles:
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False,
                   fontsize=7, bbox_to_anchor=(0.5, 0.0), borderaxespad=0.1)
    return fig


def grid_figure(columns: Sequence[tuple[str, pd.DataFrame]], legs: Sequence[str],
                column: str, scale: float, ylabel: str, *, zero_in_swing: bool,
                markers: bool = True, width: float = 11.0) -> Figure:
    """Fig. 4: one column per method (``(title, rows)``), one row per leg, y shared."""
    cols = [Column(title, rows, column, scale, zero_in_swing) for title, rows in columns]
    return small_multiples(cols, legs, width=width, band=0.42, share_y=True,
                           markers=markers, ylabel=ylabel, per_row=3)


def draw_grid(columns: Sequence[tuple[str, pd.DataFrame]], legs: Sequence[str], column: str,
              scale: float, ylabel: str, prefix: str, *, zero_in_swing: bool,
              markers: bool = True, width: float = 11.0) -> str:
    """:func:`grid_figure` as inline SVG."""
    with mpl.rc_context(RC):
        fig = grid_figure(columns, legs, column, scale, ylabel, zero_in_swing=zero_in_swing,
                          markers=markers, width=width)
        return to_svg(fig, prefix)


def variant_figure(rows: pd.DataFrame, legs: Sequence[str], peak_load: float) -> Figure:
    """One variant: per leg (rows), normal force / peak load and epsilon (two columns)."""
    cols = [Column("normal force / peak load", rows, "fn", peak_load, True),
            Column("friction ratio ε", rows, "eps", 1.0, False)]
    return small_multiples(cols, legs, width=8.0, band=0.42, share_y=False, markers=False)


def draw_variant(rows: pd.DataFrame, legs: Sequence[str], peak_load: float,
                 prefix: str) -> str:
    """:func:`variant_figure` as inline SVG."""
    with mpl.rc_context(RC):
        return to_svg(variant_figure(rows, legs, peak_load), prefix)


def timing_figure(ours: dict[str, float], paper: dict[str, float], prefix: str) -> str:
    """Average time per solve relative to method (a): measured here and on the VAX 8500.

    ``ours`` and ``paper`` map a scheme letter to its average time (any unit);
    both are divided by scheme ``a``'s, so the bars compare orderings and ratios.
    """
    schemes = [k for k in sorted(ours) if k in paper and np.isfinite(ours[k])]
    with mpl.rc_context(RC):
        fig = Figure(figsize=(6.4, 2.4), layout="constrained")
        ax = fig.add_subplot()
        x = np.arange(len(schemes))
        for shift, data, label, colour in (
                (-0.2, ours, "forcedist, this machine", "#1f77b4"),
                (0.2, paper, "paper, VAX 8500 (Table 2)", "#7f7f7f")):
            ax.bar(x + shift, [data[k] / data["a"] for k in schemes], width=0.4, label=label,
                   color=colour)
        ax.set_yscale("log")
        ax.set_xticks(x, [f"({k})" for k in schemes])
        ax.set_xlabel("method of the paper")
        ax.set_ylabel("average time / method (a) (-)")
        ax.grid(True, axis="y", color="0.9", linewidth=0.6)
        ax.legend(frameon=False)
        return to_svg(fig, prefix)


#: Line styles of the friction models in the region figures (outlines, so that the
#: nested polygons stay apart).
MODEL_STYLES: tuple[Any, ...] = ("-", "--", ":", "-")


def regions_figure(instants: Sequence[tuple[str, Sequence[Any]]], prefix: str) -> str:
    """Support regions of a few instants, side by side: each model's inner polygon outlined.

    The pyramid's region is filled (the paper's model), the others are outlines in
    their colour and style, the contacts black dots, the CoM a cross, axes at equal
    scale (the plane's coordinates, metres).
    """
    with mpl.rc_context(RC):
        n = max(1, len(instants))
        fig = Figure(figsize=(2.5 * n + 0.4, 3.2), layout="constrained")
        names: list[str] = []
        for k, (title, regions) in enumerate(instants):
            ax = fig.add_subplot(1, n, k + 1)
            first = regions[0]
            shown = [first.contacts, first.com[None, :]]
            for i, region in enumerate(regions):
                colour = MODEL_COLOURS[i % len(MODEL_COLOURS)]
                if k == 0:
                    names.append(str(region.friction))
                if region.empty or len(region.vertices) < 2:
                    continue
                ring = np.vstack([region.vertices, region.vertices[:1]])
                if i == 0:
                    ax.fill(ring[:, 0], ring[:, 1], color=colour, alpha=0.15, linewidth=0)
                ax.plot(ring[:, 0], ring[:, 1], color=colour, linewidth=1.2,
                        linestyle=MODEL_STYLES[i % len(MODEL_STYLES)])
                if region.bounded:
                    shown.append(region.vertices)
            ax.plot(first.contacts[:, 0], first.contacts[:, 1], "o", color="k", markersize=3)
            ax.plot([first.com[0]], [first.com[1]], "x", color="k", markersize=7,
                    markeredgewidth=2)
            fit_axes(ax, shown)
            ax.set_xlabel("x (m)")
            if k == 0:
                ax.set_ylabel("y (m)")
            ax.set_title(title, fontsize=7.5)
            ax.grid(True, linewidth=0.4, alpha=0.5)
        handles: list[Any] = [
            Line2D([], [], color=MODEL_COLOURS[i % len(MODEL_COLOURS)], linewidth=1.2,
                   linestyle=MODEL_STYLES[i % len(MODEL_STYLES)], label=name)
            for i, name in enumerate(names)]
        handles += [Line2D([], [], color="k", marker="o", linestyle="", markersize=3,
                           label="contacts"),
                    Line2D([], [], color="k", marker="x", linestyle="", markersize=6,
                           markeredgewidth=2, label="CoM")]
        fig.legend(handles=handles, loc="outside lower center", ncol=len(handles),
                   frameon=False)
        return to_svg(fig, prefix)


def margin_figure(series: pd.DataFrame, prefix: str) -> str:
    """CoM margin over time per friction model (``t``, ``friction``, ``com_margin_m``)."""
    with mpl.rc_context(RC):
        fig = Figure(figsize=(8.0, 2.6), layout="constrained")
        ax = fig.add_subplot()
        for k, (friction, sel) in enumerate(series.groupby("friction", sort=False)):
            sel = sel.sort_values(["t", "stance_id"])
            ax.plot(sel["t"], 100.0 * sel["com_margin_m"], linewidth=1.1,
                    color=MODEL_COLOURS[k % len(MODEL_COLOURS)], label=str(friction),
                    marker="o", markersize=2)
        ax.axhline(0.0, color="0.3", linewidth=0.7)
        ax.set_xlabel("time t (s)")
        ax.set_ylabel("CoM margin (cm)")
        ax.grid(True, color="0.9", linewidth=0.6)
        ax.legend(frameon=False, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.25))
        return to_svg(fig, prefix)
