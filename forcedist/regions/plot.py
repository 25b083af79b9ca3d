"""Drawings of support regions: contacts, each friction model's polygons, the CoM.

matplotlib's object API (no pyplot state, so no backend to choose and no
warnings); the SVG is deterministic (fixed hash salt, no date).  Coordinates
are the regions' plane coordinates in metres, axes at equal scale.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from forcedist.errors import InputError
from forcedist.regions.region import Region

#: One colour per friction model, in the order drawn (matplotlib's tab10).
COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
_RC: Any = {"svg.hashsalt": "forcedist-region", "svg.fonttype": "path", "font.size": 9.0}


def fit_axes(ax: Axes, shown: Sequence[np.ndarray]) -> None:
    """Axes around these (k, 2) point sets, 8 % of the larger span as margin (at least
    1 mm), one metre the same length on both axes."""
    points = np.vstack(shown)
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = 0.08 * max(float(np.max(hi - lo)), 1e-3)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")


def draw(ax: Axes, regions: Sequence[Region], title: str | None = None) -> None:
    """Draw ``regions`` (one stance, one plane) on ``ax``.

    Each region: its inner polygon filled and outlined, its outer polygon
    dashed (they coincide at the default tolerance, to the eye).  The
    contacts are black dots (projected on the plane along its normal), the
    CoM a cross.  An unbounded region is drawn clipped to the view.
    """
    if not regions:
        raise InputError("no region to draw")
    first = regions[0]
    shown = [first.contacts, first.com[None, :]]
    for k, region in enumerate(regions):
        colour = COLOURS[k % len(COLOURS)]
        label = f"{region.friction}: {_describe(region)}"
        if region.empty:
            ax.plot([], [], color=colour, label=label)
            continue
        if len(region.vertices) >= 3:
            ax.add_patch(Polygon(region.vertices, closed=True, facecolor=colour, alpha=0.18,
                                 edgecolor=colour, linewidth=1.4, label=label))
        else:  # a point or a segment
            ax.plot(region.vertices[:, 0], region.vertices[:, 1], color=colour, marker="o",
                    linewidth=1.4, label=label)
        if len(region.outer) >= 3:
            ring = np.vstack([region.outer, region.outer[:1]])
            ax.plot(ring[:, 0], ring[:, 1], color=colour, linewidth=0.8, linestyle="--")
        if region.bounded:
            shown.append(region.outer)
    ax.plot(first.contacts[:, 0], first.contacts[:, 1], "o", color="black", markersize=4,
            label="contacts")
    ax.plot([first.com[0]], [first.com[1]], "x", color="black", markersize=8,
            markeredgewidth=2, label="CoM")
    fit_axes(ax, shown)
    names = ("x", "y") if first.plane.horizontal_plane else ("u", "v")
    ax.set_xlabel(f"{names[0]} (m)")
    ax.set_ylabel(f"{names[1]} (m)")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=7,
              frameon=False)
    if title:
        ax.set_title(title, fontsize=9)


def _describe(region: Region) -> str:
    if region.empty:
        return "empty"
    if not region.bounded:
        return "unbounded"
    return f"{region.area:.4g} m², CoM margin {region.com_margin:+.3g} m"


def figure(regions: Sequence[Region], title: str | None = None) -> Figure:
    """A figure of ``regions`` (see :func:`draw`)."""
    fig = Figure(figsize=(6.4, 6.4), layout="constrained")
    draw(fig.add_subplot(), regions, title)
    return fig


def save(regions: Sequence[Region], path: str | Path, title: str | None = None) -> Path:
    """Write the drawing to ``path``; the format is the suffix's (svg, png, pdf)."""
    out = Path(path)
    suffix = out.suffix.lower().lstrip(".")
    if suffix not in ("svg", "png", "pdf"):
        raise InputError(f"cannot draw to {out.name!r}: give a .svg, .png or .pdf path")
    fig = figure(regions, title)
    try:
        with mpl.rc_context(_RC):
            fig.savefig(out, format=suffix, metadata={"Date": None} if suffix == "svg" else None)
    except OSError as exn:
        raise InputError(f"cannot write {out}: {exn}") from exn
    return out
