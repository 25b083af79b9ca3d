"""The ``forcedist`` command.

Each sub-command is a pair of functions, ``_add_NAME(subparsers)`` and
``_run_NAME(args) -> int``, listed in :data:`COMMANDS`.  Flags are checked
before any work (:mod:`forcedist.arguments`).  Exit statuses (:data:`EXIT_CODES`):
0 for a definite answer, 3 when an answer is ``inaccurate`` or ``error``, 2 for
bad input (one line, ``forcedist: error: ...``), 1 for an internal error (one
line; ``-v`` adds the traceback).  Never a traceback otherwise, never a warning.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import traceback
import warnings
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from forcedist import __version__
from forcedist import arguments as arg
from forcedist.errors import ForcedistError, InputError
from forcedist.formulations.base import get_formulation, method_names
from forcedist.model.solution import Solution
from forcedist.model.stance import Stance
from forcedist.solve import solve

log = logging.getLogger(__name__)

Adder = Callable[[Any], argparse.ArgumentParser]
Runner = Callable[[argparse.Namespace], int]

#: The exit statuses, as ``forcedist --help`` and the README list them.
EXIT_CODES = {
    0: "a definite answer (every status optimal, infeasible or unbounded)",
    3: "an answer is inaccurate or error (a solver failed or fails forcedist's checks)",
    2: "bad input (a file, flag, option or name) or an output that cannot be written; "
       "one line on stderr: forcedist: error: ...",
    1: "an internal error, a bug in forcedist (one line; -v shows the traceback)",
}
#: Statuses that are not a definite answer: the command exits 3.
NOT_DEFINITE = ("inaccurate", "error")


def _out(text: str = "") -> None:
    if sys.stdout is None:  # started with its standard output closed
        raise InputError("cannot write the output: standard output is closed")
    try:
        sys.stdout.write(text + "\n")
    except BrokenPipeError:
        raise
    except OSError as exn:
        raise InputError(f"cannot write the output: {exn.strerror or exn}") from exn


def _flush() -> None:
    """Flush standard output, so that a full disk is reported (not lost at exit)."""
    try:
        if sys.stdout is not None:
            sys.stdout.flush()
    except BrokenPipeError:
        raise
    except OSError as exn:
        raise InputError(f"cannot write the output: {exn.strerror or exn}") from exn


def _one_line(text: str) -> str:
    """A message as one line of printable text (control characters escaped)."""
    line = " ".join(str(text).split())
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in line)


# ----- solve ---------------------------------------------------------------
def _add_solve(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        "solve", help="distribute a stance file's load over its contacts"
    )
    p.add_argument("stance", help="stance file (UTF-8 JSON, format and limits in "
                   "docs/stance-format.md), or the JSON text itself")
    p.add_argument("--method", "-m", required=True, help="formulation name (forcedist methods)")
    p.add_argument("--friction", "-f", default=None,
                   help="pyramid (default), cone, polyhedral-K or polyhedral-K-outer (K 3-64)")
    p.add_argument("--solver", "-s", default=None,
                   help="solver route (forcedist solvers), or 'all'; closed-form methods "
                        "take none")
    p.add_argument("--option", "-o", action="append", default=[], metavar="KEY=VALUE",
                   help="method option (forcedist methods --options; VALUE parsed as JSON "
                        "when it can be)")
    p.add_argument("--json", action="store_true", help="print the solve output as JSON")
    return p


def _solver_routes(method: str, friction: str | None, solver: str | None,
                   options: dict[str, Any]) -> list[str | None]:
    """The routes to run, each flag checked before the stance is read."""
    from forcedist.formulations.parametrised import ConvexFormulation
    from forcedist.model.friction import get_friction
    from forcedist.solvers import capable_solvers, get_route

    formulation = get_formulation(method)
    model = get_friction(friction)
    formulation.check_options(options)
    arg.check_option_values(options)
    if solver is not None and not formulation.optimiser and solver != "all":
        raise InputError(f"method {method!r} is closed-form: it takes no solver "
                         f"(drop --solver {solver})")
    if solver is not None and solver != "all":
        get_route(solver)  # an unknown name fails here, with the valid ones
        return [solver]
    if solver is None or not formulation.optimiser:
        return [None]
    if isinstance(formulation, ConvexFormulation):
        return list(capable_solvers(formulation.problem_class_for(model, **options)))
    return list(capable_solvers(formulation.problem_class_for(model)))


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
    options = arg.key_values(args.option, "option")
    routes = _solver_routes(args.method, args.friction, args.solver, options)
    stance = Stance.from_json(args.stance)
    solutions = [
        solve(stance, args.method, friction=args.friction, solver=route, **options)
        for route in routes
    ]
    if args.json:
        payload: Any = [s.to_dict() for s in solutions]
        _out(json.dumps(payload[0] if args.solver != "all" else payload, indent=2))
    else:
        _out(_table(solutions, stance))
    return 3 if any(s.status in NOT_DEFINITE for s in solutions) else 0


# ----- methods ---------------------------------------------------------------
def _add_methods(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser("methods", help="list the registered methods")
    p.add_argument("--options", action="store_true",
                   help="also list each method's options (solve -o KEY=VALUE)")
    return p


def _run_methods(args: argparse.Namespace) -> int:
    rows = [(n, get_formulation(n)) for n in method_names()]
    width = max(len(n) for n, _ in rows)
    _out(f"{'method':<{width}}  {'class':<14}  paper / description")
    from forcedist.model.friction import CONE, PYRAMID

    for name, f in rows:
        classes = "/".join(dict.fromkeys([f.problem_class_for(PYRAMID), f.problem_class_for(CONE)]))
        _out(f"{name:<{width}}  {classes:<14}  {f.paper}: {f.description}")
        if args.options:
            key_width = max((len(k) for k in f.options), default=0)
            for key, text in sorted(f.options.items()):
                _out(f"    -o {key:<{key_width}}  {text}")
            if not f.options:
                _out("    (no options)")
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
    from forcedist.studies import run_study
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
    # pandas and the report's modules only now: while the workers run, this process
    # holds what the runner needs (about 50 MB less, resident, beside the workers')
    from forcedist.reports.data import release_memory
    from forcedist.reports.summary import read_summary_columns, summary_table

    release_memory()  # what the run freed, back before the summary and the report
    _out(summary_table(read_summary_columns(run.out)))
    release_memory()  # the summary's pages back before the report (10^6 rows: 50 MB)
    _out(f"\n{run.rows:,} rows ({run.solved:,} solved now, {run.skipped:,} already done) "
         f"in {run.wall_time_s:.1f} s")
    csv = " and results.csv" if (run.out / "results.csv").is_file() else ""
    _out(f"results: {run.out / 'results.parquet'}{csv} (dataset: results/), "
         "metadata: meta.json")
    if not args.no_report:
        if getattr(args, "own_process", False) and os.name == "posix":
            _exec_report(run.out, run.rows, args.verbose)  # does not return
        _render(run.out, None, run.rows)
    return 0


def _exec_report(out: Any, rows: int, verbose: bool) -> NoReturn:
    """Render the report in this process's place (``exec``): ``forcedist report OUT``.

    The runner's process keeps what the run left (its modules, plans and allocator
    pages: about 100 MB beside the report's own at 10^6 rows, which put the whole
    command past 500 MB); a new program image starts from nothing, and its output
    and exit status are the study's.  Only for the ``forcedist`` command itself
    (``main()`` called by a program renders in its process).
    """
    _flush()
    sys.stderr.flush()
    logging.shutdown()
    argv = [sys.executable, "-m", "forcedist", *(["-v"] if verbose else []), "report",
            str(out), "--rows", str(rows)]
    os.execv(sys.executable, argv)


def _render(results: Any, out: Any, rows: int | None = None) -> Any:
    """Render the report, saying what it does on stderr (it takes a while for big tables)."""
    import time

    from forcedist.reports.report import render

    start = time.perf_counter()

    def progress(line: str) -> None:
        sys.stderr.write(f"report: {line}\n")
        sys.stderr.flush()

    what = f" of {rows:,} rows" if rows is not None else ""
    progress(f"rendering the report{what} (index.html, summary.md)")
    page = render(results, out, progress=progress)
    progress(f"done in {time.perf_counter() - start:.1f} s")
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
    p.add_argument("--rows", type=int, default=None, help=argparse.SUPPRESS)  # from a study
    return p


def _run_report(args: argparse.Namespace) -> int:
    from pathlib import Path

    from forcedist.errors import InputError

    if args.rows is not None and args.rows < 0:
        raise InputError(f"--rows must be >= 0, got {args.rows}")
    if not Path(args.results).is_dir():
        raise InputError(f"{args.results}: no such folder, so no results.parquet or results "
                         "dataset (forcedist study writes one)")
    if args.out is not None and Path(args.out).exists() and not Path(args.out).is_dir():
        raise InputError(f"--out {args.out!r} is a file; give a folder (created if missing)")
    try:
        Path(args.out or args.results).mkdir(parents=True, exist_ok=True)  # before the work
        page = _render(args.results, args.out, args.rows)
    except OSError as exn:
        raise InputError(f"cannot write the report: {exn}") from None
    if args.rows is None:  # not the end of a study's output
        _out(f"tables: {page.with_name('summary.md')}")
    return 0


# ----- walk and robots (forcedist.robots) -----------------------------------
def _add_walk(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        "walk", help="write the stances of a robot's walk over terrain (stance files + index)"
    )
    limits = arg.WALK_LIMITS
    p.add_argument("--robot", "-r", default="asv", help="robot name (forcedist robots) or URDF")
    p.add_argument("--terrain", "-t", default="rough", help="flat, slope, steps or rough")
    p.add_argument("--seed", type=arg.integer(0, arg.MAX_SEED), default=0,
                   help="rough terrain seed (default 0)")
    p.add_argument("--terrain-param", action="append", default=[], metavar="KEY=VALUE",
                   help="terrain parameter, e.g. rms=0.05 (repeatable; names and ranges in "
                        "forcedist/robots/README.md)")
    p.add_argument("--gait", "-g", default="wave", help="wave, crawl, trot or stand")
    p.add_argument("--trajectory", default="paper",
                   help="paper, paper-quintic, constant-velocity, turning or rest")
    p.add_argument("--duration", type=arg.number(*limits["duration"], lo_open=True, unit="s"),
                   default=3.0, help="seconds, up to 600 (default 3)")
    p.add_argument("--mu", type=arg.number(*limits["mu"], lo_open=True), default=0.4,
                   help="friction coefficient in (0, 100] (default 0.4)")
    p.add_argument("--grid-dt", type=arg.number(*limits["grid_dt"], unit="s"), default=None,
                   help="also sample every DT seconds (at least 0.001)")
    p.add_argument("--duty-factor", default=None, type=arg.duty_factor,
                   help="gait duty factor in (0, 1], or 'variable' (constant stroke as the "
                        "body accelerates)")
    p.add_argument("--period", type=arg.number(*limits["period"], unit="s"), default=1.5,
                   help="gait cycle time, 0.1-60 s (default 1.5)")
    p.add_argument("--no-torque-limits", action="store_true",
                   help="omit the joint-torque rows (linear_constraints)")
    p.add_argument("--out", "-o", required=True, type=arg.output_folder,
                   help="output folder (created if missing; its stance-*.json are replaced)")
    return p


def _run_walk(args: argparse.Namespace) -> int:
    from forcedist.robots import load, make_terrain, walk, walk_scale, write_walk
    from forcedist.robots.terrain import check_terrain_params

    arg.check_walk(args.duration, args.period, args.grid_dt)
    params = check_terrain_params(args.terrain,
                                  arg.key_values(args.terrain_param, "terrain parameter"))
    robot = load(args.robot)
    terrain = make_terrain(args.terrain, seed=args.seed, **params)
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
    try:
        index = write_walk(samples, args.out, meta)
    except OSError as exn:
        raise InputError(f"cannot write the walk to {args.out}: {exn.strerror or exn}") from exn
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
BENCH_LEGEND = (
    "native: forcedist.solve on the default route (verified, certified); cvxpy: the same "
    "back-end through cvxpy; floor: the fastest back-end called directly on prebuilt "
    "matrices (named); many: forcedist.solve_many, per stance; hpp: hpp-centroidal-dynamics' "
    "setNewContacts + computeEquilibriumRobustness; n/floor, many/fl: ratios to the floor")


def _add_bench(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        "bench", help="time forcedist against the back-ends called directly and the peers")
    p.add_argument("--json", metavar="FILE", type=arg.output_file,
                   help="also write every figure as JSON")
    p.add_argument("--stances", type=arg.integer(*arg.BENCH_LIMITS["repeats"]), default=60,
                   help="perturbed stances per case (2-10000, default 60)")
    p.add_argument("--rounds", type=arg.integer(1, 100), default=3,
                   help="interleaved rounds (1-100, default 3)")
    p.add_argument("--method", action="append", help="only cases of this formulation")
    p.add_argument("--friction", action="append", help="only cases of this friction model")
    p.add_argument("--full", action="store_true",
                   help="every formulation and friction model, and more stances (minutes)")
    p.add_argument("--no-growth", action="store_true", help="skip the 4-64 contact growth")
    p.add_argument("--regions", action="store_true", help="also time support regions")
    p.add_argument("--study", nargs="?", const="scale", default=None, metavar="SPEC",
                   help="benchmark the study runner instead, on SPEC (default: the shipped "
                        "'scale' spec): rows/s, runner time per row, peak memory")
    return p


def _check_bench(args: argparse.Namespace) -> None:
    """Method and friction names of ``forcedist bench``, before it starts."""
    from forcedist.formulations.parametrised import ConvexFormulation
    from forcedist.model.friction import get_friction

    for method in args.method or ():
        if not isinstance(get_formulation(method), ConvexFormulation):
            raise InputError(f"bench times optimisation formulations; {method!r} is "
                             "closed-form")
    for friction in args.friction or ():
        get_friction(friction)


def _bench_cases(args: argparse.Namespace) -> list[Any]:
    from forcedist.bench import solve as bsolve
    from forcedist.formulations.parametrised import ConvexFormulation

    cases = list(bsolve.CASES)
    if args.full:
        for stance in ("asv-six", "quadruped"):
            for method in method_names():
                if not isinstance(get_formulation(method), ConvexFormulation):
                    continue
                for friction in ("pyramid", "cone"):
                    cases.append(bsolve.Case(f"{method} {friction} {stance}", stance, method,
                                             friction))
    if args.method:
        cases = [c for c in cases if c.method in args.method]
    if args.friction:
        cases = [c for c in cases if c.friction in args.friction]
    return cases


def _run_bench(args: argparse.Namespace) -> int:
    from pathlib import Path

    if args.study is not None:
        return _run_bench_study(args.study, args.json)
    from forcedist.bench import growth
    from forcedist.bench import solve as bsolve

    _check_bench(args)
    count = args.stances * (3 if args.full else 1)
    _out(f"forcedist bench: medians of {count} perturbed stances x {args.rounds} interleaved "
         "rounds, wall clock, us")
    _out(f"({BENCH_LEGEND})")
    _out(bsolve.HEADER)
    rows = bsolve.run(count, args.rounds, _bench_cases(args),
                      progress=lambda r: _out(bsolve.format_row(r)))
    extra: dict[str, Any] = {"stances": count, "rounds": args.rounds}
    for r in rows:
        if r.hpp_us and r.native_hpp_us and r.many_hpp_us and r.hpp_pass_us:
            _out(f"{r.label}, in hpp's process: solve {r.native_hpp_us:.0f} us against hpp "
                 f"{r.hpp_us:.0f} us a stance (interleaved stance by stance); solve_many "
                 f"{r.many_hpp_us:.0f} us a stance against hpp's loop {r.hpp_pass_us:.0f} us "
                 "(pass by pass)")
    certificate = closed = None
    if not args.method and not args.friction:
        certificate = bsolve.certificate_share()
        _out(f"certificate check: {certificate['certificate_us']:.1f} us of a "
             f"{certificate['native_solve_us']:.0f} us native solve of LP (c) (on data "
             f"written in place; on cold arrays {certificate['certificate_cold_us']:.1f} us); "
             "verification "
             f"and metrics: {certificate['verification_us']:.1f} us")
        closed = bsolve.closed_forms(100_000 if args.full else 20_000)
        for method, c in closed.items():
            _out(f"solve_many {method}: {c['per_stance_us']:.2f} us per stance over a batch "
                 f"(numpy pinv of the same G: {c['pinv_us']:.1f} us)")
        extra.update(certificate=certificate, closed_forms=closed)
    if not args.no_growth and not args.method and not args.friction:
        grown = growth.run(count=30 if args.full else 10, rounds=args.rounds)
        _out("growth, LP (c), us per solve (d: the back-end called directly):")
        for line in growth.format_rows(grown):
            _out("  " + line)
        fastest = growth.fastest_by_size(grown)
        _out("fastest native route by contacts: "
             + ", ".join(f"{n} {route}" for n, route in fastest.items())
             + " (the LP default follows it: forcedist.solvers.routes.DEFAULTS)")
        extra["growth"] = [vars(g) for g in grown]
        extra["fastest"] = fastest
    results = bsolve.targets(rows, certificate, closed)
    if "growth" in extra:
        results += growth.targets(grown)
    _out("targets (ratios measured in this run):")
    for t in results:
        value = "-" if t["value"] is None else f"{t['value']:.3g}"
        _out(f"  {t['target']}: {value} (at most {t['bound']:g}) "
             f"{'met' if t['met'] else 'NOT met'}; {t['note']}")
    extra["targets"] = results
    if args.regions:
        from forcedist.bench import regions as bregions

        _out(bregions.HEADER)
        region_rows, peers = bregions.run(progress=lambda r: _out(bregions.format_row(r)))
        summary = bregions.target(region_rows)
        _out(f"regions: {json.dumps(summary)}")
        extra["regions"] = json.loads(bregions.to_json(region_rows, peers, {}))
    if args.json:
        Path(args.json).write_text(bsolve.to_json(rows, extra))
    return 0


def _run_bench_study(spec: str, json_path: str | None) -> int:
    from pathlib import Path

    from forcedist.bench import study as bench_study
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


# ----- region (forcedist.regions) -------------------------------------------
def _add_region(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        "region", help="the CoM support region of a stance file, per friction model")
    p.add_argument("stance", help="stance file with a body block (UTF-8 JSON, "
                   "docs/stance-format.md), or the JSON text itself")
    p.add_argument("--friction", "-f", action="append", default=[], metavar="MODEL",
                   help="pyramid (default), cone, polyhedral-K or polyhedral-K-outer "
                        "(K 3-64; repeatable)")
    p.add_argument("--height", type=arg.number(-1e6, 1e6, unit="m"), default=None,
                   help="height (m) of the horizontal plane (default: the CoM's)")
    p.add_argument("--solver", "-s", default=None,
                   help="solver route (forcedist solvers; default forcedist.regions.ROUTES)")
    p.add_argument("--tol", type=arg.number(0.0, 1.0, lo_open=True, hi_open=True),
                   default=1e-3,
                   help="relative area gap between inner and outer polygons (default 1e-3)")
    p.add_argument("--json", action="store_true", help="print the regions as JSON")
    p.add_argument("--plot", metavar="FILE", type=arg.output_file,
                   help="draw the regions (.svg, .png or .pdf)")
    return p


def _fixed(value: float, width: int, sign: str = "") -> str:
    """``value`` with four decimals, or in scientific notation where that is wider than
    ``width`` (so that a table's columns never run together)."""
    text = f"{value:{sign}.4f}"
    return text if len(text) <= width else f"{value:{sign}.3e}"


def _region_table(regions: Sequence[Any]) -> str:
    lines = [f"{'friction':<20}{'status':<11}{'area m2':>10}{'outer m2':>10}"
             f"{'CoM margin m':>14}{'vertices':>10}{'solves':>8}{'ms':>8}"]
    for r in regions:
        area = _fixed(r.area, 9) if r.bounded else "inf"
        outer = _fixed(r.outer_area, 9) if r.bounded else "inf"
        margin = "-" if r.empty else _fixed(r.com_margin, 13, "+")
        lines.append(f"{r.friction:<20}{r.status:<11}{area:>10}{outer:>10}{margin:>14}"
                     f"{len(r.vertices):>10}{r.solves:>8}{1e3 * r.time_s:>8.1f}")
    return "\n".join(lines)


def _check_region_flags(args: argparse.Namespace) -> list[str]:
    """The friction models, each with the route's class checked, before the stance is read."""
    from forcedist.model.friction import get_friction
    from forcedist.solvers import get_route
    from forcedist.solvers.registry import RouteCapabilityError

    models = [get_friction(f).name for f in (args.friction or ["pyramid"])]
    if args.plot and not args.plot.lower().endswith((".svg", ".png", ".pdf")):
        raise InputError(f"cannot draw to {args.plot!r}: give a .svg, .png or .pdf path")
    if args.solver is not None:
        route = get_route(args.solver)  # an unknown name fails here, with the valid ones
        for name in models:
            problem_class = "LP" if get_friction(name).linear else "SOCP"
            if problem_class not in route.classes:
                raise RouteCapabilityError(route, problem_class)
    return models


def _run_region(args: argparse.Namespace) -> int:
    from forcedist.regions import support_region

    models = _check_region_flags(args)
    stance = Stance.from_json(args.stance)
    regions = [support_region(stance, friction=f, height=args.height, solver=args.solver,
                              tol=args.tol) for f in models]
    if args.plot:
        from forcedist.regions.plot import save

        save(regions, args.plot, title=f"support region: {args.stance}")
    if args.json:
        _out(json.dumps({"stance": args.stance, "contacts": stance.n,
                         "plane": regions[0].plane.to_dict(), "com": regions[0].com.tolist(),
                         "regions": [r.to_dict() for r in regions]}, indent=2))
    else:
        plane = regions[0].plane
        _out(f"support region of {args.stance}: {stance.n} contacts, plane z = "
             f"{plane.origin[2]:.4f} m, CoM (x, y) = ({regions[0].com[0]:.4f}, "
             f"{regions[0].com[1]:.4f}) m")
        _out(_region_table(regions))
        if args.plot:
            _out(f"drawing: {args.plot}")
    # not converged, or a direction solved only inaccurately: not a definite answer
    return 3 if any(not r.converged or r.inaccurate for r in regions) else 0


COMMANDS: dict[str, tuple[Adder, Runner]] = {
    "solve": (_add_solve, _run_solve),
    "methods": (_add_methods, _run_methods),
    "solvers": (_add_solvers, _run_solvers),
    "study": (_add_study, _run_study),
    "report": (_add_report, _run_report),
    "walk": (_add_walk, _run_walk),
    "robots": (_add_robots, _run_robots),
    "bench": (_add_bench, _run_bench),
    "region": (_add_region, _run_region),
}


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line: ``forcedist: error: ...``."""

    def error(self, message: str) -> NoReturn:
        command = self.prog.removeprefix("forcedist").strip()
        where = f"{command}: " if command else ""
        self.exit(2, f"forcedist: error: {where}{_one_line(message)} "
                     f"(see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every sub-command."""
    epilog = "exit status:\n" + "\n".join(f"  {code}  {text}" for code, text in EXIT_CODES.items())
    parser = _Parser(
        prog="forcedist", description="Force distribution for walking vehicles and grasps.",
        epilog=epilog + "\n\nStance files: docs/stance-format.md (format, limits).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--verbose", "-v", action="store_true",
                        help="log at INFO level; show the traceback of an internal error")
    parser.add_argument("--version", action="version", version=f"forcedist {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add, _ in COMMANDS.values():
        add(sub)
    return parser


def _run(args: argparse.Namespace) -> int:
    """Run the command; warnings are logged (shown with -v), never printed."""
    with warnings.catch_warnings(record=True) as caught:
        try:
            code = COMMANDS[args.command][1](args)
            _flush()
            return code
        finally:
            for w in caught:
                log.log(logging.WARNING if args.verbose else logging.DEBUG,
                        "python warning %s: %s (%s:%s)", w.category.__name__, w.message,
                        w.filename, w.lineno)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``forcedist`` command; returns the exit status (:data:`EXIT_CODES`)."""
    for stream in (sys.stdout, sys.stderr):
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exn:  # --help, --version and usage errors
        return exn.code if isinstance(exn.code, int) else 2
    args.own_process = argv is None  # the forcedist command, not a program calling main()
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return _run(args)
    except InputError as exn:
        sys.stderr.write(f"forcedist: error: {_one_line(str(exn))}\n")
        return 2
    except ForcedistError as exn:  # a back-end failed: no definite answer
        sys.stderr.write(f"forcedist: error: {_one_line(str(exn))}\n")
        return 3
    except KeyboardInterrupt:
        sys.stderr.write("forcedist: interrupted\n")
        return 130
    except BrokenPipeError:  # the reader left (forcedist methods | head): stop quietly
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return 0
    except Exception as exn:
        if args.verbose:
            traceback.print_exc()
        sys.stderr.write(f"forcedist: internal error: {type(exn).__name__}: "
                         f"{_one_line(str(exn))[:500]} (a bug in forcedist: please report it; "
                         "-v shows the traceback)\n")
        return 1


if __name__ == "__main__":
    sys.exit(main())
