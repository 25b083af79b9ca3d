"""``forcedist solvers``: every route with its classes, installed or not, and its version."""

from __future__ import annotations

import importlib.metadata
import json

import pytest

from forcedist.cli import main
from forcedist.solvers import Route, get_route, registered, route_names
from forcedist.solvers.cvxpy_ import cvxpy_backend


def test_table_lists_every_route(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solvers"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:4] == ["route", "classes", "installed", "version"]
    body = {line.split()[0]: line for line in lines[1:]}
    assert sorted(body) == route_names()
    assert "LP QP SOCP" in body["clarabel"] and "default" not in body["clarabel"]
    assert "default for" in body["native:clarabel"] and "SOCP" in body["native:clarabel"]
    assert "default for LP (up to" in body["native:simplex"]
    assert "where native:simplex is not installed" in body["native:daqp"]
    quadprog = body["qpsolvers:quadprog"].split()
    assert quadprog[1:4] == ["QP", "yes", importlib.metadata.version("quadprog")]
    assert f"qpsolvers {importlib.metadata.version('qpsolvers')}" in body["qpsolvers:daqp"]


def test_json_and_missing_route(capsys: pytest.CaptureFixture[str]) -> None:
    ghost = Route("ghost", frozenset({"SOCP"}), cvxpy_backend("CLARABEL"), "cvxpy:clarabel",
                  modules=("forcedist_no_such_module",), package="forcedist-no-such",
                  install="pip install forcedist-no-such")
    with registered(ghost):
        assert main(["solvers", "--json"]) == 0
    rows = {r["route"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["ghost"]["installed"] is False and rows["ghost"]["version"] is None
    assert rows["ghost"]["install"] == "pip install forcedist-no-such"
    assert rows["scipy:highs"]["classes"] == ["LP"]
    assert rows["highs"]["version"] == get_route("highs").version == importlib.metadata.version(
        "highspy")


def test_highs_banner_does_not_corrupt_json() -> None:
    # A fresh process: HiGHS prints a banner on its first construction unless silenced.
    import subprocess
    import sys
    from importlib.resources import files

    stance = str(files("forcedist") / "data" / "asv-uneven.json")
    done = subprocess.run(
        [sys.executable, "-m", "forcedist", "solve", stance, "-m", "min-max-force",
         "-s", "highs", "--json"], capture_output=True, text=True, timeout=120, check=True)
    payload = json.loads(done.stdout)
    assert payload["solver"] == "highs" and payload["status"] == "optimal"
    assert "HiGHS" not in done.stdout
