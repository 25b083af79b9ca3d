"""The ``forcedist`` command.

Each sub-command is a pair of functions, ``_add_NAME(subparsers)`` and
``_run_NAME(args) -> int``, listed in :data:`COMMANDS`.  Errors of the
:mod:`forcedist.errors` hierarchy end the command with a one-line message
and exit status 2; never a traceback.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from collections.abc import Callable, Sequence
from typing import Any

from forcedist.errors import ForcedistError
from forcedist.formulations.base import get_formulation, method_names
from forcedist.model.solution import Solution
from forcedist.model.stance import Stance
from forcedist.solve import solve

Adder = Callable[[Any], argparse.ArgumentParser]
Runner = Callable[[argparse.Namespace], int]


def _out(text: str = "") -> None:
    sys.stdout.write(text + "\n")


# ----- solve ---------------------------------------------------------------
def _add_solve(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        "solve", help="distribute a stance file's load over its contacts"
    )
    p.add_argument("stance", help="stance file (JSON, see shared/stance-format.md)")
    p.add_argument("--method", "-m", required=True, help="formulation name (forcedist methods)")
    p.add_argument("--friction", "-f", default=None,
                   help="pyramid (default), cone, polyhedral-K or polyhedral-K-outer")
    p.add_argument("--solver", "-s", default=None, help="solver route, or 'all'")
    p.add_argument("--option", "-o", action="append", default=[], metavar="KEY=VALUE",
                   help="method option (VALUE parsed as JSON when it can be)")
    p.add_argument("--json", action="store_true", help="print the solve output as JSON")
    return p


def _parse_options(pairs: Sequence[str]) -> dict[str, Any]:
    from forcedist.errors import OptionError

    options: dict[str, Any] = {}
    for pair in pairs:
        if "=" not in pair:
            raise OptionError(f"option {pair!r} must be KEY=VALUE")
        key, value = pair.split("=", 1)
        try:
            options[key.strip()] = json.loads(value)
        except json.JSONDecodeError:
            options[key.strip()] = value
    return options


def _solver_routes(method: str, friction: str | None, solver: str | None) -> list[str | None]:
    if solver != "all":
        return [solver]
    formulation = get_formulation(method)
    if not formulation.optimiser:
        return [None]
    from forcedist.model.friction import get_friction
    from forcedist.solvers import capable_solvers

    return list(capable_solvers(formulation.problem_class_for(get_friction(friction))))


def _table(solutions: Sequence[Solution], stance: Stance) -> str:
    lines = []
    for s in solutions:
        head = f"{s.method} / {s.friction} / {s.solver or '-'}: {s.status}"
        if s.objective is not None:
            head += f", objective {s.objective:.6g}"
        head += f", verified {s.verified}, {1e3 * (s.build_time_s + s.solve_time_s):.2f} ms"
        lines.append(head)
        if s.message:
            lines.append(f"  message: {s.message}")
        if len(solutions) == 1 and s.forces is not None:
            lines.append(f"  {'contact':<10}{'Fx':>12}{'Fy':>12}{'Fz':>12}  (N, world)")
            for name, f in zip(stance.names, s.forces, strict=True):
                lines.append(f"  {name:<10}{f[0]:>12.2f}{f[1]:>12.2f}{f[2]:>12.2f}")
        if s.metrics:
            m = s.metrics
            eps = m["max_friction_ratio"]
            lines.append(
                f"  max force {m['max_force']:.2f} N, sum {m['sum_force']:.2f} N, "
                f"max friction ratio {'-' if eps is None else f'{eps:.4f}'}, "
                f"residuals {m['force_residual']:.1e} / {m['moment_residual']:.1e}"
            )
            bad = {k: v for k, v in s.violations.items() if v > 0}
            if bad:
                lines.append("  violations (N): "
                             + ", ".join(f"{k} {v:.3g}" for k, v in bad.items()))
    return "\n".join(lines)


def _run_solve(args: argparse.Namespace) -> int:
    stance = Stance.from_json(args.stance)
    options = _parse_options(args.option)
    solutions = [
        solve(stance, args.method, friction=args.friction, solver=route, **options)
        for route in _solver_routes(args.method, args.friction, args.solver)
    ]
    if args.json:
        payload: Any = [s.to_dict() for s in solutions]
        _out(json.dumps(payload[0] if args.solver != "all" else payload, indent=2))
    else:
        _out(_table(solutions, stance))
    return 0


# ----- methods ---------------------------------------------------------------
def _add_methods(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser("methods", help="list the registered methods")
    return p


def _run_methods(args: argparse.Namespace) -> int:
    rows = [(n, get_formulation(n)) for n in method_names()]
    width = max(len(n) for n, _ in rows)
    _out(f"{'method':<{width}}  {'class':<14}  paper / description")
    from forcedist.model.friction import CONE, PYRAMID

    for name, f in rows:
        classes = "/".join(dict.fromkeys([f.problem_class_for(PYRAMID), f.problem_class_for(CONE)]))
        _out(f"{name:<{width}}  {classes:<14}  {f.paper}: {f.description}")
    return 0


# ----- solvers ---------------------------------------------------------------
def _add_solvers(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        "solvers", help="list the solver routes: problem classes, installed, version")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    return p


def _run_solvers(args: argparse.Namespace) -> int:
    from forcedist.solvers.listing import format_routes, route_rows

    _out(json.dumps(route_rows(), indent=2) if args.json else format_routes())
    return 0


# ----- study -----------------------------------------------------------------
def _add_study(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        "study", help="run (or resume) a study spec into a results table"
    )
    p.add_argument("spec", help="a shipped spec name (e.g. kumar-waldron-1990) or a TOML file")
    p.add_argument("--out", default=None, help="output folder (default reports/<spec name>)")
    p.add_argument("--only-method", action="append", default=[], metavar="M",
                   help="run only this method (repeatable)")
    p.add_argument("--only-solver", action="append", default=[], metavar="S",
                   help="run only this solver route (repeatable)")
    p.add_argument("--workers", default="1", metavar="N",
                   help="local worker processes (default 1; 0 = in-process, no time limit); "
                        "with --scheduler local, the cluster's size")
    p.add_argument("--scheduler", default=None,
                   help="'local' for a Dask LocalCluster, or a scheduler address tcp://HOST:PORT")
    p.add_argument("--time-limit", default=None, metavar="SECONDS",
                   help="per-solve time limit, > 0 (default: the spec's time_limit_s)")
    p.add_argument("--csv", action=argparse.BooleanOptionalAction, default=None,
                   help="also write results.csv (default: for tables of up to 60,000 rows)")
    p.add_argument("--dashboard", action="store_true",
                   help="start the Dask dashboard (--scheduler local, on :8787)")
    p.add_argument("--no-report", action="store_true", help="do not render the report")
    return p


def _number_flag(value: str | None, flag: str, kind: type) -> Any:
    """A numeric flag's value, or a one-line error naming the flag."""
    from forcedist.errors import InputError

    if value is None:
        return None
    try:
        return kind(value)
    except ValueError:
        what = "an integer" if kind is int else "a number"
        raise InputError(f"{flag} must be {what}, got {value!r}") from None


def _run_study(args: argparse.Namespace) -> int:
    from forcedist.studies import SUMMARY_COLUMNS, load, run_study, summary_table
    from forcedist.studies.runner import check_options

    # off a terminal (a log file, CI) the progress bar is a log line every 30 s: shown
    logging.getLogger("forcedist.studies.progress").setLevel(logging.INFO)
    workers = _number_flag(args.workers, "--workers", int)
    limit = _number_flag(args.time_limit, "--time-limit", float)
    check_options(workers=workers, scheduler=args.scheduler, time_limit_s=limit, out=args.out)
    try:
        run = run_study(args.spec, args.out, only_methods=args.only_method,
                        only_solvers=args.only_solver, workers=workers,
                        scheduler=args.scheduler, time_limit_s=limit, csv=args.csv,
                        dashboard=args.dashboard)
    except KeyboardInterrupt:
        sys.stderr.write("forcedist: interrupted; run the same command again to resume\n")
        return 130
    except OSError as exn:  # the output folder cannot be written (permissions, disk full)
        from forcedist.errors import InputError

        raise InputError(f"cannot write the study's output: {exn}") from None
    _out(summary_table(load(run.out, columns=SUMMARY_COLUMNS)))
    _out(f"\n{run.rows:,} rows ({run.solved:,} solved now, {run.skipped:,} already done) "
         f"in {run.wall_time_s:.1f} s")
    csv = " and results.csv" if (run.out / "results.csv").is_file() else ""
    _out(f"results: {run.out / 'results.parquet'}{csv} (dataset: results/), "
         "metadata: meta.json")
    if not args.no_report:
        _render(run.out, None, run.rows)
    return 0


def _render(results: Any, out: Any, rows: int | None = None) -> Any:
    """Render the report, saying so first (it takes a while for big tables)."""
    from forcedist.studies.report import render

    what = f" of {rows:,} rows" if rows is not None else ""
    sys.stderr.write(f"forcedist: rendering the report{what} (index.html, summary.md)...\n")
    sys.stderr.flush()
    page = render(results, out)
    _out(f"report: {page} and summary.md (open it in a browser; works offline)")
    return page


# ----- report ----------------------------------------------------------------
def _add_report(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        "report", help="render a study's results table as index.html and summary.md"
    )
    p.add_argument("results", help="a study's output folder (results.parquet or results/, "
                                   "meta.json)")
    p.add_argument("--out", default=None, help="where to write (default: the results folder)")
    return p


def _run_report(args: argparse.Namespace) -> int:
    from pathlib import Path

    from forcedist.errors import InputError

    if not Path(args.results).is_dir():
        raise InputError(f"{args.results}: no such folder, so no results.parquet or results "
                         "dataset (forcedist study writes one)")
    if args.out is not None and Path(args.out).exists() and not Path(args.out).is_dir():
        raise InputError(f"--out {args.out!r} is a file; give a folder (created if missing)")
    try:
        Path(args.out or args.results).mkdir(parents=True, exist_ok=True)  # before the work
        page = _render(args.results, args.out)
    except OSError as exn:
        raise InputError(f"cannot write the report: {exn}") from None
    _out(f"tables: {page.with_name('summary.md')}")
    return 0


# ----- walk and robots (forcedist.robots) -----------------------------------
def _add_walk(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        "walk", help="write the stances of a robot's walk over terrain (stance files + index)"
    )
    p.add_argument("--robot", "-r", default="asv", help="robot name (forcedist robots) or URDF")
    p.add_argument("--terrain", "-t", default="rough", help="flat, slope, steps or rough")
    p.add_argument("--seed", type=int, default=0, help="rough terrain seed")
    p.add_argument("--terrain-param", action="append", default=[], metavar="KEY=VALUE",
                   help="terrain parameter, e.g. rms=0.1 (repeatable)")
    p.add_argument("--gait", "-g", default="wave", help="wave, crawl, trot or stand")
    p.add_argument("--trajectory", default="paper",
                   help="paper, paper-quintic, constant-velocity, turning or rest")
    p.add_argument("--duration", type=float, default=3.0, help="seconds (default 3)")
    p.add_argument("--mu", type=float, default=0.4, help="friction coefficient (default 0.4)")
    p.add_argument("--grid-dt", type=float, default=None, help="also sample every DT seconds")
    p.add_argument("--duty-factor", default=None, type=_duty_factor,
                   help="gait duty factor, or 'variable' (constant stroke as the body accelerates)")
    p.add_argument("--period", type=float, default=1.5, help="gait cycle time (s)")
    p.add_argument("--no-torque-limits", action="store_true",
                   help="omit the joint-torque rows (linear_constraints)")
    p.add_argument("--out", "-o", required=True, help="output folder")
    return p


def _duty_factor(value: str) -> float | str:
    """``--duty-factor``: a number or ``variable``."""
    return value if value == "variable" else float(value)


def _run_walk(args: argparse.Namespace) -> int:
    from forcedist.robots import load, make_terrain, walk, walk_scale, write_walk

    robot = load(args.robot)
    terrain = make_terrain(args.terrain, seed=args.seed, **_parse_options(args.terrain_param))
    samples = walk(robot, terrain, gait=args.gait, trajectory=args.trajectory,
                   duration=args.duration, mu=args.mu, grid_dt=args.grid_dt,
                   duty_factor=args.duty_factor, period=args.period,
                   torque_limits=not args.no_torque_limits)
    scale = walk_scale(robot)
    meta = {"robot": robot.name, "feet": robot.feet, "mass": robot.mass, "scale": scale,
            "terrain": terrain.params(), "terrain_scaled": terrain.scaled(scale).params(),
            "gait": args.gait, "trajectory": args.trajectory,
            "duration": args.duration, "mu": args.mu, "grid_dt": args.grid_dt,
            "duty_factor": args.duty_factor, "period": args.period,
            "torque_limits": not args.no_torque_limits}
    index = write_walk(samples, args.out, meta)
    counts = sorted({len(s.support) for s in samples})
    _out(f"{len(samples)} stances of {robot.name} on {terrain.name} terrain "
         f"({min(counts)}-{max(counts)} contacts, peak load "
         f"{max(s.load for s in samples):.1f} N) written to {index.parent}")
    _out(f"index: {index}")
    return 0


def _add_robots(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser("robots", help="list the robots forcedist loads")
    return p


def _run_robots(args: argparse.Namespace) -> int:
    from forcedist.robots import load, robot_names
    from forcedist.robots.catalog import ROBOTS

    _out(f"{'robot':<10} {'source':<19} {'mass kg':>9}  contacts")
    for name in robot_names():
        robot = load(name)
        _out(f"{name:<10} {ROBOTS[name].source:<19} {robot.mass:>9.2f}  {' '.join(robot.feet)}")
    _out("(or the path of a URDF file: its feet are found automatically)")
    return 0


# ----- bench -----------------------------------------------------------------
def _add_bench(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        "bench", help="time cached parametrised re-solves against fresh cvxpy builds")
    p.add_argument("--json", metavar="FILE", help="also write the table as JSON")
    p.add_argument("--repeats", type=int, default=30, help="perturbed stances per row")
    p.add_argument("--fresh", type=int, default=10, help="fresh builds per row")
    p.add_argument("--method", action="append", help="only this formulation (repeatable)")
    p.add_argument("--solver", action="append", help="only this route (repeatable)")
    p.add_argument("--friction", action="append", help="friction models (default pyramid, cone)")
    p.add_argument("--study", nargs="?", const="scale", default=None, metavar="SPEC",
                   help="benchmark the study runner instead, on SPEC (default: the shipped "
                        "'scale' spec): rows/s, runner time per row, peak memory")
    return p


def _run_bench(args: argparse.Namespace) -> int:
    from pathlib import Path

    if args.study is not None:
        return _run_bench_study(args.study, args.json)
    from forcedist import bench

    _out(bench.HEADER + "   (ms)")
    rows = bench.run(args.repeats, args.fresh, args.method, args.friction or ("pyramid", "cone"),
                     args.solver, progress=lambda r: _out(bench.format_row(r)))
    t = bench.target(rows)
    _out(f"target: re-solve >= {t['ratio']:g}x faster than a fresh build with {t['solver']} "
         f"for every single-solve LP/SOCP formulation: {'met' if t['met'] else 'NOT met'} "
         f"({t['rows']} rows, smallest ratio {t['min_ratio'] or 0:.1f}x)")
    for line in t["failing"]:
        _out(f"  below target: {line}")
    if args.json:
        Path(args.json).write_text(bench.to_json(rows, bench.metadata(args.repeats, args.fresh)))
    return 0


def _run_bench_study(spec: str, json_path: str | None) -> int:
    from pathlib import Path

    from forcedist import bench_study
    from forcedist.studies import load_spec

    load_spec(spec)  # a bad spec fails here, before any run
    _out(f"study runner benchmark: {spec}, modes {', '.join(bench_study.MODES)}, "
         f"{bench_study.ROUNDS} rounds interleaved (times per row in microseconds)")
    _out(bench_study.HEADER)
    runs = bench_study.run(spec, progress=lambda r: _out(bench_study.format_row(r)))
    for line in bench_study.targets(runs):
        _out(line)
    if json_path:
        Path(json_path).write_text(bench_study.to_json(runs))
    return 0


COMMANDS: dict[str, tuple[Adder, Runner]] = {
    "solve": (_add_solve, _run_solve),
    "methods": (_add_methods, _run_methods),
    "solvers": (_add_solvers, _run_solvers),
    "study": (_add_study, _run_study),
    "report": (_add_report, _run_report),
    "walk": (_add_walk, _run_walk),
    "robots": (_add_robots, _run_robots),
    "bench": (_add_bench, _run_bench),
}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every sub-command."""
    parser = argparse.ArgumentParser(
        prog="forcedist", description="Force distribution for walking vehicles and grasps."
    )
    parser.add_argument("--verbose", "-v", action="store_true", help="log at INFO level")
    sub = parser.add_subparsers(dest="command", required=True)
    for add, _ in COMMANDS.values():
        add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``forcedist`` command; returns the exit status."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return COMMANDS[args.command][1](args)
    except ForcedistError as exn:
        sys.stderr.write(f"forcedist: error: {exn}\n")
        return 2


if __name__ == "__main__":
    sys.exit(main())
