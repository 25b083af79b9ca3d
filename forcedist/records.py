"""Frozen records made quickly: :func:`quick_init` for frozen dataclasses built on every solve.

A frozen dataclass's generated ``__init__`` sets each field through
``object.__setattr__`` (a call per field); :class:`forcedist.Solution` and the
native certificate are made on every solve, where those calls are a few
microseconds of a solve of tens.  :func:`quick_init` replaces the generated
``__init__`` by one that writes the instance's ``__dict__`` in one update (the same
arguments, defaults, default factories and ``__post_init__``).  The instances stay
frozen: assigning a field still raises ``FrozenInstanceError``.  This module sits on
the ground floor with :mod:`forcedist.errors`: it imports nothing of forcedist's.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

T = TypeVar("T")

_MISSING = object()


def quick_init(cls: type[T]) -> type[T]:
    """Give the frozen dataclass ``cls`` an ``__init__`` that sets its fields in one
    ``__dict__`` update (see the module docstring); returns ``cls``."""
    params = getattr(cls, "__dataclass_params__", None)
    if params is None or not params.frozen or "__slots__" in cls.__dict__:
        raise TypeError(f"{cls.__name__} is not a frozen dataclass with a __dict__")
    names: dict[str, Any] = {"_MISSING": _MISSING}
    record: Any = cls
    args, items = [], []
    for f in dataclasses.fields(record):
        if not f.init:
            raise TypeError(f"{cls.__name__}.{f.name}: quick_init needs every field in __init__")
        if f.default is not dataclasses.MISSING:
            names[f"_d_{f.name}"] = f.default
            args.append(f"{f.name}=_d_{f.name}")
            items.append(f"{f.name!r}: {f.name}")
        elif f.default_factory is not dataclasses.MISSING:
            names[f"_f_{f.name}"] = f.default_factory
            args.append(f"{f.name}=_MISSING")
            items.append(f"{f.name!r}: _f_{f.name}() if {f.name} is _MISSING else {f.name}")
        else:
            args.append(f.name)
            items.append(f"{f.name!r}: {f.name}")
    post = "\n    self.__post_init__()" if hasattr(cls, "__post_init__") else ""
    source = (f"def __init__(self, {', '.join(args)}):\n"
              f"    self.__dict__.update({{{', '.join(items)}}}){post}\n")
    exec(source, names)
    init = names["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    init.__doc__ = cls.__init__.__doc__
    cls.__init__ = init  # type: ignore[misc,method-assign]
    return cls
