"""`make test` says what it runs and installs only what it needs (issue 13)."""

import re
from pathlib import Path

MAKEFILE = (Path(__file__).parents[1] / "Makefile").read_text()


def _recipe(target: str) -> str:
    match = re.search(rf"^{target}:[^\n]*\n((?:\t[^\n]*\n)*)", MAKEFILE, re.M)
    assert match is not None, target
    return match.group(1)


def test_each_step_of_make_test_says_what_it_runs() -> None:
    for target in ("lint", "typecheck", "pytest", "chromium", "test"):
        assert "@echo" in _recipe(target), target


def test_chromium_is_installed_only_when_missing_and_nothing_is_upgraded() -> None:
    chromium = _recipe("chromium")
    assert "test -x /usr/bin/chromium &&" in chromium  # the install is the || branch
    assert "--no-install-recommends" in chromium and "--no-upgrade" in chromium
    assert not re.search(r"apt(-get)? +(dist-|full-)?upgrade", MAKEFILE)
    assert "pip install" not in chromium
    for line in MAKEFILE.splitlines():  # pip only ever runs inside the venv
        if "pip install" in line and "@echo" not in line:
            assert "$(BIN)/python -m pip" in line
