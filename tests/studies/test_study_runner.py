"""The study runner end to end on the small study: table shape, values, resume, parallel runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from studies.study_helpers import SMALL_FORMULATIONS, SMALL_ROWS, assert_same_rows, write_spec

import forcedist
from forcedist.errors import InputError
from forcedist.studies import load, run_study
from forcedist.studies.dataset import read_manifest
from forcedist.studies.reader import read_csv
from forcedist.studies.results import KEY_COLUMNS, ROW_KEY, schema

LEGS = ["L1", "R1", "L2", "L3", "R3"]


@pytest.fixture(scope="module")
def serial(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, pd.DataFrame]:
    tmp = tmp_path_factory.mktemp("serial")
    spec = write_spec(tmp)
    run = run_study(spec, tmp / "out", progress=False)
    assert (run.solved, run.skipped) == (SMALL_ROWS, 0)
    return spec, run.table


def test_table_has_the_schema_and_sorted_rows(serial: tuple[Path, pd.DataFrame]) -> None:
    spec, table = serial
    out = spec.parent / "out"
    assert len(table) == SMALL_ROWS
    assert list(table.columns) == list(schema(LEGS))
    assert {c: str(t) for c, t in table.dtypes.items()} == schema(LEGS)
    saved = pd.read_parquet(out / "results.parquet")
    pd.testing.assert_frame_equal(saved, table)
    pd.testing.assert_frame_equal(read_csv(out / "results.csv", LEGS), table)
    assert table.equals(table.sort_values(list(KEY_COLUMNS)).reset_index(drop=True))
    assert sorted(set(table.solver)) == ["", "clarabel", "highs"]
    assert set(table.status) == {"optimal"} and table.verified.all()
    meta = json.loads((out / "meta.json").read_text())
    assert meta["spec"]["name"] == "small" and len(meta["spec"]["sha256"]) == 64
    assert meta["legs"] == {"stances/pair": LEGS}
    assert meta["versions"]["cvxpy"] and meta["machine"]["cpu_count"] >= 1
    assert [r["run"]["solved"] for r in meta["runs"]] == [SMALL_ROWS]


def test_the_dataset_holds_every_row_once(serial: tuple[Path, pd.DataFrame]) -> None:
    """The parts, read in the order written, are the table's rows: one part, 7 cells."""
    spec, table = serial
    manifest = read_manifest(spec.parent / "out" / "results")
    assert manifest is not None and manifest.rows == SMALL_ROWS
    cells = [c for cells, _ in manifest.parts.values() for c in cells]
    assert len(cells) == len(set(cells)) == 7  # 2 stances per cell
    parts = pd.concat([pd.read_parquet(spec.parent / "out" / "results" / name)
                       for name in manifest.parts])
    resorted = parts.sort_values(list(KEY_COLUMNS)).reset_index(drop=True)
    pd.testing.assert_frame_equal(resorted, table)


def test_load_prunes_columns_filters_and_is_lazy_when_asked(
        serial: tuple[Path, pd.DataFrame]) -> None:
    spec, table = serial
    out = spec.parent / "out"
    some = load(out, columns=["method", "solver", "fz.L1"])
    pd.testing.assert_frame_equal(some, table[["method", "solver", "fz.L1"]])
    mmf = load(out, columns=["solver", "objective"],
               filters=[("method", "==", "min-max-force")])
    expected = table.loc[table.method == "min-max-force", ["solver", "objective"]]
    pd.testing.assert_frame_equal(mmf, expected.reset_index(drop=True))
    dataset = load(out, columns=["stance_id", "objective"], lazy="arrow")
    assert dataset.schema.names == ["stance_id", "objective"]
    assert dataset.count_rows() == SMALL_ROWS
    np.testing.assert_array_equal(dataset.to_table().column("objective").to_numpy(),
                                  table["objective"].to_numpy())
    frame = load(out, columns=["stance_id", "load"], lazy="dask")
    assert int(frame["stance_id"].sum().compute()) == int(table["stance_id"].sum())
    # a running (or killed) study has no results.parquet: the dataset's parts are read
    with pytest.raises(InputError, match="no column"):
        load(out, columns=["nope"])
    with pytest.raises(InputError, match="no results.parquet"):
        load(spec.parent / "nothing")


def test_rows_match_direct_solves(serial: tuple[Path, pd.DataFrame]) -> None:
    """Each row's numbers are those of forcedist.solve on the same stance file."""
    spec, table = serial
    for sid in (0, 1):
        stance = forcedist.Stance.from_json(spec.parent / "stances" / f"stance-{sid}.json")
        for method in ("equilibrating",):
            row = table[(table.stance_id == sid) & (table.method == method)].iloc[0]
            sol = forcedist.solve(stance, method)
            np.testing.assert_allclose(row.load, np.linalg.norm(stance.wrench[:3]), rtol=1e-12)
            for i, leg in enumerate(stance.names):
                f = sol.forces[i]
                np.testing.assert_allclose([row[f"fx.{leg}"], row[f"fy.{leg}"], row[f"fz.{leg}"]],
                                           f, rtol=1e-12)
                n = stance.normals[i]
                fn = f @ n
                np.testing.assert_allclose(row[f"fn.{leg}"], fn, rtol=1e-12)
                np.testing.assert_allclose(row[f"eps.{leg}"], np.linalg.norm(f - fn * n) / fn,
                                           rtol=1e-10)
            assert row.n_support == stance.n == 5
            np.testing.assert_allclose(row.max_force, np.linalg.norm(sol.forces, axis=1).max())
        for solver in ("clarabel", "highs"):
            row = table[(table.stance_id == sid) & (table.method == "min-max-force")
                        & (table.solver == solver)].iloc[0]
            sol = forcedist.solve(stance, "min-max-force", solver=solver, norm="inf",
                                  tie_break=True)
            assert row.norm == "inf" and row.status == sol.status == "optimal"
            np.testing.assert_allclose(row.objective, sol.objective, rtol=1e-9)
            np.testing.assert_allclose(row["fz.L1"], sol.forces[0, 2], rtol=1e-6)
        lp = table[(table.stance_id == sid) & (table.method == "study-fake-lp")]
        # Two solvers, one LP: the optima agree (the forces need not: ties).
        np.testing.assert_allclose(lp.objective.iloc[0], lp.objective.iloc[1], rtol=1e-6)
        assert (lp.solver_version != "").all()
        for extras, times in zip(lp.extras, lp.extras_times, strict=True):
            assert json.loads(extras) == {"phase": {"name": "only"}}
            assert json.loads(times)["phase.solve_time_s"] > 0


def test_rerun_skips_everything_and_meta_keeps_both_runs(
        serial: tuple[Path, pd.DataFrame]) -> None:
    spec, table = serial
    first = json.loads((spec.parent / "out" / "meta.json").read_text())["runs"][0]
    run = run_study(spec, spec.parent / "out", progress=False)
    assert (run.solved, run.skipped) == (0, SMALL_ROWS)
    pd.testing.assert_frame_equal(run.table, table)
    runs = json.loads((spec.parent / "out" / "meta.json").read_text())["runs"]
    assert runs[0] == first and [r["run"]["solved"] for r in runs] == [SMALL_ROWS, 0]


def test_killed_run_resumes_to_the_same_table(serial: tuple[Path, pd.DataFrame],
                                              tmp_path: Path) -> None:
    """SIGKILL once two parts are committed (one cell a chunk, one chunk a part)."""
    spec, table = serial
    out = tmp_path / "killed"
    env = {**os.environ, "STUDY_FAKES_DELAY": "0.3"}
    code = ("from forcedist.studies import run_study; import sys; "
            "run_study(sys.argv[1], sys.argv[2], progress=False, chunk_rows=1, part_rows=1)")
    proc = subprocess.Popen([sys.executable, "-c", code, str(spec), str(out)], env=env,
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    manifest = out / "results" / "manifest.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (
            not manifest.is_file() or manifest.read_text().count('"part"') < 2):
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    saved = read_manifest(out / "results")
    assert saved is not None and 2 <= len(saved.parts) < 7
    assert not (out / "results.parquet").exists()
    partial = load(out)  # the committed parts: no row twice
    assert len(partial) == saved.rows == 2 * len(saved.parts)
    assert not partial.duplicated(list(ROW_KEY)).any()
    run = run_study(spec, out, progress=False)
    assert (run.skipped, run.solved) == (saved.rows, SMALL_ROWS - saved.rows)
    assert_same_rows(run.table, table)
    warm = run.table[run.table.method == "study-fake-warm"]
    load0 = warm.load.iloc[0]
    assert [json.loads(e)["warm_from"] for e in warm.extras] == [None, None, load0, load0]


@pytest.mark.parametrize("mode", [{"workers": 2}, {"scheduler": "local", "workers": 2}],
                         ids=["workers-2", "dask-local"])
def test_parallel_runs_give_the_serial_table(serial: tuple[Path, pd.DataFrame],
                                             tmp_path: Path, mode: dict) -> None:
    spec, table = serial
    run = run_study(spec, tmp_path / "out", progress=False, **mode)
    assert run.solved == SMALL_ROWS
    assert_same_rows(run.table, table)


def test_a_filtered_run_gives_the_rows_of_the_full_run(serial: tuple[Path, pd.DataFrame],
                                                       tmp_path: Path) -> None:
    spec, table = serial
    run = run_study(spec, tmp_path / "out", only_solvers=["highs"], progress=False)
    assert set(run.table.solver) == {"highs"} and run.solved == 6
    expected = table[table.solver == "highs"].reset_index(drop=True)
    assert_same_rows(run.table, expected)


def test_cells_the_spec_no_longer_has_are_dropped(serial: tuple[Path, pd.DataFrame],
                                                  tmp_path: Path) -> None:
    spec, table = serial
    out = tmp_path / "out"
    run_study(spec, out, only_methods=["equilibrating", "study-fake-lp"], progress=False)
    smaller = write_spec(tmp_path, SMALL_FORMULATIONS.replace(
        '[[formulations]]\nmethod = "study-fake-lp"\n', ""))
    run = run_study(smaller, out, progress=False)
    assert run.skipped == 2 and set(run.table.method) == {
        "equilibrating", "min-max-force", "study-fake-warm"}
    expected = table[table.method != "study-fake-lp"].reset_index(drop=True)
    assert_same_rows(run.table, expected)
    manifest = read_manifest(out / "results")
    assert manifest is not None and manifest.rows == len(expected)
    assert sorted(p.name for p in (out / "results").glob("part-*")) == sorted(manifest.parts)


def test_a_table_of_the_earlier_runner_is_taken_over(serial: tuple[Path, pd.DataFrame],
                                                     tmp_path: Path) -> None:
    """results.parquet without a dataset: its complete cells are done, the others solved."""
    spec, table = serial
    out = tmp_path / "old"
    out.mkdir()
    partial = table[~((table.method == "study-fake-lp") & (table.stance_id == 1))]
    partial.drop(columns=["extras_times"]).to_parquet(out / "results.parquet", index=False)
    run = run_study(spec, out, progress=False)
    assert (run.skipped, run.solved) == (SMALL_ROWS - 4, 4)  # two fake-lp cells, 2 rows each
    assert_same_rows(run.table, table)


DEFAULT_ROUTES = """
[[formulations]]
method = "min-max-force"
friction = ["pyramid", "cone"]

[[formulations]]
method = "equilibrating"
"""


def test_solver_default_takes_forcedist_s_route_and_names_it(tmp_path: Path) -> None:
    """``solvers = "default"``: one variant per friction model, solved as forcedist.solve
    with no solver solves it (the same forces to 1e-9 of the load, the tie-break on), the
    answering route in the ``route`` column; closed forms keep solver and route ""."""
    spec = write_spec(tmp_path, DEFAULT_ROUTES, name="defaults")
    spec.write_text(spec.read_text().replace('solvers = ["clarabel", "highs"]',
                                             'solvers = "default"'))
    table = run_study(spec, tmp_path / "out", workers=0, progress=False).table
    assert len(table) == 2 * 3
    mmf = table[table.method == "min-max-force"]
    assert set(mmf.solver) == {"default"} and (mmf.status == "optimal").all()
    closed = table[table.method == "equilibrating"]
    assert (closed.solver == "").all() and (closed.route == "").all()
    for _, row in mmf.iterrows():
        stance = forcedist.Stance.from_json(spec.parent / "stances"
                                            / f"stance-{row.stance_id}.json")
        sol = forcedist.solve(stance, "min-max-force", friction=row.friction)
        # a batch's LPs run on the default route's kept session, a lone stance on a
        # fresh solve of the same route: the tie-broken forces agree
        assert row.route.startswith("native:") and sol.solver.startswith("native:")
        legs = [f"{q}.{name}" for name in stance.names for q in ("fx", "fy", "fz")]
        np.testing.assert_allclose(row[legs].to_numpy(float), sol.forces.reshape(-1),
                                   atol=1e-9 * stance.load)
    assert row.solver_version == f"forcedist {forcedist.__version__}"
