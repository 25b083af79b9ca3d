"""The report's figures: event labels that never overlap, SVG ids unique in a page."""

from __future__ import annotations

import re

import matplotlib as mpl
import numpy as np
import pandas as pd
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from reports.report_helpers import page_ids

from forcedist.reports.figures import (
    STRIP_FONT,
    clamp_labels,
    grid_figure,
    leg_matches,
    stack_labels,
    swings,
    variant_figure,
)
from forcedist.reports.svg import RC, clean_svg, to_svg

QUAD = ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")


def _trot(legs: tuple[str, ...], pairs: list[tuple[float, str, str]]) -> pd.DataFrame:
    """Rows of a walk: before/after each event, diagonal legs lifting off together."""
    rows = []
    for t, kind, names in pairs:
        for when in ("before", "after"):
            row: dict[str, object] = {"t": t, "stance_id": len(rows), "event": f"{kind}-{when}",
                                      "event_leg": names, "status": "optimal",
                                      "max_force": 1.0}
            for i, leg in enumerate(legs):
                row[f"fn.{leg}"] = 100.0 + 10 * i + t
                row[f"eps.{leg}"] = 0.1 + 0.01 * i
            rows.append(row)
    return pd.DataFrame(rows)


#: A trot: FL+HR and FR+HL lift off and touch down together, some events 10 ms apart.
TROT = [(0.0, "liftoff", "FL+HR"), (0.01, "liftoff", "FR"), (0.3, "touchdown", "FL+HR"),
        (0.31, "touchdown", "FR"), (0.32, "liftoff", "HL"), (0.6, "touchdown", "HL"),
        (0.6, "liftoff", "FL+HR"), (0.605, "liftoff", "FR"), (0.9, "touchdown", "FL+HR"),
        (0.91, "touchdown", "FR")]


def _texts(fig: mpl.figure.Figure) -> list[tuple[mpl.axes.Axes, mpl.text.Text]]:
    """The event labels of a figure (text in the strips), with their axes."""
    return [(ax, t) for ax in fig.axes for t in ax.texts if t.get_fontsize() == STRIP_FONT]


def _overlaps(fig: mpl.figure.Figure) -> list[tuple[str, str]]:
    renderer = FigureCanvasAgg(fig).get_renderer()
    found = _texts(fig)
    boxes = [(t.get_text(), t.get_window_extent(renderer)) for _, t in found]
    bad = []
    for i, (a, box_a) in enumerate(boxes):
        for b, box_b in boxes[i + 1:]:
            if box_a.overlaps(box_b):
                bad.append((a, b))
    # and each label lies inside its strip, not across the next panel's
    for ax, text in found:
        box, frame = text.get_window_extent(renderer), ax.get_window_extent(renderer)
        if box.x0 < frame.x0 - 0.5 or box.x1 > frame.x1 + 0.5:
            bad.append((text.get_text(), "outside its panel"))
    return bad


@pytest.mark.parametrize("legs, events", [(QUAD, TROT)], ids=["trot"])
def test_event_labels_of_a_grid_never_overlap(legs: tuple[str, ...],
                                              events: list[tuple[float, str, str]]) -> None:
    rows = _trot(legs, events)
    with mpl.rc_context(RC):
        fig = grid_figure([(f"({k})", rows) for k in "abcdef"], list(legs), "fn", 100.0,
                          "normal force / peak load", zero_in_swing=True)
        texts = [t.get_text() for _, t in _texts(fig)]
        assert texts.count("↑FL+HR") == 2 * 6 and texts.count("↓FR") == 2 * 6
        assert _overlaps(fig) == []
        # the same in the variant figure (two panels side by side)
        assert _overlaps(variant_figure(rows, list(legs), 100.0)) == []


def test_label_stacking() -> None:
    xs, widths = [0.0, 0.05, 0.1, 1.0, 1.0], [0.2, 0.2, 0.2, 0.2, 0.2]
    rows = stack_labels(xs, widths, 0.01)
    assert rows == [0, 1, 2, 0, 1]
    placed = [(x - w / 2, x + w / 2, r) for x, w, r in zip(xs, widths, rows, strict=True)]
    for i, (a0, a1, ra) in enumerate(placed):
        for b0, b1, rb in placed[i + 1:]:
            assert ra != rb or a1 + 0.01 <= b0 or b1 + 0.01 <= a0
    assert clamp_labels([0.0, 0.5, 1.0], [0.2, 0.2, 0.2], 0.0, 1.0) == [0.1, 0.5, 0.9]


def test_a_foot_belongs_to_its_gait_leg() -> None:
    assert leg_matches("FL_FOOT", "FL") and leg_matches("L1", "L1")
    assert not leg_matches("FL_FOOT", "F") and not leg_matches("L10", "L1")
    events = [(0.1, "liftoff", ("FL", "HR")), (0.4, "touchdown", ("FL", "HR")),
              (0.8, "liftoff", ("FL",))]
    assert swings(events, "FL_FOOT", 0.0, 1.0) == [(0.1, 0.4), (0.8, 1.0)]
    assert swings(events, "FR_FOOT", 0.0, 1.0) == []


def test_svg_ids_are_unique_to_their_figure_and_resolve() -> None:
    from matplotlib.figure import Figure

    svgs = []
    for k in range(3):  # alike figures: matplotlib would give them the same ids
        with mpl.rc_context(RC):
            fig = Figure(figsize=(3, 2))
            ax = fig.add_subplot()
            ax.plot(np.arange(5), np.arange(5) ** 2, marker="o")
            ax.set_title("alike")
            svgs.append(to_svg(fig, f"f{k + 1}"))
    page = "<html><body>" + "".join(svgs) + "</body></html>"
    parsed = page_ids(page)
    assert parsed.ids and len(parsed.ids) == len(set(parsed.ids))
    assert set(parsed.refs) <= set(parsed.ids)
    for k, svg in enumerate(svgs):
        assert all(i.startswith(f"f{k + 1}-") for i in page_ids(svg).ids)
    assert "<metadata>" not in page and "font-family" not in page


def test_clean_svg_drops_unreferenced_ids_and_prefixes_the_rest() -> None:
    text = ('<?xml version="1.0"?><svg xmlns="http://www.w3.org/2000/svg"><defs>'
            '<clipPath id="p1"><rect x="0.123456" y="1" width="2" height="3"/></clipPath>'
            '</defs><g id="figure_1"><path id="m1" d="M 0.14 0.26 L 1.99 2"/>'
            '<use xlink:href="#m1" x="1" y="2"/><path clip-path="url(#p1)" d="M 1 1"/></g>'
            "</svg>")
    out = clean_svg(text, "x")
    assert 'id="figure_1"' not in out and 'id="x-p1"' in out and 'id="x-m1"' in out
    assert 'href="#x-m1"' in out and "url(#x-p1)" in out
    assert 'd="M 0.1 0.3 L 2 2"' in out and 'x="0.1"' in out
    assert not re.search(r"<\?xml", out)
