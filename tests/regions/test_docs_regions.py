"""The README's support-region example runs as printed; docs/regions.md keeps the numbers."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from forcedist.regions import ROUTES, support
from forcedist.regions.problem import BOX

ROOT = Path(__file__).parents[2]


def test_readme_region_example_runs(monkeypatch: pytest.MonkeyPatch,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Support regions"):]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block is not None
    monkeypatch.chdir(ROOT)
    exec(compile(block.group(1), "README.md", "exec"), {})
    out = capsys.readouterr().out.split()
    assert out[0] == "ok" and float(out[1]) > 0 and out[3] == "True"


def test_docs_state_the_defaults() -> None:
    text = (ROOT / "docs" / "regions.md").read_text()
    assert "`tol = 1e-3`" in text and f"default {support.MAX_SOLVES}" in text
    for _bound, route in ROUTES["LP"] + ROUTES["SOCP"]:
        assert f"`{route}`" in text
    assert f"|s_k| <= {BOX:g}" in text
