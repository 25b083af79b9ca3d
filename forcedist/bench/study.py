"""``forcedist bench --study [SPEC]``: the study runner's throughput, overhead and memory.

Runs a study spec (default: the shipped ``scale`` spec, 100,000 rows) from an
empty folder in each mode, serial (one worker process), ``--workers 2`` and a
Dask ``LocalCluster`` of two workers, :data:`ROUNDS` times with the modes
interleaved (serial, workers 2, Dask, serial, ...), so that a machine shared with
other work slows every mode alike.  Each run is a child process; its process
tree's memory is sampled from ``/proc`` every :data:`SAMPLE_S` seconds.  Per run:

- rows/s: rows over the run's wall time (from the call to ``run_study`` to its
  return: planning, solving, writing the dataset, compaction; no report);
- solve and case time per row: what the workers spent in ``forcedist.solve_many``
  and building the stances of walks (``forcedist.robots.walk``);
- runner time per row: the rest of the workers' capacity, ``(W x wall - solve -
  case) / rows`` with W worker processes (1, 2, 2): what the runner itself costs
  (worker start-up, row building, messages, Parquet parts, compaction, waiting);
  and the same in CPU time, ``(CPU of every process - solve CPU - case CPU) /
  rows``, which other work on a shared machine does not inflate;
- peak memory: the largest sum over the process tree of the resident set (RSS)
  and of the proportional set (PSS, shared pages split between processes).  The
  target is judged on PSS: what the tree holds of the machine's memory (a sum of
  RSS counts each shared library once per process that maps it: numpy, cvxpy and
  Pinocchio three times with two workers).

Each mode also runs the study's first case alone: the runner's cost splits into
a fixed start-up (imports, worker processes, spec, compaction of nothing) and a
cost per row, from the two sizes.

``python -m forcedist.bench.study measure -- COMMAND...`` measures any command
the same way (wall time, peak RSS and PSS of its process tree), e.g. the whole
``forcedist study scale`` with its report.
"""

from __future__ import annotations

import dataclasses
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: How often each mode runs (interleaved).
ROUNDS = 2
#: Seconds between two memory samples.
SAMPLE_S = 0.2
#: The modes compared: name -> run_study keyword arguments.
MODES: dict[str, dict[str, Any]] = {
    "serial": {"workers": 1},
    "workers-2": {"workers": 2},
    "dask-local-2": {"scheduler": "local", "workers": 2},
}
#: Worker processes of each mode (for the runner's share of the workers' time).
WORKERS = {"serial": 1, "workers-2": 2, "dask-local-2": 2}
TARGET_OVERHEAD_US = 20.0
TARGET_SPEEDUP = 1.8
TARGET_MEMORY_MB = 500.0


@dataclass
class Measured:
    """What one command did: wall time (s), peak RSS and PSS of its process tree (MB),
    the CPU time (s) of the command and the descendants it waited for."""

    wall_s: float
    peak_rss_mb: float
    peak_pss_mb: float
    returncode: int
    stdout: str = ""
    cpu_s: float = 0.0


@dataclass
class ModeRun:
    """One run of the study in one mode (``tiny``: its first case only)."""

    mode: str
    round: int
    tiny: bool
    rows: int
    wall_s: float
    solve_s: float
    case_s: float
    rows_s: float
    peak_rss_mb: float
    peak_pss_mb: float
    phases: dict[str, float] = dataclasses.field(default_factory=dict)
    cpu_s: float = 0.0
    solve_cpu_s: float = 0.0
    case_cpu_s: float = 0.0

    @property
    def rows_per_s(self) -> float:
        return self.rows / self.wall_s if self.wall_s else 0.0

    def per_row_us(self, seconds: float) -> float:
        return 1e6 * seconds / self.rows if self.rows else float("nan")

    @property
    def runner_us(self) -> float:
        """The runner's share of the workers' time per row (see the module docstring)."""
        return self.per_row_us(WORKERS[self.mode] * self.wall_s - self.solve_s - self.case_s)

    @property
    def runner_cpu_us(self) -> float:
        """The runner's CPU time per row: all processes' CPU but solves and case building."""
        return self.per_row_us(self.runner_cpu_s)

    @property
    def runner_s(self) -> float:
        return WORKERS[self.mode] * self.wall_s - self.solve_s - self.case_s

    @property
    def runner_cpu_s(self) -> float:
        return self.cpu_s - self.solve_cpu_s - self.case_cpu_s


def split(full: ModeRun, tiny: ModeRun, cpu: bool = False) -> tuple[float, float]:
    """The runner's cost as (fixed start-up in s, us per row), from two sizes of one study."""
    a = full.runner_cpu_s if cpu else full.runner_s
    b = tiny.runner_cpu_s if cpu else tiny.runner_s
    per_row = (a - b) / max(1, full.rows - tiny.rows)
    return b - per_row * tiny.rows, 1e6 * per_row


def tree(pid: int) -> list[int]:
    """``pid`` and its descendants (from ``/proc``)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry))
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo.extend(children.get(p, ()))
    return out


def _kb(path: str, key: str) -> int:
    try:
        with open(path, encoding="ascii") as f:
            for line in f:
                if line.startswith(key):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


def measure(argv: Sequence[str], env: dict[str, str] | None = None,
            capture: bool = False) -> Measured:
    """Run a command; its wall time and the peak memory of its process tree."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.Popen(list(argv), env=env, text=True,
                            stdout=subprocess.PIPE if capture else None)
    peak_rss = peak_pss = 0
    while proc.poll() is None:
        pids = tree(proc.pid)
        peak_rss = max(peak_rss, sum(_kb(f"/proc/{p}/status", "VmRSS:") for p in pids))
        peak_pss = max(peak_pss, sum(_kb(f"/proc/{p}/smaps_rollup", "Pss:") for p in pids))
        time.sleep(SAMPLE_S)
    wall = time.perf_counter() - start
    out = proc.stdout.read() if proc.stdout is not None else ""
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return Measured(wall, peak_rss / 1024, peak_pss / 1024, proc.returncode, out, cpu)


def run_mode(spec: str, mode: str, round_: int, tiny: bool = False) -> ModeRun:
    """Run the study once in ``mode`` from an empty folder (in a child process)."""
    folder = Path(tempfile.mkdtemp(prefix=f"forcedist-bench-{mode}-"))
    try:
        m = measure([sys.executable, "-m", "forcedist.bench.study", "child", spec,
                     str(folder / "out"), json.dumps({**MODES[mode], "tiny": tiny})],
                    capture=True)
        if m.returncode != 0:
            raise RuntimeError(f"bench --study: the {mode} run failed (exit {m.returncode})")
        stats = json.loads(m.stdout.strip().splitlines()[-1])
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return ModeRun(mode, round_, tiny, stats["rows"], stats["wall_s"], stats["solve_s"],
                   stats["case_s"], stats["rows_s"], m.peak_rss_mb, m.peak_pss_mb,
                   stats["phases"], m.cpu_s, stats["solve_cpu_s"], stats["case_cpu_s"])


def run(spec: str = "scale", rounds: int = ROUNDS,
        progress: Callable[[ModeRun], None] | None = None) -> list[ModeRun]:
    """Every mode on the study's first case (start-up costs), then on the whole study
    ``rounds`` times, the modes interleaved."""
    out = []
    plan = [(0, mode, True) for mode in MODES] + [
        (r, mode, False) for r in range(rounds) for mode in MODES]
    for r, mode, tiny in plan:
        result = run_mode(spec, mode, r, tiny)
        out.append(result)
        if progress:
            progress(result)
    return out


HEADER = (f"{'mode':<22} {'round':>5} {'rows':>9} {'wall s':>8} {'rows/s':>8} "
          f"{'solve us':>9} {'case us':>8} {'runner us':>9} {'cpu us':>7} {'RSS MB':>7} "
          f"{'PSS MB':>7}  runner's time: prepare, rows (workers), main's share, compact")


def format_row(r: ModeRun) -> str:
    p = r.phases
    name = f"{r.mode}{' (1 case)' if r.tiny else ''}"
    return (f"{name:<22} {r.round:>5} {r.rows:>9,} {r.wall_s:>8.1f} {r.rows_per_s:>8,.0f} "
            f"{r.per_row_us(r.solve_s):>9.1f} {r.per_row_us(r.case_s):>8.1f} "
            f"{r.runner_us:>9.1f} {r.runner_cpu_us:>7.1f} {r.peak_rss_mb:>7.0f} "
            f"{r.peak_pss_mb:>7.0f}  "
            f"{r.per_row_us(p.get('prepare', 0)):.1f}, {r.per_row_us(r.rows_s):.1f}, "
            f"{r.per_row_us(p.get('sink', 0)):.1f}, {r.per_row_us(p.get('compact', 0)):.1f}")


def targets(runs: Sequence[ModeRun]) -> list[str]:
    """The issue's targets, each met or not (best full round of each mode)."""
    full = [r for r in runs if not r.tiny]
    best = {m: min((r for r in full if r.mode == m), key=lambda r: r.wall_s) for m in MODES
            if any(r.mode == m for r in full)}
    tiny = {r.mode: r for r in runs if r.tiny}
    lines = []
    for mode, r in best.items():
        if mode in tiny:
            fixed, per_row = split(r, tiny[mode])
            fixed_cpu, per_row_cpu = split(r, tiny[mode], cpu=True)
            ok = per_row <= TARGET_OVERHEAD_US
            lines.append(f"runner overhead {mode}: {per_row:.1f} us a row of worker time "
                         f"({per_row_cpu:.1f} us of CPU) after a start-up of {fixed:.1f} s "
                         f"({fixed_cpu:.1f} s CPU); all in, {r.runner_us:.1f} us a row "
                         f"(target <= {TARGET_OVERHEAD_US:g} a row): "
                         f"{'met' if ok else 'NOT met'}")
    pairs = [s.wall_s / w.wall_s for s, w in zip(
        [r for r in full if r.mode == "serial"], [r for r in full if r.mode == "workers-2"],
        strict=False)]
    speedup = statistics.median(pairs) if pairs else float("nan")
    lines.append(f"--workers 2 vs serial: {speedup:.2f}x (median of the rounds' "
                 f"{', '.join(f'{p:.2f}x' for p in pairs)}; target >= {TARGET_SPEEDUP:g}x): "
                 f"{'met' if speedup >= TARGET_SPEEDUP else 'NOT met'}")
    for mode in best:
        rss = max(r.peak_rss_mb for r in full if r.mode == mode)
        pss = max(r.peak_pss_mb for r in full if r.mode == mode)
        lines.append(f"peak memory {mode}: PSS {pss:.0f} MB (RSS {rss:.0f} MB), summed over "
                     f"the process tree (target < {TARGET_MEMORY_MB:g} MB of PSS; no report): "
                     f"{'met' if pss < TARGET_MEMORY_MB else 'NOT met'}")
    return lines


def to_json(runs: Sequence[ModeRun]) -> str:
    return json.dumps({"runs": [dataclasses.asdict(r) | {"rows_per_s": r.rows_per_s,
                                                         "runner_us": r.runner_us}
                                for r in runs], "targets": targets(runs)}, indent=2)


def _child(spec: str, out: str, mode: str) -> None:
    """In the child process: run the study, print its counts and times as one JSON line."""
    from forcedist.studies import load_spec, run_study
    from forcedist.studies.entries import WalkCase

    start = time.perf_counter()
    options = json.loads(mode)
    study = load_spec(spec)
    if options.pop("tiny", False):  # the first case only
        first = study.cases[0]
        if isinstance(first, WalkCase):
            first = dataclasses.replace(first, seeds=first.seeds[:1], gaits=first.gaits[:1])
        study = dataclasses.replace(study, cases=(first,))
    run = run_study(study, out, progress=False, **options)
    wall = time.perf_counter() - start
    s = run.stats
    sys.stdout.write(json.dumps({"rows": run.solved, "wall_s": wall, "solve_s": s.solve_s,
                                 "case_s": s.case_s, "rows_s": s.rows_s,
                                 "solve_cpu_s": s.solve_cpu_s, "case_cpu_s": s.case_cpu_s,
                                 "phases": run.phases}) + "\n")


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m forcedist.bench.study child SPEC OUT MODE`` | ``measure -- COMMAND...``."""
    args = list(sys.argv[1:] if argv is None else argv)
    if args[:1] == ["child"] and len(args) == 4:
        _child(*args[1:])
        return 0
    if args[:1] == ["measure"]:
        command = args[2:] if args[1:2] == ["--"] else args[1:]
        m = measure(command)
        sys.stderr.write(f"wall {m.wall_s:.1f} s, peak RSS {m.peak_rss_mb:.0f} MB, peak PSS "
                         f"{m.peak_pss_mb:.0f} MB (process tree), exit {m.returncode}\n")
        return m.returncode
    sys.stderr.write("usage: python -m forcedist.bench.study measure -- COMMAND...\n")
    return 2


if __name__ == "__main__":
    sys.exit(main())
