"""The README's Python example runs as printed, from any working directory."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]


def test_readme_example_runs(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                             capsys: pytest.CaptureFixture[str]) -> None:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, re.S)
    assert block is not None
    code = block.group(1)
    assert 8 <= len(code.strip().splitlines()) <= 12
    monkeypatch.chdir(tmp_path)  # not the project's root: the data come from the package
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out.split()
    assert out[:2] == ["optimal", "True"]
    assert "forcedist.data.path(" in code
