"""The study's progress line: rows done/total, rows/s, elapsed time and a stable ETA.

The rate is measured over a sliding window of the last half of the elapsed
time (at least :data:`WINDOW_S` seconds), up to the last chunk's arrival, so
that chunks arriving in bursts do not swing the ETA, while a change of pace
(slow cells after fast ones) still shows within a minute or two.  On a terminal: a rich bar on
stderr; otherwise a log line (INFO) every :data:`LOG_EVERY_S` seconds.
"""

from __future__ import annotations

import logging
import sys
import time
from collections import deque

log = logging.getLogger(__name__)

#: Shortest window of the rate (s).
WINDOW_S = 30.0
#: Seconds between two progress log lines when stderr is not a terminal.
LOG_EVERY_S = 30.0


def clock(seconds: float) -> str:
    """``H:MM:SS`` (or ``M:SS``)."""
    s = round(max(0.0, seconds))
    h, rest = divmod(s, 3600)
    return f"{h}:{rest // 60:02d}:{rest % 60:02d}" if h else f"{rest // 60}:{rest % 60:02d}"


class Rate:
    """Rows per second over a sliding window (see the module docstring)."""

    def __init__(self, done: int = 0, now: float | None = None) -> None:
        self.start = time.monotonic() if now is None else now
        self.samples: deque[tuple[float, int]] = deque([(self.start, done)])

    def add(self, done: int, now: float | None = None) -> None:
        self.samples.append((time.monotonic() if now is None else now, done))

    def rate(self, now: float | None = None) -> float:
        now = time.monotonic() if now is None else now
        window = max(WINDOW_S, 0.5 * (now - self.start))
        while len(self.samples) > 2 and self.samples[1][0] < now - window:
            self.samples.popleft()
        t0, n0 = self.samples[0]
        t1, n1 = self.samples[-1]  # up to the last arrival: rows come in bursts
        return (n1 - n0) / (t1 - t0) if t1 > t0 else 0.0


class Progress:
    """Rows done of a total; :meth:`phase` says what the run is doing."""

    def __init__(self, total: int, name: str, show: bool | None, done: int = 0) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, ProgressColumn, TextColumn
        from rich.progress import Progress as Bar
        from rich.text import Text

        progress = self

        class Line(ProgressColumn):  # redrawn at every refresh: the elapsed time ticks
            def render(self, task: object) -> Text:
                return Text(progress.line())

        console = Console(file=sys.stderr)
        self.enabled = console.is_terminal if show is None else show
        self.total, self.done, self.name = total, done, name
        self.rate = Rate(done)
        self._logged = time.monotonic()
        self._bar = Bar(TextColumn("{task.description}"), BarColumn(), Line(), console=console,
                        disable=not self.enabled, refresh_per_second=4)
        self._task = self._bar.add_task(f"{name}: solving", total=max(total, 1),
                                        completed=done)

    def __enter__(self) -> Progress:
        self._bar.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._bar.stop()

    def line(self) -> str:
        """``12,000/100,000 rows  410 rows/s  elapsed 0:29  ETA 3:10``."""
        now = time.monotonic()
        rate = self.rate.rate(now)
        left = self.total - self.done
        eta = clock(left / rate) if rate > 0 else "-"
        return (f"{self.done:,}/{self.total:,} rows  {rate:,.0f} rows/s  "
                f"elapsed {clock(now - self.rate.start)}  ETA {eta}")

    def advance(self, rows: int) -> None:
        self.done += rows
        self.rate.add(self.done)
        self._bar.update(self._task, completed=self.done)
        if not self.enabled and time.monotonic() - self._logged >= LOG_EVERY_S:
            self._logged = time.monotonic()
            log.info("%s: %s", self.name, self.line())

    def phase(self, what: str) -> None:
        """Say what the run is doing now (``compacting``...)."""
        self._bar.update(self._task, description=f"{self.name}: {what}")
        if not self.enabled:
            log.info("%s: %s", self.name, what)
