"""The contract every formulation implements, and the registry that finds them.

A formulation is one file in :mod:`forcedist.formulations` holding a subclass
of :class:`Formulation` decorated with :func:`register`.  The package imports
every module of this folder on first use, so a new objective needs no edit
anywhere else (see ``CONTRIBUTING.md``).
"""

from __future__ import annotations

import importlib
import pkgutil
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

import numpy as np
from numpy.typing import NDArray

from forcedist.errors import InputError, OptionError, UnknownMethodError
from forcedist.model.batch import LazyExtras
from forcedist.model.friction import FrictionModel
from forcedist.model.solution import Solution, Tolerances
from forcedist.model.stance import Stance
from forcedist.model.stance_batch import StanceBatch


def option_float(value: Any, name: str) -> float:
    """An option's value as a finite float, or an :class:`OptionError` naming it."""
    if isinstance(value, bool):
        raise OptionError(f"{name} must be a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError) as exn:
        raise OptionError(f"{name} must be a number, got {value!r}") from exn
    if not np.isfinite(number):
        raise OptionError(f"{name} must be finite, got {value!r}")
    return number


@dataclass
class Result:
    """What a formulation returns before forcedist verifies it.

    Attributes
    ----------
    status
        ``optimal``, ``infeasible``, ``unbounded``, ``inaccurate`` or ``error``
        as the method or its solver reports it.
    forces
        (n, 3) world-frame contact forces, or ``None``.
    objective
        Objective value in the formulation's own units, or ``None``.
    solver
        Name of the solver route that ran, ``None`` for closed forms.
    """

    status: str
    forces: NDArray[np.float64] | None = None
    objective: float | None = None
    solver: str | None = None
    build_time_s: float = 0.0
    solve_time_s: float = 0.0
    extras: dict[str, Any] = field(default_factory=dict)
    message: str | None = None


class Formulation(ABC):
    """A method of resolving the static indeterminacy of G q = w.

    Class attributes
    ----------------
    name
        Registry name (lower case, dashes), e.g. ``"min-max-force"``.
    paper
        Where it comes from, e.g. ``"Kumar & Waldron (1990), eq. (4)"``.
    problem_class
        ``"closed-form"``, ``"LP"``, ``"QP"``, ``"SOCP"``, ``"quasi-convex"``...
        (see :meth:`problem_class_for` for friction-dependent classes).
    optimiser
        True when an optimiser produces the answer: an answer that fails
        forcedist's checks is then ``inaccurate``.  A closed-form answer keeps
        ``optimal`` and reports what it breaks.
    options
        Accepted keyword options and a one-line description of each.
    """

    name: ClassVar[str]
    paper: ClassVar[str] = ""
    problem_class: ClassVar[str] = "closed-form"
    optimiser: ClassVar[bool] = True
    options: ClassVar[dict[str, str]] = {}
    #: Methods that need three non-collinear contacts (the W-frame planar solve).
    needs_plane: ClassVar[bool] = False

    def problem_class_for(self, friction: FrictionModel) -> str:
        """The problem class under a friction model (an LP with a pyramid, an SOCP with a cone)."""
        return self.problem_class

    def check_options(self, options: dict[str, Any]) -> None:
        """Reject options this formulation does not know, listing those it does."""
        if not options or options.keys() <= self.options.keys():  # (no sets made)
            return
        unknown = set(options) - set(self.options)
        if unknown:
            valid = ", ".join(sorted(self.options)) or "(none)"
            raise OptionError(
                f"method {self.name!r} has no option(s) {', '.join(sorted(unknown))}; "
                f"valid options: {valid}"
            )

    def check_values(self, friction: FrictionModel, options: dict[str, Any]) -> None:
        """Check the option values that no stance can make good (a required option
        missing, a number out of its range), raising :class:`OptionError` as :meth:`solve`
        would: what a study spec is checked by before any row runs.  The default: none
        (values that need the stance are checked by :meth:`solve`)."""
        return None

    @abstractmethod
    def solve(
        self, stance: Stance, friction: FrictionModel, solver: str | None, **options: Any
    ) -> Result:
        """Compute contact forces for ``stance`` (unverified; :func:`forcedist.solve` checks)."""

    def fast_solve(self, stance: Stance, friction: FrictionModel, solver: str | None,
                   options: dict[str, Any], tolerances: Tolerances) -> Solution | None:
        """:func:`forcedist.solve`'s verified answer by a short path, or ``None`` (the
        default): :func:`forcedist.solve` then takes the general one (:meth:`solve`)."""
        return None

    def solve_batch(self, batch: StanceBatch, friction: FrictionModel, solver: str | None,
                    **options: Any) -> BatchResult | None:
        """Many stances of one shape at once (:func:`forcedist.solve_many` uses it).

        ``None`` (the default) means the formulation has no batched form:
        :func:`forcedist.solve_many` then solves the stances one by one.
        """
        return None

    @property
    def description(self) -> str:
        """First line of the class docstring."""
        return (type(self).__doc__ or "").strip().splitlines()[0]


_REGISTRY: dict[str, type[Formulation]] = {}
_INSTANCES: dict[str, Formulation] = {}
_DISCOVERED = False
F = TypeVar("F", bound=type[Formulation])


def register(cls: F) -> F:
    """Class decorator: add a formulation to the registry under ``cls.name``."""
    name = cls.name
    if name in _REGISTRY and _REGISTRY[name] is not cls:
        raise ValueError(f"formulation name {name!r} registered twice")
    _REGISTRY[name] = cls
    return cls


def discover() -> None:
    """Import every module of :mod:`forcedist.formulations` so that each registers itself."""
    global _DISCOVERED
    if _DISCOVERED:
        return
    package = importlib.import_module("forcedist.formulations")
    for info in pkgutil.iter_modules(package.__path__):
        if not info.name.startswith("_"):
            importlib.import_module(f"{package.__name__}.{info.name}")
    _DISCOVERED = True


def method_names() -> list[str]:
    """Sorted names of all registered formulations."""
    discover()
    return sorted(_REGISTRY)


def get_formulation(name: str) -> Formulation:
    """The (shared) instance of a registered formulation.

    Raises
    ------
    UnknownMethodError
        With the valid names in its message.
    """
    discover()
    if not isinstance(name, str):
        raise InputError(f"method must be a str (a registered formulation's name), got "
                         f"{type(name).__name__}")
    if name not in _REGISTRY:
        raise UnknownMethodError(name, _REGISTRY)
    if name not in _INSTANCES:
        _INSTANCES[name] = _REGISTRY[name]()
    return _INSTANCES[name]


#: Fixed-width dtypes of the batch arrays (the longest status is 10 characters).
STATUS_DTYPE = "<U10"
ROUTE_DTYPE = "<U32"


@dataclass
class BatchResult:
    """What a formulation's :meth:`Formulation.solve_batch` returns for N stances (unverified).

    Attributes
    ----------
    status
        (N,) statuses as in :class:`Result`.
    forces
        (N, n, 3) world-frame forces, NaN where a stance has none.
    objective
        (N,) objective values, NaN where none.
    solver
        (N,) route names (``""`` for closed forms).
    solve_time_s, build_time_s
        (N,) seconds (a batch's shared work is spread evenly over its stances).
    extras, messages
        Per stance.
    """

    status: NDArray[np.str_]
    forces: NDArray[np.float64]
    objective: NDArray[np.float64]
    solver: NDArray[np.str_]
    solve_time_s: NDArray[np.float64]
    build_time_s: NDArray[np.float64]
    extras: list[dict[str, Any] | None] | LazyExtras
    messages: list[str | None]
    #: The same forces as (3, n, N) components, when the method computed them so.
    forces_c: NDArray[np.float64] | None = None

    @classmethod
    def empty(cls, count: int, n: int) -> BatchResult:
        """Every stance ``error`` with NaN forces, no extras (``None``) and no message."""
        return cls(np.full(count, "error", dtype=STATUS_DTYPE), np.full((count, n, 3), np.nan),
                   np.full(count, np.nan), np.full(count, "", dtype=ROUTE_DTYPE),
                   np.zeros(count), np.zeros(count), LazyExtras(count), [None] * count)

    @classmethod
    def closed_form(cls, forces_c: NDArray[np.float64], good: NDArray[np.bool_] | None,
                    elapsed: float, messages: list[str | None] | None = None,
                    extras: Sequence[dict[str, Any] | None] | None = None) -> BatchResult:
        """A closed form's result from its (3, n, N) force components: ``optimal`` where
        ``good`` (everywhere when ``None``), else ``error``; no objective; the elapsed time
        spread evenly.  ``forces`` is the (N, n, 3) view of ``forces_c`` (no copy), ``solver``
        a read-only view of one empty name."""
        count = forces_c.shape[2]
        if good is None:
            status = np.full(count, "optimal", dtype=STATUS_DTYPE)
        else:
            status = np.where(good, "optimal", "error").astype(STATUS_DTYPE)
        return cls(status, forces_c.transpose(2, 1, 0), np.full(count, np.nan),
                   np.broadcast_to(np.array("", dtype=ROUTE_DTYPE), (count,)),
                   np.full(count, elapsed / max(count, 1)),
                   np.zeros(count), [None] * count if extras is None else extras,  # type: ignore[arg-type]
                   [None] * count if messages is None else messages, forces_c)
