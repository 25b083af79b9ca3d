"""The same chunks on a Dask cluster: a ``LocalCluster`` or an existing scheduler's address.

Each Dask task is one chunk (:func:`forcedist.studies.tasks.run_chunk`): the
worker builds the case (a walk: from the spec entry, no shared folder needed),
solves its cells and returns its rows as an Arrow table; the client writes
them to the dataset.  Workers need forcedist (same version) and the spec's
plugins importable, nothing else.

- The time limit: each solve call runs in a thread joined with it; past it the
  cell is solved one stance at a time, and a stance past it becomes a failed
  row (the thread cannot be killed and runs on in the background until it
  returns: a limitation of running in someone else's process).
- A worker that dies (killed, a native crash) is restarted by its nanny and
  its tasks go to the other workers.  Once Dask gives up on a chunk
  (``KilledWorker``: it killed ``distributed.scheduler.allowed-failures`` + 1
  workers) the chunk is sent again one stance a task; a stance whose task
  Dask gives up on becomes a failed row with Dask's reason.
- At most :data:`IN_FLIGHT` chunks per worker thread are submitted at a time.
"""

from __future__ import annotations

import logging
import re
import threading
from collections.abc import Sequence
from typing import Any

import numpy as np
import pyarrow as pa

from forcedist.errors import InputError
from forcedist.studies.pool import TableSink
from forcedist.studies.rows import CaseArrays, block, to_table
from forcedist.studies.tasks import Chunk, ChunkStats, cell_keys, log_warnings, run_chunk

log = logging.getLogger(__name__)
_LOCK = threading.Lock()
#: Chunks submitted per worker thread at a time.
IN_FLIGHT = 3
#: Seconds to reach a scheduler before giving up.
CONNECT_TIMEOUT_S = 10.0
_ADDRESS = re.compile(r"^(tcp|tls|ws|wss|ucx|inproc)://[^\s:/]+(:\d{1,5})?/?$")


class SchedulerError(InputError):
    """The Dask scheduler given cannot be used (a bad address, or it does not answer)."""


def check_address(scheduler: str) -> None:
    """Refuse a ``--scheduler`` that is neither ``local`` nor a scheduler address."""
    if scheduler != "local" and not _ADDRESS.match(scheduler):
        raise SchedulerError(f"--scheduler {scheduler!r}: give 'local' (a Dask LocalCluster) "
                             "or a scheduler address such as tcp://HOST:8786")


def connect(scheduler: str, workers: int, *, dashboard: bool = False,
            quiet: bool = True, timeout_s: float | None = None) -> tuple[Any, Any]:
    """A Dask client (and the ``LocalCluster`` it started, or ``None``).

    Dask's own logging is kept at ERROR unless ``quiet`` is false; the
    dashboard is started only when asked.
    """
    check_address(scheduler)
    timeout_s = CONNECT_TIMEOUT_S if timeout_s is None else timeout_s
    import dask
    from dask.distributed import Client, LocalCluster

    if quiet:
        for name in ("distributed", "bokeh", "tornado"):
            logging.getLogger(name).setLevel(logging.ERROR)
    if scheduler == "local":
        # Without a dashboard the scheduler still serves its health routes over HTTP, on
        # :8787 unless told otherwise: a free port then, and no dashboard on it.
        with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
            cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1,
                                   processes=True,
                                   dashboard_address=":8787" if dashboard else ":0",
                                   scheduler_kwargs={"dashboard": dashboard},
                                   silence_logs=logging.ERROR if quiet else logging.INFO)
        if dashboard:
            log.warning("dask dashboard: %s", cluster.dashboard_link)
        return Client(cluster), cluster
    try:
        client = Client(scheduler, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError) as exn:
        raise SchedulerError(f"cannot reach the Dask scheduler at {scheduler} within "
                             f"{timeout_s:g} s ({type(exn).__name__}); start one with "
                             "'dask scheduler' and workers with 'dask worker ADDRESS', or "
                             "use --scheduler local") from None
    if dashboard:
        log.warning("dask dashboard: %s", client.dashboard_link)
    return client, None


def dask_chunk(chunk: Chunk, plugins: Sequence[str],
               time_limit_s: float) -> tuple[pa.Table, ChunkStats]:
    """Run one chunk on a Dask worker, each solve call in a thread with the time limit."""
    from forcedist.studies.entries import import_plugin

    log_warnings()
    for module in plugins:
        import_plugin(module)
    with _LOCK:  # formulations cache their problems per process
        return run_chunk(chunk, time_limit_s=time_limit_s)


def run_dask(client: Any, chunks: Sequence[Chunk], sink: TableSink, time_limit_s: float,
             plugins: Sequence[str] = ()) -> None:
    """Send the chunks to Dask and pass each chunk's table to ``sink`` as it completes."""
    from dask.distributed import as_completed

    threads = sum(client.nthreads().values()) or 1
    queue = list(reversed(chunks))
    live: dict[Any, Chunk] = {}
    retries: dict[int, dict[tuple[int, int], pa.Table | None]] = {}
    done = as_completed()

    def submit(chunk: Chunk) -> None:
        future = client.submit(dask_chunk, chunk, tuple(plugins), time_limit_s, pure=False)
        live[future] = chunk
        done.add(future)

    while queue and len(live) < IN_FLIGHT * threads:
        submit(queue.pop())
    for future in done:
        chunk = live.pop(future)
        try:
            table, stats = future.result()
        except Exception as exn:
            reason = f"dask: {type(exn).__name__}: {exn}"
            future.release()
            if chunk.only is None:  # the whole chunk failed: one stance a task
                log.warning("dask: %s failed (%s); solving it one stance a task",
                            chunk.name, reason)
                retries[chunk.index] = {}
                for u, (case, _) in enumerate(chunk.units):
                    for si in range(case.n):
                        retries[chunk.index][(u, si)] = None
                        submit(chunk.retry(only=(u, si)))
                continue
            table, stats = _failed_stance(chunk, reason), ChunkStats(rows=1)
        else:
            future.release()
        if chunk.only is None:
            sink(chunk, table, stats)
        else:
            parts = retries[chunk.index]
            parts[chunk.only] = table
            if all(t is not None for t in parts.values()):
                del retries[chunk.index]
                whole = pa.concat_tables([parts[k] for k in sorted(parts)])  # type: ignore[misc]
                sink(chunk.retry(only=None), whole, ChunkStats(rows=whole.num_rows))
        while queue and len(live) < IN_FLIGHT * threads:
            submit(queue.pop())


def _failed_stance(chunk: Chunk, reason: str) -> pa.Table:
    """The failed row of one stance (``chunk.only``) whose task Dask gave up on."""
    assert chunk.only is not None
    u, si = chunk.only
    case, cell = chunk.units[u]
    log.warning("dask: %s %s stance %d: %s", case.name, cell.variant, si, reason)
    try:
        stances = case.stances()
    except Exception:
        stances = None
    arrays = CaseArrays(case, chunk.legs, stances)
    rows = block(arrays, cell_keys(chunk.study, case, cell), np.array([si], dtype=np.int64),
                 failed={si: reason}, extra=dict(chunk.extra))
    return to_table([rows], chunk.columns)
