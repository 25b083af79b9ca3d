"""A real Dask cluster on 127.0.0.1: ``dask scheduler`` and two ``dask worker`` processes.

The processes are started by the fixture, in process groups of their own, and
killed (SIGKILL) when the module's tests end, whatever happened.  The workers
solve the small study with ``STUDY_FAKES_DELAY`` (0.2 s a fake solve), so that
a study takes a few seconds and can be interrupted.  Checked: the rows equal the
serial run's; killing a worker mid-run loses nothing; killing the client and
resuming loses nothing (and duplicates nothing).
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
import pytest
from studies.study_helpers import SMALL_ROWS, assert_same_rows, write_spec

from forcedist.studies import ROW_KEY, load, run_study
from forcedist.studies.dataset import read_manifest

pytestmark = pytest.mark.timeout(240)
DASK = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
#: Seconds to wait for the cluster to come up.
START_S = 90


@dataclass
class Cluster:
    address: str
    log: Path
    scheduler: subprocess.Popen[bytes]
    workers: list[subprocess.Popen[bytes]] = field(default_factory=list)

    def add_worker(self, name: str) -> subprocess.Popen[bytes]:
        env = {**os.environ, "STUDY_FAKES_DELAY": "0.2"}
        assert DASK is not None
        proc = _start([DASK, "worker", self.address, "--nthreads", "1", "--name", name,
                       "--no-dashboard", "--host", "127.0.0.1"], self.log / f"{name}.log", env)
        self.workers.append(proc)
        return proc

    def wait_for(self, count: int) -> None:
        from dask.distributed import Client

        with Client(self.address, timeout="30s") as client:
            client.wait_for_workers(count, timeout=START_S)


def _start(argv: list[str], log: Path, env: dict[str, str] | None = None
           ) -> subprocess.Popen[bytes]:
    with open(log, "wb") as out:
        return subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True)


def _kill(proc: subprocess.Popen[bytes]) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(timeout=30)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Cluster]:
    if DASK is None:
        pytest.skip("the 'dask' command (dask[distributed]) is not installed")
    log = tmp_path_factory.mktemp("dask-logs")
    port = _free_port()
    scheduler = _start([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                        "--no-dashboard"], log / "scheduler.log")
    c = Cluster(f"tcp://127.0.0.1:{port}", log, scheduler)
    try:
        c.add_worker("w0")
        c.add_worker("w1")
        c.wait_for(2)
        yield c
    finally:
        for proc in [*c.workers, scheduler]:
            _kill(proc)


@pytest.fixture(scope="module")
def serial(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, pd.DataFrame]:
    tmp = tmp_path_factory.mktemp("dask-serial")
    spec = write_spec(tmp)
    return spec, run_study(spec, tmp / "out", workers=0, progress=False).table


def _parts(out: Path) -> int:
    manifest = out / "results" / "manifest.jsonl"
    return manifest.read_text().count('"part"') if manifest.is_file() else 0


def _wait(condition: object, timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:  # type: ignore[operator]
        time.sleep(0.02)
    assert condition(), "timed out"  # type: ignore[operator]


def test_the_cluster_gives_the_serial_rows(cluster: Cluster, serial: tuple[Path, pd.DataFrame],
                                           tmp_path: Path) -> None:
    spec, table = serial
    run = run_study(spec, tmp_path / "out", scheduler=cluster.address, progress=False)
    assert run.solved == SMALL_ROWS
    assert_same_rows(run.table, table)


def test_killing_the_client_and_resuming_loses_nothing(cluster: Cluster,
                                                       serial: tuple[Path, pd.DataFrame],
                                                       tmp_path: Path) -> None:
    spec, table = serial
    out = tmp_path / "out"
    code = ("import sys; from forcedist.studies import run_study; run_study(sys.argv[1], "
            "sys.argv[2], scheduler=sys.argv[3], progress=False, chunk_rows=1, part_rows=1)")
    client = subprocess.Popen([sys.executable, "-c", code, str(spec), str(out),
                               cluster.address], start_new_session=True)
    try:
        _wait(lambda: _parts(out) >= 2)
    finally:
        _kill(client)
    done = read_manifest(out / "results")
    assert done is not None and 2 <= len(done.parts) < 7
    assert not load(out).duplicated(list(ROW_KEY)).any()
    run = run_study(spec, out, scheduler=cluster.address, progress=False)
    assert run.skipped == done.rows and run.skipped + run.solved == SMALL_ROWS
    assert_same_rows(run.table, table)


def test_killing_a_worker_mid_run_loses_nothing(cluster: Cluster,
                                                serial: tuple[Path, pd.DataFrame],
                                                tmp_path: Path) -> None:
    spec, table = serial
    out = tmp_path / "out"
    result: dict[str, object] = {}

    def study() -> None:
        try:
            result["run"] = run_study(spec, out, scheduler=cluster.address, progress=False,
                                      chunk_rows=1, part_rows=1)
        except BaseException as exn:  # reported below, in the test's thread
            result["error"] = exn

    thread = threading.Thread(target=study)
    thread.start()
    try:
        _wait(lambda: _parts(out) >= 1)
        victim = cluster.workers.pop(0)
        _kill(victim)  # the worker and its nanny: gone for good
    finally:
        thread.join(120)
        cluster.add_worker(f"w{len(cluster.workers) + 2}")  # for any later test
    assert "error" not in result, result.get("error")
    run = result["run"]
    assert run.solved == SMALL_ROWS  # type: ignore[attr-defined]
    assert_same_rows(run.table, table)  # type: ignore[attr-defined]
