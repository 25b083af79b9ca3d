"""A solver that raises, hangs or crashes its process costs one failed row, never the study."""

from __future__ import annotations

from pathlib import Path

from studies.study_helpers import write_spec

from forcedist.studies import run_study

BROKEN = """
[[formulations]]
method = "study-fake-raise"

[[formulations]]
method = "study-fake-hang"

[[formulations]]
method = "study-fake-crash"

[[formulations]]
method = "equilibrating"
"""


def test_broken_solvers_give_failed_rows_and_the_study_completes(tmp_path: Path) -> None:
    spec = write_spec(tmp_path, BROKEN, stances=1)
    run = run_study(spec, tmp_path / "out", time_limit_s=1.0, progress=False)
    table = run.table.set_index(["method", "solver"])
    assert len(table) == 7  # (raise, hang, crash) x (clarabel, highs) + equilibrating
    for solver in ("clarabel", "highs"):
        raised = table.loc[("study-fake-raise", solver)]
        assert raised.status == "error" and not raised.verified
        assert raised.message == "RuntimeError: fake back-end blew up"
        hung = table.loc[("study-fake-hang", solver)]
        assert hung.status == "error" and "time limit of 1 s exceeded" in hung.message
        crashed = table.loc[("study-fake-crash", solver)]
        assert crashed.status == "error" and "died (signal SIGKILL)" in crashed.message
    ok = table.loc[("equilibrating", "")]
    assert ok.status == "optimal" and ok.verified
    assert (tmp_path / "out" / "results.parquet").is_file()


def test_raising_and_hanging_solvers_on_dask_give_failed_rows(tmp_path: Path) -> None:
    body = BROKEN.replace('[[formulations]]\nmethod = "study-fake-crash"\n', "")
    spec = write_spec(tmp_path, body, stances=1)
    run = run_study(spec, tmp_path / "out", scheduler="local", workers=2, time_limit_s=1.0,
                    progress=False)
    table = run.table.set_index(["method", "solver"])
    assert len(table) == 5
    for solver in ("clarabel", "highs"):
        assert table.loc[("study-fake-raise", solver)].message == (
            "RuntimeError: fake back-end blew up")
        hung = table.loc[("study-fake-hang", solver)]
        assert hung.status == "error" and "time limit of 1 s exceeded" in hung.message
    assert table.loc[("equilibrating", "")].verified


def test_a_crash_on_dask_costs_one_row(tmp_path: Path) -> None:
    """Dask gives up on the chunk (KilledWorker); sent again one stance a task, only the
    stances that crash are failed rows."""
    body = ('[[formulations]]\nmethod = "study-fake-crash"\nsolvers = ["highs"]\n'
            '[[formulations]]\nmethod = "equilibrating"\n')
    spec = write_spec(tmp_path, body, stances=2)
    run = run_study(spec, tmp_path / "out", scheduler="local", workers=1, time_limit_s=10.0,
                    progress=False)
    table = run.table
    assert len(table) == 4
    crashed = table[table.method == "study-fake-crash"]
    assert (crashed.status == "error").all()
    assert crashed.message.str.contains("KilledWorker").all(), list(crashed.message)
    ok = table[table.method == "equilibrating"]
    assert (ok.status == "optimal").all() and ok.verified.all()
