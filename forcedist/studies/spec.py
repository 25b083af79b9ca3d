"""Study specs: a TOML file describing one comparison, validated into frozen dataclasses.

A spec names the cases (a robot's walk over a seeded terrain, or a folder of
stance files), the formulations with their options, the solvers, the settings
profiles and the repetitions.  Everything is checked when the spec is loaded,
before anything runs: an unknown key, a misspelt method, friction model,
solver or robot raises :class:`SpecError` naming the problem and the valid
choices.  The format is documented in ``forcedist/studies/specs/README.md``.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from pathlib import Path
from typing import Any

from forcedist.solvers import PROFILES
from forcedist.studies.columns import column_set_names
from forcedist.studies.entries import (
    NORMS,
    PAPER_EVENTS,
    FolderCase,
    FormulationSpec,
    SpecError,
    StudySpec,
    WalkCase,
    check_name,
    import_plugin,
)
from forcedist.studies.variants import check_spec

__all__ = ["NORMS", "PAPER_EVENTS", "SPEC_DIR", "FolderCase", "FormulationSpec", "SpecError",
           "StudySpec", "WalkCase", "find_spec", "import_plugin", "load_spec", "parse_spec",
           "spec_cases", "spec_names"]

SPEC_DIR = Path(__file__).parent / "specs"

_TOP_KEYS = {"name", "description", "repeats", "time_limit_s", "settings", "solvers",
             "plugins", "columns", "cases", "formulations"}
_WALK_KEYS = {"robot", "terrain", "seeds", "terrain_params", "gaits", "trajectory",
              "duration", "mu", "events", "grid_dt", "columns"}
_FOLDER_KEYS = {"name", "stances", "robot", "columns"}
_FORMULATION_KEYS = {"method", "friction", "norms", "options", "solvers"}


def spec_names() -> list[str]:
    """Names of the specs shipped in ``forcedist/studies/specs/``."""
    return sorted(p.stem for p in SPEC_DIR.glob("*.toml"))


def find_spec(name_or_path: str | Path) -> Path:
    """The spec file for a path or the name of a shipped spec."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    shipped = SPEC_DIR / f"{name_or_path}.toml"
    if shipped.is_file():
        return shipped
    raise SpecError(
        f"no spec file {str(name_or_path)!r}; shipped specs: {', '.join(spec_names()) or '(none)'}"
    )


def load_spec(name_or_path: str | Path) -> StudySpec:
    """Read and validate a spec file (a path, or the name of a shipped spec)."""
    path = find_spec(name_or_path)
    return parse_spec(_read(path), source=path)


def _read(path: Path) -> dict[str, Any]:
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise SpecError(f"spec {path}: not UTF-8 text (a spec is a TOML file)") from None
    except OSError as exn:
        raise SpecError(f"spec {path}: cannot be read ({exn.strerror})") from None
    except tomllib.TOMLDecodeError as exn:
        raise SpecError(f"spec {path}: not valid TOML: {exn}") from exn


def _digest(data: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()


def spec_cases(name_or_path: str | Path) -> tuple[tuple[WalkCase | FolderCase, ...], str]:
    """A spec's cases (validated) and its digest, without checking the rest of it.

    For a reader of a study's table that needs its stances again (the report's
    support regions): the formulations, solvers and plugins are not checked, so no
    solver back-end is imported.  The digest is :attr:`StudySpec.digest`.
    """
    path = find_spec(name_or_path)
    data = _read(path)
    where = f"spec {path.stem}"
    cases = data.get("cases")
    if not isinstance(cases, list) or not cases:
        raise SpecError(f"{where}: give at least one [[cases]] table")
    return (tuple(_case(c, path.parent, f"{where}: cases[{i}]") for i, c in enumerate(cases)),
            _digest(data))


def parse_spec(data: dict[str, Any], source: Path | None = None) -> StudySpec:
    """Validate a spec's parsed TOML into a :class:`StudySpec`."""
    where = f"spec {source.stem if source else '<dict>'}"
    _known(data, _TOP_KEYS, where)
    plugins = tuple(_strings(data.get("plugins", []), f"{where}: plugins", empty=True))
    for module in plugins:
        import_plugin(module, where)
    base = source.parent if source else Path.cwd()
    cases = data.get("cases")
    formulations = data.get("formulations")
    if not isinstance(cases, list) or not cases:
        raise SpecError(f"{where}: give at least one [[cases]] table")
    if not isinstance(formulations, list) or not formulations:
        raise SpecError(f"{where}: give at least one [[formulations]] table")
    solvers = data.get("solvers", "all")
    spec = StudySpec(
        name=check_name(data.get("name", source.stem if source else "study"), where),
        description=str(data.get("description", "")),
        cases=tuple(_case(c, base, f"{where}: cases[{i}]") for i, c in enumerate(cases)),
        formulations=tuple(
            _formulation(f, f"{where}: formulations[{i}]") for i, f in enumerate(formulations)
        ),
        solvers=(solvers,) if solvers in ("all", "default") else tuple(
            _strings(solvers, f"{where}: solvers")),
        settings=_settings(data.get("settings", ["default"]), f"{where}: settings"),
        repeats=_number(data.get("repeats", 1), f"{where}: repeats", int, minimum=1),
        time_limit_s=_number(data.get("time_limit_s", 60.0), f"{where}: time_limit_s", float),
        plugins=plugins,
        columns=_column_sets(data.get("columns", []), f"{where}: columns"),
        source=source,
        digest=_digest(data),
    )
    check_spec(spec, where)
    return spec


def _settings(value: Any, where: str) -> tuple[str, ...]:
    """The settings profiles: a non-empty list of :data:`forcedist.solvers.PROFILES` names."""
    names = tuple(_strings(value, where))
    for name in names:
        if name not in PROFILES:
            raise SpecError(f"{where}: unknown settings profile {name!r}; valid profiles: "
                            f"{', '.join(PROFILES)}")
    return names


def _column_sets(value: Any, where: str) -> tuple[str, ...]:
    names = tuple(_strings(value, where, empty=True))
    for name in names:
        if name not in column_set_names():
            raise SpecError(f"{where}: unknown column set {name!r}; column sets: "
                            f"{', '.join(column_set_names()) or '(none registered)'}")
    return names


def _case(entry: Any, base: Path, where: str) -> WalkCase | FolderCase:
    if not isinstance(entry, dict):
        raise SpecError(f"{where}: must be a table")
    if "stances" in entry:
        _known(entry, _FOLDER_KEYS, where)
        path = Path(str(entry["stances"]))
        path = path if path.is_absolute() else base / path
        if not path.is_dir():
            raise SpecError(f"{where}: stance folder {str(path)!r} does not exist")
        return FolderCase(str(entry.get("name", path.name)), path, str(entry.get("robot", "")),
                          _column_sets(entry.get("columns", []), f"{where}: columns"))
    _known(entry, _WALK_KEYS, where)
    for key in ("robot", "terrain"):
        if not isinstance(entry.get(key), str):
            raise SpecError(f"{where}: give {key} (a name), or stances (a folder)")
    events = tuple(_strings(entry.get("events", list(PAPER_EVENTS)), f"{where}: events"))
    valid_events = (*PAPER_EVENTS, "grid")
    for e in events:
        if e not in valid_events:
            raise SpecError(
                f"{where}: unknown event {e!r}; valid events: {', '.join(valid_events)}"
            )
    params = entry.get("terrain_params", {})
    if not isinstance(params, dict):
        raise SpecError(f"{where}: terrain_params must be a table")
    grid_dt = entry.get("grid_dt")
    return WalkCase(
        robot=entry["robot"],
        terrain=entry["terrain"],
        seeds=_seeds(entry.get("seeds", [0]), f"{where}: seeds"),
        terrain_params=tuple(sorted(params.items())),
        gaits=tuple(_strings(entry.get("gaits", ["wave"]), f"{where}: gaits")),
        trajectory=str(entry.get("trajectory", "paper")),
        duration=_number(entry.get("duration", 3.0), f"{where}: duration", float),
        mu=_number(entry.get("mu", 0.4), f"{where}: mu", float),
        events=events,
        grid_dt=None if grid_dt is None else _number(grid_dt, f"{where}: grid_dt", float),
        columns=_column_sets(entry.get("columns", []), f"{where}: columns"),
    )


def _seeds(value: Any, where: str) -> tuple[int, ...]:
    """A list of seeds, or ``{ start = A, stop = B }``: seeds A, A+1, ..., B-1."""
    if isinstance(value, dict):
        _known(value, {"start", "stop"}, where)
        start = _number(value.get("start", 0), f"{where}: start", int, minimum=0)
        stop = _number(value.get("stop"), f"{where}: stop", int, minimum=start + 1)
        return tuple(range(start, stop))
    seeds = tuple(_number(s, where, int) for s in _list(value, where))
    if not seeds:
        raise SpecError(f"{where}: give at least one seed")
    return seeds


def _formulation(entry: Any, where: str) -> FormulationSpec:
    if not isinstance(entry, dict):
        raise SpecError(f"{where}: must be a table")
    _known(entry, _FORMULATION_KEYS, where)
    if not isinstance(entry.get("method"), str):
        raise SpecError(f"{where}: give method (a name; forcedist methods lists them)")
    friction = entry.get("friction", ["pyramid"])
    norms = tuple(str(n) for n in _list(entry.get("norms", []), f"{where}: norms"))
    for n in norms:
        if n not in NORMS:
            raise SpecError(f"{where}: unknown norm {n!r}; valid norms: {', '.join(NORMS)}")
    options = entry.get("options", {})
    if not isinstance(options, dict):
        raise SpecError(f"{where}: options must be a table")
    solvers = entry.get("solvers")
    return FormulationSpec(
        method=entry["method"],
        frictions=tuple(_strings(friction, f"{where}: friction")),
        norms=norms,
        options=tuple(sorted((key, _frozen(value)) for key, value in options.items())),
        solvers=None if solvers is None else tuple(_strings(solvers, f"{where}: solvers")),
    )


def _frozen(value: Any) -> Any:
    """An option's value with its lists as tuples (a variant is hashable: a reference force
    set or stiffnesses are arrays, which numpy reads from tuples as from lists)."""
    if isinstance(value, list):
        return tuple(_frozen(v) for v in value)
    return value


def _known(entry: dict[str, Any], valid: set[str], where: str) -> None:
    unknown = sorted(set(entry) - valid)
    if unknown:
        raise SpecError(
            f"{where}: unknown key(s) {', '.join(unknown)}; valid keys: {', '.join(sorted(valid))}"
        )


def _list(value: Any, where: str) -> list[Any]:
    if not isinstance(value, list):
        raise SpecError(f"{where}: must be a list, got {value!r}")
    return value


def _strings(value: Any, where: str, empty: bool = False) -> list[str]:
    if isinstance(value, str):  # one name is a list of one, as every list of names
        raise SpecError(f"{where}: must be a list of names, got {value!r} "
                        f"(for one, write [{json.dumps(value)}])")
    items = _list(value, where)
    if (not items and not empty) or not all(isinstance(v, str) for v in items):
        raise SpecError(f"{where}: must be a non-empty list of names, got {value!r}")
    return items


def _number(value: Any, where: str, kind: type, minimum: float | None = None) -> Any:
    if isinstance(value, bool) or not isinstance(value, int | float) or (
        kind is int and not isinstance(value, int)
    ):
        raise SpecError(f"{where}: must be {'an integer' if kind is int else 'a number'}, "
                        f"got {value!r}")
    if kind is float and not value > 0:
        raise SpecError(f"{where}: must be positive, got {value!r}")
    if minimum is not None and value < minimum:
        raise SpecError(f"{where}: must be at least {minimum}, got {value!r}")
    return kind(value)
