"""Extra column sets: opt-in columns of the results table, computed per solved batch.

A column set adds columns after the per-leg ones, for the rows of a spec that
names it (``columns = ["NAME"]`` at the top of the spec).  It declares its
columns and their dtypes from the table's legs, and computes them from the
stances and the :class:`forcedist.Solutions` of one case x variant, as arrays
(one value per stance).  Rows without an answer (a failed solve) take the
dtype's empty value (NaN, ``""``, ``False``, -1).  A plugin module registers
its own::

    from forcedist.studies.columns import ColumnSet, register_columns

    register_columns(ColumnSet(
        "contacts", "number of contacts",
        columns=lambda legs: {"contacts": "int64"},
        compute=lambda stances, solutions, variant: {"contacts": solutions.n_contacts}))
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from forcedist.errors import UnknownNameError
from forcedist.model.batch import Solutions
from forcedist.model.stance import Stance
from forcedist.studies.variants import Variant

DTYPES = ("str", "int64", "float64", "bool")


@dataclass(frozen=True)
class ColumnSet:
    """A named set of extra columns (see the module docstring).

    Attributes
    ----------
    name, description
        How a spec names it, and what it adds.
    columns
        The table's legs -> ``{column: dtype}``, dtypes among :data:`DTYPES`.
    compute
        ``(stances, solutions, variant) -> {column: array of len(stances)}``.
    """

    name: str
    description: str
    columns: Callable[[Sequence[str]], Mapping[str, str]]
    compute: Callable[[Sequence[Stance], Solutions, Variant], Mapping[str, Any]]


_REGISTRY: dict[str, ColumnSet] = {}

#: Column sets forcedist ships, by name: the module that registers each, imported when
#: the set is first looked up (so that a worker imports the regions only if it uses them).
BUILTIN = {"region": "forcedist.studies.region_columns"}


def _builtins() -> None:
    for name, module in BUILTIN.items():
        if name not in _REGISTRY:
            importlib.import_module(module)


def register_columns(column_set: ColumnSet) -> ColumnSet:
    """Register (or replace) a column set under its name."""
    _REGISTRY[column_set.name] = column_set
    return column_set


def column_set_names() -> list[str]:
    """Names of the registered column sets (forcedist's own included)."""
    _builtins()
    return sorted(_REGISTRY)


def get_column_set(name: str) -> ColumnSet:
    """The registered column set ``name``.

    Raises
    ------
    UnknownNameError
        Naming the registered sets.
    """
    if name in BUILTIN and name not in _REGISTRY:
        _builtins()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise UnknownNameError("column set", name, _REGISTRY) from None


def extra_columns(names: Sequence[str], legs: Sequence[str]) -> dict[str, str]:
    """The columns (and dtypes) the named sets add, in order."""
    out: dict[str, str] = {}
    for name in names:
        for column, dtype in get_column_set(name).columns(legs).items():
            if dtype not in DTYPES:
                raise ValueError(f"column set {name}: column {column} has dtype {dtype!r}; "
                                 f"dtypes: {', '.join(DTYPES)}")
            out[column] = dtype
    return out


def compute_columns(names: Sequence[str], stances: Sequence[Stance], solutions: Solutions,
                    variant: Variant, legs: Sequence[str]) -> dict[str, np.ndarray]:
    """The named sets' columns for one batch, checked for length."""
    out: dict[str, np.ndarray] = {}
    for name in names:
        column_set = get_column_set(name)
        declared = column_set.columns(legs)
        values = column_set.compute(stances, solutions, variant)
        for column in declared:
            array = np.asarray(values[column])
            if array.shape != (len(stances),):
                raise ValueError(f"column set {name}: column {column} has shape "
                                 f"{array.shape}, expected ({len(stances)},)")
            out[column] = array
    return out
