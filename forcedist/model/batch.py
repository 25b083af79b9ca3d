"""Many solutions at once: :class:`Solutions`, what :func:`forcedist.solve_many` returns.

Arrays over the batch, in the order of the stances given: ``status`` (N,),
``n_contacts`` (N,), ``forces`` (N, n_max, 3) padded with NaN beyond each
stance's contacts, ``objective`` (N,), ``verified`` (N,), every metric of
:data:`forcedist.model.metrics.METRIC_NAMES` as an (N,) array, the solver of
each answer and the solve and build times.  ``solutions[i]`` is the i-th
answer as a :class:`~forcedist.model.solution.Solution`; ``to_frame()`` is
one tidy row per stance.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, overload

import numpy as np
from numpy.typing import NDArray

from forcedist.model.metrics import METRIC_NAMES
from forcedist.model.solution import Solution

if TYPE_CHECKING:
    import pandas as pd


class ExtrasColumns(Sequence[dict[str, Any] | None]):
    """Per-stance extras kept as columns, each stance's dict made when it is asked for.

    Parameters
    ----------
    columns
        Name -> (N,) or (N, k) array (a row becomes a float or a list).
    valid
        (N,) which stances have extras (``None`` elsewhere).
    """

    def __init__(self, columns: dict[str, NDArray[np.float64]], valid: NDArray[np.bool_]) -> None:
        self.columns, self.valid = columns, valid

    def __len__(self) -> int:
        return len(self.valid)

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        if not self.valid[index]:
            return None
        return {k: (v[index].tolist() if v.ndim > 1 else float(v[index]))
                for k, v in self.columns.items()}


class LazyExtras(Sequence[dict[str, Any] | None]):
    """Per-stance extras of a batch, each made when it is asked for (a batch's records
    were some 4 us a stance made up front).

    Rows are ``None`` until set: one at a time (``extras[i] = {...}``), or many at once
    by :meth:`put`, whose maker makes the dict of each when it is read (a fresh dict
    each time).  Pickled, it becomes the list of its dicts.
    """

    def __init__(self, count: int) -> None:
        self._given: list[dict[str, Any] | None] = [None] * count
        self._maker = np.full(count, -1, dtype=np.int64)
        self._at = np.zeros(count, dtype=np.int64)
        self._makers: list[Callable[[int], dict[str, Any]]] = []

    def __len__(self) -> int:
        return len(self._given)

    def put(self, rows: NDArray[np.int64], make: Callable[[int], dict[str, Any]]) -> None:
        """Rows ``rows`` are ``make(k)``, k the place of each in ``rows``."""
        self._maker[rows] = len(self._makers)
        self._at[rows] = np.arange(len(rows))
        self._makers.append(make)

    @overload
    def __getitem__(self, index: int) -> dict[str, Any] | None: ...

    @overload
    def __getitem__(self, index: slice) -> list[dict[str, Any] | None]: ...

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        j = int(self._maker[index])
        if j < 0:
            return self._given[index]
        return self._makers[j](int(self._at[index]))

    def __setitem__(self, index: int, value: dict[str, Any] | None) -> None:
        self._given[index] = value
        self._maker[index] = -1

    def __reduce__(self) -> tuple[Any, ...]:
        return (list, (list(self),))


@dataclass(frozen=True, eq=False)
class Solutions:
    """The answers of one method for a batch of stances (see the module docstring).

    Attributes
    ----------
    method, friction
        The method and friction model, as in :class:`Solution`.
    status
        (N,) strings, each one of :data:`forcedist.model.solution.STATUSES`.
    n_contacts
        (N,) contact counts.
    forces
        (N, n_max, 3) world-frame forces (N), NaN where a stance has fewer contacts
        or no forces (status other than ``optimal`` and ``inaccurate``).
    objective
        (N,) objective values in the method's units, NaN where there is none.
    verified
        (N,) forcedist's own check of the forces.
    metrics
        Each metric name -> (N,) array (NaN where a stance has no forces).
    solver
        (N,) solver route names (``""`` for closed forms).
    solve_time_s, build_time_s
        (N,) seconds, as in :class:`Solution`.
    violations
        Each violation name -> (N,) array (N), NaN without forces.
    extras
        Per stance, the method's extras (``None`` or ``{}`` where none).
    messages
        Per stance, the message or ``None``.
    """

    method: str
    friction: str
    status: NDArray[np.str_]
    n_contacts: NDArray[np.int64]
    forces: NDArray[np.float64]
    objective: NDArray[np.float64]
    verified: NDArray[np.bool_]
    metrics: dict[str, NDArray[np.float64]]
    solver: NDArray[np.str_]
    solve_time_s: NDArray[np.float64]
    build_time_s: NDArray[np.float64]
    violations: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    extras: Sequence[dict[str, Any] | None] = ()
    messages: Sequence[str | None] = ()

    def __len__(self) -> int:
        return len(self.status)

    @overload
    def __getitem__(self, index: int) -> Solution: ...

    @overload
    def __getitem__(self, index: slice) -> list[Solution]: ...

    def __getitem__(self, index: int | slice) -> Solution | list[Solution]:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        i = range(len(self))[index]  # negative indices, IndexError
        n = int(self.n_contacts[i])
        status = str(self.status[i])
        has_forces = status in ("optimal", "inaccurate") and not np.isnan(self.forces[i, :n]).any()
        objective = float(self.objective[i])
        return Solution(
            method=self.method,
            friction=self.friction,
            solver=str(self.solver[i]) or None,
            status=status,
            forces=self.forces[i, :n].copy() if has_forces else None,
            objective=objective if np.isfinite(objective) else None,
            metrics=({k: _none_if_nan(v[i]) for k, v in self.metrics.items()}
                     if has_forces else {}),
            verified=bool(self.verified[i]),
            violations=({k: float(v[i]) for k, v in self.violations.items()}
                        if has_forces else {}),
            solve_time_s=float(self.solve_time_s[i]),
            build_time_s=float(self.build_time_s[i]),
            extras=dict(self.extras[i] or {}) if self.extras else {},
            message=self.messages[i] if self.messages else None,
        )

    def __iter__(self) -> Iterator[Solution]:
        for i in range(len(self)):
            yield self[i]

    def to_frame(self) -> pd.DataFrame:
        """One row per stance: index, status, solver, objective, verified, metrics, times."""
        import pandas as pd

        columns: dict[str, Any] = {
            "stance": np.arange(len(self)),
            "method": self.method,
            "friction": self.friction,
            "solver": self.solver,
            "status": self.status,
            "n_contacts": self.n_contacts,
            "objective": self.objective,
            "verified": self.verified,
        }
        columns.update({name: self.metrics[name] for name in METRIC_NAMES if name in self.metrics})
        columns.update({f"violation_{k}": v for k, v in self.violations.items()})
        columns["solve_time_s"] = self.solve_time_s
        columns["build_time_s"] = self.build_time_s
        return pd.DataFrame(columns)

    @classmethod
    def from_solutions(cls, method: str, friction: str, solutions: Sequence[Solution],
                       n_contacts: Sequence[int]) -> Solutions:
        """Stack single :class:`Solution` objects (all of one method and friction model)."""
        count = len(solutions)
        n = np.asarray(n_contacts, dtype=np.int64).reshape(count)
        n_max = int(n.max(initial=0))
        forces = np.full((count, n_max, 3), np.nan)
        for i, s in enumerate(solutions):
            if s.forces is not None:
                forces[i, : len(s.forces)] = s.forces
        metrics = {name: np.array([_nan_if_none(s.metrics.get(name)) for s in solutions])
                   for name in METRIC_NAMES}
        names = sorted({k for s in solutions for k in s.violations})
        violations = {k: np.array([s.violations.get(k, np.nan) if s.violations else np.nan
                                   for s in solutions]) for k in names}
        return cls(
            method=method,
            friction=friction,
            status=np.array([s.status for s in solutions], dtype=str),
            n_contacts=n,
            forces=forces,
            objective=np.array([_nan_if_none(s.objective) for s in solutions]),
            verified=np.array([s.verified for s in solutions], dtype=bool),
            metrics=metrics,
            solver=np.array([s.solver or "" for s in solutions], dtype=str),
            solve_time_s=np.array([s.solve_time_s for s in solutions]),
            build_time_s=np.array([s.build_time_s for s in solutions]),
            violations=violations,
            extras=[s.extras for s in solutions],
            messages=[s.message for s in solutions],
        )


def _nan_if_none(value: float | None) -> float:
    return np.nan if value is None else float(value)


def _none_if_nan(value: Any) -> float | None:
    x = float(value)
    return None if np.isnan(x) else x
