"""The study report's figures: the paper's Fig. 4 panels as inline SVG.

Figures are drawn with matplotlib's object API (no pyplot state) and
returned as SVG text without XML prolog, ready to embed in the page.  The
SVG is deterministic (a fixed hash salt for element ids, no date), so two
renders of one table are byte-identical.
"""

from __future__ import annotations

import io
import re
from typing import Any

import matplotlib as mpl
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from forcedist.reports.data import has_forces

#: Leg colours (matplotlib's tab10), in the robot's leg order.
LEG_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
               "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")
_RC: Any = {"svg.hashsalt": "forcedist-report", "svg.fonttype": "path", "font.size": 9.0}


def to_svg(fig: Figure) -> str:
    """The figure as an inline ``<svg>`` element (no XML prolog or DOCTYPE)."""
    buf = io.StringIO()
    with mpl.rc_context(_RC):
        fig.savefig(buf, format="svg", metadata={"Date": None})
    text = buf.getvalue()
    text = text[text.index("<svg"):].strip()
    # the RDF metadata block names a licence and a creator URL: not needed inline
    return re.sub(r"\s*<metadata>.*?</metadata>", "", text, count=1, flags=re.S)


def _events(rows: pd.DataFrame) -> list[tuple[float, str, str]]:
    """(time, kind, leg) of the case's lift-off and touch-down instants."""
    found = set()
    for t, event, leg in zip(rows["t"], rows["event"], rows["event_leg"], strict=True):
        for kind in ("liftoff", "touchdown"):
            if str(event).startswith(kind):
                found.add((float(t), kind, str(leg)))
    return sorted(found)


def _mark_events(ax: Axes, events: list[tuple[float, str, str]]) -> list[Line2D]:
    """Vertical lines at the lift-off (dashed) and touch-down (dotted) instants."""
    style: dict[str, Any] = {"liftoff": "--", "touchdown": ":"}
    for t, kind, leg in events:
        ax.axvline(t, color="0.55", linestyle=style[kind], linewidth=0.8, zorder=0)
        if leg:
            ax.annotate(leg, (t, 1.0), xycoords=("data", "axes fraction"), fontsize=6,
                        ha="center", va="bottom", color="0.35")
    return [Line2D([], [], color="0.55", linestyle=style[k], linewidth=0.8,
                   label=k.replace("liftoff", "lift-off").replace("touchdown", "touch-down"))
            for k in ("liftoff", "touchdown") if any(e[1] == k for e in events)]


def _panel(
    rows: pd.DataFrame, legs: list[str], prefix: str, scale: float, title: str, ylabel: str,
    zero_in_swing: bool,
) -> Figure:
    """One Fig. 4 panel: a per-leg quantity over time, events marked."""
    fig = Figure(figsize=(6.4, 3.0), layout="constrained")
    ax = fig.add_subplot()
    t = rows["t"].to_numpy(dtype=float)
    answered = has_forces(rows)
    for i, leg in enumerate(legs):
        y = rows[f"{prefix}.{leg}"].to_numpy(dtype=float) / scale
        if zero_in_swing:  # a leg in the air carries no force
            y = np.where(answered & np.isnan(y), 0.0, y)
        y = np.where(answered, y, np.nan)
        ax.plot(t, y, color=LEG_COLOURS[i % len(LEG_COLOURS)], linewidth=1.3,
                marker="o", markersize=2.5, label=f"leg {leg}")
    extra = _mark_events(ax, _events(rows))
    if (~answered).any():
        ax.plot(t[~answered], np.zeros(int((~answered).sum())), "x", color="k",
                markersize=5, label="no forces (status not optimal)")
    files = set(rows["event"]) <= {"file"}  # a folder of stance files without times
    ax.set_xlabel("stance (file order)" if files else "time t (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9, loc="left", pad=12)
    ax.set_ylim(bottom=0.0)
    ax.grid(True, color="0.9", linewidth=0.6)
    handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=[*handles, *extra], loc="center left", bbox_to_anchor=(1.01, 0.5),
              fontsize=7, frameon=False)
    return fig


def force_figure(rows: pd.DataFrame, legs: list[str], peak_load: float, title: str) -> str:
    """Normal force per leg over time, as a fraction of the peak load (Fig. 4)."""
    return to_svg(_panel(rows, legs, "fn", peak_load, title,
                         "normal force / peak load (-)", zero_in_swing=True))


def epsilon_figure(rows: pd.DataFrame, legs: list[str], title: str) -> str:
    """Friction ratio epsilon (tangential / normal force) per leg over time (Fig. 4)."""
    return to_svg(_panel(rows, legs, "eps", 1.0, title,
                         "friction ratio ε (-)", zero_in_swing=False))


def timing_figure(ours: dict[str, float], paper: dict[str, float]) -> str:
    """Average time per solve relative to method (a): measured here and on the VAX 8500.

    ``ours`` and ``paper`` map a scheme letter to its average time (any unit);
    both are divided by scheme ``a``'s, so the bars compare orderings and ratios.
    """
    schemes = [k for k in sorted(ours) if k in paper and np.isfinite(ours[k])]
    fig = Figure(figsize=(6.4, 2.8), layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(schemes))
    for shift, data, label, colour in ((-0.2, ours, "forcedist, this machine", "#1f77b4"),
                                       (0.2, paper, "paper, VAX 8500 (Table 2)", "#7f7f7f")):
        ax.bar(x + shift, [data[k] / data["a"] for k in schemes], width=0.4, label=label,
               color=colour)
    ax.set_yscale("log")
    ax.set_xticks(x, [f"({k})" for k in schemes])
    ax.set_xlabel("method of the paper")
    ax.set_ylabel("average time / method (a) (-)")
    ax.grid(True, axis="y", color="0.9", linewidth=0.6)
    ax.legend(fontsize=7, frameon=False)
    return to_svg(fig)
