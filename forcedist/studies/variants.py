"""Variants: the (method, friction, norm, solver, settings) combinations a spec sweeps.

A formulation entry of a spec expands into one variant per friction model,
norm, capable solver route and settings profile.  A closed-form method has
one variant per friction model and norm with solver ``""`` (it is checked
against the friction model but no solver runs).  :func:`check_spec` is the
up-front validation of every name in a spec, and of every option value that no
stance can make good (:func:`check_option_values`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from forcedist.errors import InputError
from forcedist.formulations.base import Formulation, get_formulation
from forcedist.model.friction import FrictionModel, get_friction
from forcedist.solvers import capable_solvers, get_route
from forcedist.studies.entries import FolderCase, FormulationSpec, SpecError, StudySpec

#: The option a formulation takes its settings profile by, when it has one.
PROFILE_OPTION = "profile"
#: The solver name of a spec that means "forcedist's default route for the problem"
#: (chosen by problem class and size, e.g. native DAQP for small LPs; docs/solvers.md).
DEFAULT_SOLVER = "default"


@dataclass(frozen=True)
class Variant:
    """One solve configuration: the key columns that do not depend on the stance."""

    method: str
    friction: str
    norm: str
    solver: str
    settings: str
    options: tuple[tuple[str, Any], ...] = ()

    @property
    def route(self) -> str | None:
        """The ``solver`` argument of :func:`forcedist.solve_many`: ``None`` for closed
        forms and for :data:`DEFAULT_SOLVER` (forcedist chooses)."""
        return None if self.solver in ("", DEFAULT_SOLVER) else self.solver

    def solve_options(self) -> dict[str, Any]:
        """Keyword options for :func:`forcedist.solve` (norm and profile included)."""
        options = dict(self.options)
        if self.norm:
            options["norm"] = self.norm
        if self.settings != "default":
            options[PROFILE_OPTION] = self.settings
        return options


def expand(spec: StudySpec) -> list[Variant]:
    """Every variant of the spec, in spec order."""
    out: list[Variant] = []
    for entry in spec.formulations:
        out.extend(expand_formulation(entry, spec.solvers, spec.settings))
    return list(dict.fromkeys(out))


def expand_formulation(
    entry: FormulationSpec, solvers: tuple[str, ...], settings: tuple[str, ...]
) -> list[Variant]:
    """The variants of one formulation entry (solvers limited to capable, installed routes)."""
    formulation = get_formulation(entry.method)
    wanted = entry.solvers if entry.solvers is not None else solvers
    out = []
    for friction in entry.frictions:
        model = get_friction(friction)
        for norm in entry.norms or ("",):
            routes = [""]
            if formulation.optimiser:
                options = dict(entry.options, **({"norm": norm} if norm else {}))
                capable = capable_solvers(problem_class(formulation, model, options))
                routes = capable if wanted == ("all",) else [
                    s for s in wanted if s in capable or s == DEFAULT_SOLVER]
            for solver in routes:
                for profile in settings if solver else ("default",):
                    out.append(Variant(entry.method, model.name, norm, solver, profile,
                                       entry.options))
    return out


def problem_class(formulation: Formulation, friction: FrictionModel,
                  options: dict[str, Any]) -> str:
    """The problem class of a formulation under a friction model and options.

    The optimisation formulations take the options (``norm="2"`` makes an
    LP an SOCP); a formulation whose ``problem_class_for`` takes only the
    friction model is asked without them.
    """
    try:
        return formulation.problem_class_for(friction, **options)  # type: ignore[call-arg]
    except TypeError:
        return formulation.problem_class_for(friction)


def check_spec(spec: StudySpec, where: str) -> None:
    """Check every name of the spec; raise :class:`SpecError` naming the first bad one."""
    for route in spec.solvers:
        if route not in ("all", DEFAULT_SOLVER):
            _check(lambda r=route: get_route(r), where)
    for i, entry in enumerate(spec.formulations):
        here = f"{where}: formulations[{i}] ({entry.method})"
        formulation = _check(lambda e=entry: get_formulation(e.method), here)
        for route in entry.solvers or ():
            if route not in ("all", DEFAULT_SOLVER):
                _check(lambda r=route: get_route(r), here)
        for friction in entry.frictions:
            _check(lambda f=friction: get_friction(f), here)
        options = dict(entry.options)
        if entry.norms:
            options["norm"] = entry.norms[0]
        if any(s != "default" for s in spec.settings) and formulation.optimiser:
            options[PROFILE_OPTION] = "default"
        _check(lambda f=formulation, o=options: f.check_options(o), here)
        _check(lambda f=formulation, e=entry: check_option_values(f, e, spec.settings), here)
        if not expand_formulation(entry, spec.solvers, spec.settings):
            raise SpecError(f"{here}: no installed solver of the spec can solve it")
    for i, case in enumerate(spec.cases):
        if not isinstance(case, FolderCase):
            _check_robot(case.robot, case.terrain, case.seeds[0], dict(case.terrain_params),
                         f"{where}: cases[{i}]")


def check_option_values(formulation: Formulation, entry: FormulationSpec,
                        settings: tuple[str, ...]) -> None:
    """Check the option values of a formulation entry's variants by the formulation's own
    rules (:meth:`~forcedist.formulations.base.Formulation.check_values`): the options each
    variant would solve with (:meth:`Variant.solve_options`: the entry's, its norm and
    settings profile), under each friction model.  A value whose check needs the stance (a
    reference force set's shape) is left to each row.

    Raises
    ------
    OptionError
        The formulation's own, for the first bad value.
    """
    profiles = settings if formulation.optimiser else ("default",)
    for friction in entry.frictions:
        model = get_friction(friction)
        for norm in entry.norms or ("",):
            for profile in dict.fromkeys(profiles):
                options = Variant(entry.method, model.name, norm, "", profile,
                                  entry.options).solve_options()
                formulation.check_values(model, options)


def _check(call: Any, where: str) -> Any:
    try:
        return call()
    except InputError as exn:
        raise SpecError(f"{where}: {exn}") from exn


def _check_robot(robot: str, terrain: str, seed: int, params: dict[str, Any], where: str) -> None:
    """Load the robot and build the terrain once, so that a bad name fails up front."""
    try:
        from forcedist.robots import load, make_terrain
    except ImportError as exn:  # the robots package is optional at this layer
        raise SpecError(f"{where}: robot {robot!r}: forcedist.robots is unavailable: {exn}"
                        ) from exn
    try:
        load(robot)
    except Exception as exn:
        raise SpecError(f"{where}: robot {robot!r} cannot be loaded: {exn}") from exn
    try:
        make_terrain(terrain, seed=seed, **params)
    except Exception as exn:
        raise SpecError(f"{where}: terrain {terrain!r} {params or ''}: {exn}") from exn
