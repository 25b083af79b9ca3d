"""``forcedist study`` and ``forcedist report``: every flag checked before work, one-line errors."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import pytest
from studies.study_helpers import write_spec

from forcedist.cli import main
from forcedist.studies import dask_

WALK_SPEC = """
name = "walk"
solvers = ["highs"]
[[cases]]
robot = "asv"
terrain = "rough"
seeds = [0]
duration = 1.0
[[formulations]]
method = "equilibrating"
"""


def _refused(capsys: pytest.CaptureFixture[str], args: list[str], *needles: str) -> str:
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("forcedist: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in err, err
    return err


@pytest.mark.parametrize(("flags", "needle"), [
    (["--time-limit", "-5"], "--time-limit must be a positive number of seconds, got -5.0"),
    (["--time-limit", "0"], "--time-limit must be a positive"),
    (["--time-limit", "nan"], "--time-limit must be a positive"),
    (["--time-limit", "inf"], "--time-limit must be a positive"),
    (["--time-limit", "soon"], "--time-limit must be a number, got 'soon'"),
    (["--workers", "-1"], "--workers must be an integer >= 0"),
    (["--workers", "two"], "--workers must be an integer, got 'two'"),
    (["--workers", "1.5"], "--workers must be an integer"),
    (["--scheduler", "foo"], "--scheduler 'foo': give 'local'"),
    (["--scheduler", "tcp://"], "--scheduler 'tcp://'"),
    (["--scheduler", "http://host:8786"], "tcp://HOST:8786"),
])
def test_bad_flags_are_refused_at_once(flags: list[str], needle: str, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    spec = write_spec(tmp_path)
    start = time.monotonic()
    _refused(capsys, ["study", str(spec), "--out", str(tmp_path / "out"), *flags], needle)
    assert time.monotonic() - start < 5 and not (tmp_path / "out").exists()


def test_out_naming_a_file_is_refused(tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    spec = write_spec(tmp_path)
    taken = tmp_path / "taken.txt"
    taken.write_text("not a folder")
    _refused(capsys, ["study", str(spec), "--out", str(taken)], "is a file; give a folder")
    assert taken.read_text() == "not a folder"
    _refused(capsys, ["report", str(tmp_path), "--out", str(taken)], "is a file")
    _refused(capsys, ["report", str(taken)], "no results.parquet")
    _refused(capsys, ["report", str(tmp_path / "missing")], "no results.parquet")


def test_a_binary_spec_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "bad.toml"
    spec.write_bytes(b"\xff\xfe\x00binary")
    _refused(capsys, ["study", str(spec)], "not UTF-8 text")


def test_an_unreachable_scheduler_is_contacted_first(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str],
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """Contacted before any case is planned or walk built; a clear message, within the timeout."""
    monkeypatch.setattr(dask_, "CONNECT_TIMEOUT_S", 2.0)
    planned = []
    monkeypatch.setattr("forcedist.studies.runner.plan_cases", planned.append)
    spec = tmp_path / "walk.toml"
    spec.write_text(WALK_SPEC)
    start = time.monotonic()
    _refused(capsys, ["study", str(spec), "--out", str(tmp_path / "out"), "--scheduler",
                      "tcp://127.0.0.1:1"],
             "cannot reach the Dask scheduler at tcp://127.0.0.1:1 within 2 s", "dask scheduler")
    assert time.monotonic() - start < 20 and planned == []


def test_study_prints_its_progress_phases_and_the_report(tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]
                                                         ) -> None:
    spec = write_spec(tmp_path)
    out = tmp_path / "out"
    assert main(["study", str(spec), "--out", str(out), "--workers", "0", "--no-csv"]) == 0
    captured = capsys.readouterr()
    assert "14 rows (14 solved now, 0 already done)" in captured.out
    assert "rendering the report of 14 rows" in captured.err
    assert (out / "index.html").is_file() and not (out / "results.csv").exists()
    meta = json.loads((out / "meta.json").read_text())
    assert meta["run"]["completed"] is True and len(meta["runs"]) == 1


def test_dask_is_quiet_and_starts_no_dashboard(tmp_path: Path,
                                               capfd: pytest.CaptureFixture[str]) -> None:
    from forcedist.studies.dask_ import connect

    client, cluster = connect("local", 1)
    try:  # no dashboard; the scheduler's health routes on a free port, not on :8787
        assert client.scheduler_info()["services"].get("dashboard") != 8787
        assert "distributed.dashboard.scheduler" not in sys.modules
    finally:
        client.close()
        cluster.close()
    spec = write_spec(tmp_path)
    assert main(["study", str(spec), "--out", str(tmp_path / "out"), "--scheduler", "local",
                 "--workers", "1", "--no-report"]) == 0
    err = capfd.readouterr().err
    assert "INFO" not in err and "distributed" not in err, err


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc (Linux)")
def test_an_unwritable_out_is_one_line(tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    spec = write_spec(tmp_path)
    _refused(capsys, ["study", str(spec), "--out", "/proc/forcedist-test"],
             "cannot write the study's output")
    _refused(capsys, ["report", str(tmp_path), "--out", "/proc/forcedist-test"],
             "cannot write the report")


def test_no_python_warning_reaches_the_terminal_from_a_worker(
        tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    """The small study's fake LP (a cvxpy problem of constants, through HiGHS) makes
    cvxpy's bound propagation warn in the worker process; it is logged, not printed."""
    spec = write_spec(tmp_path)
    assert main(["study", str(spec), "--out", str(tmp_path / "out"), "--workers", "1",
                 "--no-report"]) == 0
    err = capfd.readouterr().err
    assert "Warning" not in err and "warnings.warn" not in err, err


def test_the_command_renders_its_report_in_a_new_program_image(tmp_path: Path) -> None:
    """``forcedist study`` (the command, not ``main()``) execs ``forcedist report``: the
    same lines, the study's exit status, and the runner's memory gone (10^6 rows: the
    whole command's peak in the report, not the runner's leftovers beside it)."""
    import subprocess

    spec = write_spec(tmp_path)
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "forcedist", "study", str(spec), "--out",
                           str(out), "--workers", "1", "--no-csv"], capture_output=True,
                          text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    assert "14 rows (14 solved now, 0 already done)" in done.stdout
    assert done.stdout.rstrip().splitlines()[-1].startswith(f"report: {out / 'index.html'}")
    assert "tables:" not in done.stdout  # forcedist report's own last line, not a study's
    assert "rendering the report of 14 rows" in done.stderr and "report: done in" in done.stderr
    assert "Traceback" not in done.stderr and "Warning" not in done.stderr
    assert (out / "index.html").is_file() and (out / "summary.md").is_file()


def test_report_rows_flag_is_checked(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "r").mkdir()
    _refused(capsys, ["report", str(tmp_path / "r"), "--rows", "-3"], "--rows must be >= 0")
