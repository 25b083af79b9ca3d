"""Local worker processes that can be killed: a crash or a hang costs one row, not the study.

On Linux each worker is forked from the runner's process once forcedist, its
solvers and Pinocchio are imported there (:data:`START_METHOD`): the workers
share those pages with the runner until they write to them, which the tree's
memory shows (scale spec, two workers: 427-429 MB PSS for the tree against
543-548 spawned), and a worker is ready at once.  Elsewhere a worker is spawned
and imports them itself.  A worker imports the spec's plugins, says it is ready,
then solves one chunk at a time (:func:`forcedist.studies.tasks.run_chunk`) and
sends back its rows as one Arrow table.  Before each solve call it sends a
heartbeat naming the unit (case x cell) and stance (-1: the unit's batch), so the
parent, which waits on every worker's pipe and process sentinel, knows what a
death or a hang belongs to:

- past the time limit, the worker is killed; a dead or killed worker is
  replaced by a fresh one;
- the chunk is sent again, with the unit whose batch was running marked
  ``isolate`` (solved one stance at a time), or with the stance that was
  running marked failed (a row naming the signal, or the time limit).

The parent's own work is to hand out chunks and pass each table to ``sink``.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import signal
import sys
import time
import warnings
from collections import deque
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection, wait
from typing import Any

import pyarrow as pa

import forcedist.kernel as kernel
from forcedist.studies.tasks import Chunk, ChunkStats, log_warnings, run_chunk

log = logging.getLogger(__name__)

#: ``sink(chunk, table, stats)``: a chunk's rows, as they arrive.
TableSink = Callable[[Chunk, pa.Table, ChunkStats], None]
_READY = "ready"
#: Attempts at a chunk whose worker dies outside any solve (building the case).
MAX_ATTEMPTS = 3
#: Chunks in a worker's hands at once: the next one waits in its pipe, so that the
#: worker does not wait while this process writes the last one's rows.
PREFETCH = 2
#: How worker processes start: forked where the platform forks safely (Linux), so that
#: they share the runner's imported modules; spawned elsewhere.
START_METHOD = "fork" if sys.platform.startswith("linux") else "spawn"


def _quiet_logging() -> None:
    """A forked worker's logging as a spawned one's: no handler of the parent's (its
    INFO lines would print beside the progress), default levels."""
    root = logging.getLogger()
    for handler in list(root.handlers):
        root.removeHandler(handler)
    root.setLevel(logging.WARNING)
    for logger in logging.Logger.manager.loggerDict.values():
        if isinstance(logger, logging.Logger):
            logger.setLevel(logging.NOTSET)
            for handler in list(logger.handlers):
                logger.removeHandler(handler)
            logger.propagate = True


def _worker_main(conn: Connection, threads: int = 1) -> None:
    """Body of a worker process: solve chunks until told to stop.

    A message is a chunk, ``("plugins", modules)`` (import them) or ``None``
    (stop).  The worker's standard output goes to ``/dev/null``: some back-ends
    print banners from native code, and the study's own output is the parent's.
    The kernel's batches use ``threads`` threads: the runner's count
    (:func:`forcedist.kernel.threads`) shared among the workers.
    """
    from forcedist.studies.entries import import_plugin

    os.environ[kernel.THREADS_ENVIRONMENT] = str(threads)

    if START_METHOD == "fork":
        _quiet_logging()
    os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
    log_warnings()
    conn.send(_READY)

    def beat(unit: int, stance: int) -> None:
        conn.send(("solve", unit, stance))

    while True:
        try:
            message = conn.recv()
        except EOFError:  # the parent is gone (killed): nothing to report to
            return
        if message is None:
            return
        if isinstance(message, tuple):
            for module in message[1]:
                import_plugin(module)
            continue
        table, stats = run_chunk(message, heartbeat=beat)
        conn.send(("done", table, stats))


class _Worker:
    def __init__(self, ctx: Any, plugins: Sequence[str] | None, threads: int = 1) -> None:
        self.conn, child = ctx.Pipe()
        self.threads = threads
        self.process = ctx.Process(target=_worker_main, args=(child, threads), daemon=True)
        with warnings.catch_warnings():
            # Python 3.12+ warns of forking a process with threads (numpy's BLAS pool):
            # the child runs only forcedist's own single-threaded loop
            warnings.filterwarnings("ignore", category=DeprecationWarning,
                                    message=r".*fork\(\) may lead to deadlocks")
            self.process.start()
        child.close()
        if plugins is not None:
            self.conn.send(("plugins", tuple(plugins)))
        self.ready = False
        self.sent: deque[Chunk] = deque()  # in the worker's hands, the first one running
        self.solving: tuple[int, int] | None = None  # (unit, stance) of the solve call
        self.started = 0.0

    def send(self, chunk: Chunk) -> None:
        self.sent.append(chunk)
        self.conn.send(chunk)

    def kill(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join(5)
        self.conn.close()


def _death(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            return f"signal {signal.Signals(-code).name}"
        except ValueError:
            return f"signal {-code}"
    return f"exit code {code}"


class LocalPool:
    """Killable worker processes, started early (spawned ones import forcedist while
    the runner's process validates the spec and plans the cases)."""

    def __init__(self, workers: int) -> None:
        self.ctx = mp.get_context(START_METHOD)
        if START_METHOD == "fork":  # what the workers run, imported once, here
            import forcedist.robots.walk  # noqa: F401  (Pinocchio)
        self.plugins: tuple[str, ...] | None = None
        count = max(1, workers)
        #: the kernel's threads a worker may use: the cores shared among the workers
        self.threads = max(1, kernel.threads() // count)
        self.workers = [_Worker(self.ctx, None, self.threads) for _ in range(count)]

    def run(self, chunks: Sequence[Chunk], sink: TableSink, time_limit_s: float,
            plugins: Sequence[str] = ()) -> None:
        """Solve the chunks, passing each table to ``sink``.

        Parameters
        ----------
        time_limit_s
            Wall-clock limit per solve call (s), from the worker's heartbeat; a
            solve past it is killed (see the module docstring).
        """
        self.plugins = tuple(plugins)
        for w in self.workers:
            w.conn.send(("plugins", self.plugins))
        pool, ctx = self.workers, self.ctx
        pending = deque(chunks)
        while pending or any(w.sent for w in pool):
            for w in pool:  # a second chunk only while there are enough for the others
                while w.ready and pending and (not w.sent or (
                        len(w.sent) < PREFETCH and len(pending) > len(pool))):
                    w.send(pending.popleft())
            now = time.monotonic()
            busy = [w for w in pool if w.solving is not None]
            timeout = min((w.started + time_limit_s - now for w in busy), default=1.0)
            handles = [w.conn for w in pool] + [w.process.sentinel for w in pool]
            ready = set(wait(handles, timeout=max(0.0, timeout)))
            for i, w in enumerate(pool):
                if w.conn in ready or w.process.sentinel in ready:
                    pool[i] = _collect(w, ctx, self.plugins, sink, pending)
            now = time.monotonic()
            for i, w in enumerate(pool):
                if w.solving is not None and now - w.started > time_limit_s:
                    reason = (f"time limit of {time_limit_s:g} s exceeded; the worker process "
                              "was killed")
                    log.warning("%s: %s", w.sent[0].name if w.sent else "-", reason)
                    pool[i] = _replace(w, ctx, self.plugins, pending, reason)

    def close(self) -> None:
        """Stop the workers (idle ones are asked, busy ones killed); again: nothing."""
        workers, self.workers = self.workers, []
        for w in workers:
            if w.process.is_alive() and not w.sent and w.ready:
                try:
                    w.conn.send(None)
                except OSError:
                    pass
            w.kill()


def run_local(chunks: Sequence[Chunk], sink: TableSink, workers: int,
              time_limit_s: float, plugins: Sequence[str] = ()) -> None:
    """Solve the chunks in ``workers`` killable processes, passing each table to ``sink``."""
    pool = LocalPool(min(workers, max(1, len(chunks))))
    try:
        pool.run(chunks, sink, time_limit_s, plugins)
    finally:
        pool.close()


def _collect(w: _Worker, ctx: Any, plugins: Sequence[str] | None, sink: TableSink,
             pending: deque[Chunk]) -> _Worker:
    """Read what a worker sent; replace it with a fresh one if it died."""
    try:
        while w.conn.poll():
            message = w.conn.recv()
            if message == _READY:
                w.ready = True
            elif message[0] == "solve":
                w.solving, w.started = (message[1], message[2]), time.monotonic()
            elif w.sent:
                chunk, w.solving = w.sent.popleft(), None
                sink(chunk, message[1], message[2])
    except (EOFError, OSError):
        pass
    if w.process.is_alive():
        return w
    w.process.join(1)
    reason = _death(w.process.exitcode)
    if not w.ready:
        raise RuntimeError(f"a study worker process failed to start ({reason})")
    log.warning("worker died (%s) on %s", reason, w.sent[0].name if w.sent else "-")
    return _replace(w, ctx, plugins, pending, f"the worker process died ({reason}) during "
                                              "the solve")


def _replace(w: _Worker, ctx: Any, plugins: Sequence[str] | None, pending: deque[Chunk],
             reason: str) -> _Worker:
    """Kill ``w``, send its chunks again (the running one marked as the module docstring
    says); a fresh worker."""
    w.kill()
    pending.extendleft(reversed(list(w.sent)[1:]))
    chunk = w.sent[0] if w.sent else None
    if chunk is not None:
        if w.solving is None:  # outside any solve (building the case): try again
            if chunk.attempts + 1 >= MAX_ATTEMPTS:
                raise RuntimeError(f"{chunk.name}: workers died {MAX_ATTEMPTS} times "
                                   f"outside any solve ({reason})")
            pending.appendleft(chunk.retry())
        elif w.solving[1] < 0:
            pending.appendleft(chunk.retry(isolate=chunk.isolate | {w.solving[0]}))
        else:
            pending.appendleft(chunk.retry(failed=(*chunk.failed, (*w.solving, reason))))
    return _Worker(ctx, plugins, w.threads)
