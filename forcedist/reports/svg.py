"""Inline SVG for the report: matplotlib figures without XML prolog, ids unique in the page.

matplotlib names the elements of every SVG alike (``figure_1``, ``patch_1``,
clip paths and markers by a hash of their content), so two figures in one page
repeat ids.  :func:`to_svg` drops every id that nothing in the figure refers
to and prefixes the others with the figure's own prefix, rewriting the
references (``url(#...)``, ``href="#..."``).  Coordinates in path data are
rounded to 0.1 pt (a figure's points are 1/72 inch: a tenth is below a pixel)
and text is kept as ``<text>`` (``svg.fonttype: none``), which keeps the page
small.  The output is deterministic: a fixed hash salt, no date.
"""

from __future__ import annotations

import io
import re
from typing import Any

import matplotlib as mpl
from matplotlib.figure import Figure

#: matplotlib settings for every report figure.
RC: Any = {"svg.hashsalt": "forcedist-report", "svg.fonttype": "none", "font.size": 8.0,
           "font.family": "sans-serif", "axes.titlesize": 8.0, "axes.labelsize": 8.0,
           "xtick.labelsize": 7.0, "ytick.labelsize": 7.0, "legend.fontsize": 7.0}

_ID = re.compile(r'\sid="([^"]+)"')
_REF = re.compile(r'(url\(#|href="#)([^)"]+)')
_PATH = re.compile(r'(\sd=")([^"]*)(")')
_COORD = re.compile(r'(\s(?:x|y|width|height)=")(-?\d+\.\d+)(")')
_NUMBER = re.compile(r"-?\d+\.\d+")


def _round(match: re.Match[str]) -> str:
    value = f"{float(match.group(0)):.1f}"
    return "0" if value in ("0.0", "-0.0") else value.removesuffix(".0")


def clean_svg(text: str, prefix: str) -> str:
    """An SVG document as an inline element with ids unique to ``prefix`` (see module doc)."""
    text = text[text.index("<svg"):].strip()
    # the RDF metadata block names a licence and a creator URL: not needed inline
    text = re.sub(r"\s*<metadata>.*?</metadata>", "", text, count=1, flags=re.S)
    text = re.sub(r"<!--.*?-->", "", text, flags=re.S)
    # matplotlib's global rule (* {stroke-linejoin ...}) is in the page's CSS, once
    text = re.sub(r'<style type="text/css">\*\{[^}]*\}\s*</style>', "", text)
    text = re.sub(r"<defs>\s*</defs>", "", text)
    used = {m.group(2) for m in _REF.finditer(text)}

    def rename(match: re.Match[str]) -> str:
        name = match.group(1)
        return f' id="{prefix}-{name}"' if name in used else ""

    text = _ID.sub(rename, text)
    text = _REF.sub(lambda m: f"{m.group(1)}{prefix}-{m.group(2)}", text)
    text = _PATH.sub(lambda m: m.group(1) + _NUMBER.sub(_round, m.group(2)) + m.group(3),
                     text)
    text = _COORD.sub(lambda m: m.group(1) + _NUMBER.sub(_round, m.group(2)) + m.group(3),
                      text)
    # the page's CSS sets the font once (svg text); no rotation by zero degrees
    text = re.sub(r"font-family: [^;\"]*;? ?", "", text)
    text = re.sub(r' transform="rotate\(-?0 [^"]*\)"', "", text)
    text = re.sub(r"\s*\n\s*", " ", text)
    text = re.sub(r' d="\s*([^"]*?)\s*"', r' d="\1"', text)
    text = re.sub(r" z ", "z", text)
    return _flatten_groups(text)


_G = re.compile(r"<g>|<g\s[^>]*>|</g>")


def _flatten_groups(text: str) -> str:
    """Drop ``<g>`` elements without attributes (their children stay)."""
    out: list[str] = []
    stack: list[bool] = []
    last = 0
    for match in _G.finditer(text):
        tag = match.group(0)
        out.append(text[last:match.start()])
        last = match.end()
        if tag == "</g>":
            if stack.pop():
                out.append(tag)
        else:
            keep = tag != "<g>"
            stack.append(keep)
            if keep:
                out.append(tag)
    out.append(text[last:])
    return re.sub(r">\s+<", "><", "".join(out))


def to_svg(fig: Figure, prefix: str) -> str:
    """The figure as an inline ``<svg>`` element whose ids all start with ``prefix``."""
    buf = io.StringIO()
    with mpl.rc_context(RC):
        fig.savefig(buf, format="svg", metadata={"Date": None})
    fig.clear()  # break the figure's reference cycles: its memory goes at once
    return clean_svg(buf.getvalue(), prefix)


def svg_ids(text: str) -> list[str]:
    """Every ``id`` attribute in a text (for checks)."""
    return _ID.findall(text)
