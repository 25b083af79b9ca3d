"""The ``forcedist`` command's flags: argparse types and the checks run before any work.

Every flag is checked before a command starts computing, so that a typo costs
nothing: argparse types (:func:`number`, :func:`integer`, :func:`output_folder`
...) check one flag's text, and the ``check_*`` functions the flags that depend
on each other or on a registry (method, solver and friction names).  A bad flag
is an argparse usage error (exit status 2) or an :class:`~forcedist.errors.InputError`
(exit status 2 as well), never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from forcedist.errors import InputError, OptionError

#: Bounds of ``forcedist walk``'s flags (s, except the friction coefficient).
WALK_LIMITS = {"duration": (0.0, 600.0), "period": (0.1, 60.0), "mu": (0.0, 100.0),
               "grid_dt": (1e-3, 600.0)}
#: Largest ``--seed`` (that of :data:`forcedist.robots.terrain.MAX_SEED`, not imported:
#: the robots package loads Pinocchio, too slow for building the parser).
MAX_SEED = 2**32 - 1
#: A walk takes at most this many gait cycles (duration / period) ...
MAX_WALK_CYCLES = 1000
#: ... and at most this many grid instants (duration / grid_dt).
MAX_GRID_SAMPLES = 10_000
#: Bounds of ``forcedist bench``'s counts.
BENCH_LIMITS = {"repeats": (2, 10_000), "fresh": (1, 1_000)}

#: What each known method option's VALUE must be on the command line: ``bool``
#: (true or false), ``number`` (a JSON number), ``name`` (text), ``norm`` (inf, 1
#: or 2), ``forces`` (an array of numbers within 1e9 N) or ``stiffness`` (an array
#: of relative stiffnesses in [1e-6, 1e6]).  The method checks the value's range
#: and shape itself; an option missing here is passed on as parsed.
OPTION_KINDS = {"tie_break": "bool", "margin": "bool", "profile": "name", "norm": "norm",
                "tol": "number", "floor": "number", "reference": "forces",
                "stiffness": "stiffness"}
_ARRAY_BOUNDS = {"forces": (-1e9, 1e9, "N"), "stiffness": (1e-6, 1e6, "(relative)")}


def _interval(lo: float, hi: float, lo_open: bool, hi_open: bool) -> str:
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def number(lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False,
           unit: str = "") -> Callable[[str], float]:
    """An argparse type: a finite number in [lo, hi] (open ends as asked)."""
    interval = _interval(lo, hi, lo_open, hi_open) + (f" {unit}" if unit else "")

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number in {interval}, "
                                             f"got {text!r}") from None
        inside = (lo < x if lo_open else lo <= x) and (x < hi if hi_open else x <= hi)
        if not inside:  # also NaN
            raise argparse.ArgumentTypeError(f"must be a number in {interval}, got {text!r}")
        return x

    return parse


def integer(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: an integer in [lo, hi]."""

    def parse(text: str) -> int:
        try:
            k = int(text.strip()) if len(text) <= 30 else None
        except ValueError:
            k = None
        if k is None or not lo <= k <= hi:
            raise argparse.ArgumentTypeError(f"must be an integer in [{lo}, {hi}], got {text!r}")
        return k

    return parse


def duty_factor(text: str) -> float | str:
    """``--duty-factor``: a number in (0, 1] or ``variable``."""
    if text == "variable":
        return text
    try:
        return number(0.0, 1.0, lo_open=True)(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(
            f"must be a number in (0, 1] or 'variable', got {text!r}") from None


def _writable_parent(path: Path) -> Path | None:
    """The nearest existing ancestor of ``path`` when it is not a writable folder."""
    parent = path.absolute().parent
    while not parent.exists():
        parent = parent.parent
    return None if parent.is_dir() and os.access(parent, os.W_OK | os.X_OK) else parent


def output_folder(text: str) -> str:
    """An argparse type: a folder to write into (existing, or one that can be created)."""
    path = Path(text)
    if not text:
        raise argparse.ArgumentTypeError("is empty; give an output folder")
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} exists and is not a folder; "
                                         "give a folder (it is created if missing)")
    if path.is_dir() and not os.access(path, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"cannot write into the folder {text!r}")
    blocked = None if path.is_dir() else _writable_parent(path)
    if blocked is not None:
        raise argparse.ArgumentTypeError(f"cannot create {text!r}: {str(blocked)!r} is not a "
                                         "writable folder")
    return text


def output_file(text: str) -> str:
    """An argparse type: a file to write (overwritten if it exists) in an existing folder."""
    path = Path(text)
    if not text or path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder; give a file name")
    if not path.absolute().parent.is_dir():
        raise argparse.ArgumentTypeError(f"the folder of {text!r} does not exist")
    if (path.exists() and not os.access(path, os.W_OK)) or not os.access(
            path.absolute().parent, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"cannot write {text!r}")
    return text


def _refuse_constant(name: str) -> Any:
    raise ValueError(name)


def key_values(pairs: Sequence[str], what: str) -> dict[str, Any]:
    """``KEY=VALUE`` pairs as a dict: VALUE parsed as strict JSON when it can be, else text.

    Raises
    ------
    OptionError
        A pair without ``=``, an empty or repeated KEY, or a VALUE of NaN or Infinity.
    """
    options: dict[str, Any] = {}
    for pair in pairs:
        if "=" not in pair:
            raise OptionError(f"{what} {pair!r} must be KEY=VALUE")
        key, text = (part.strip() for part in pair.split("=", 1))
        if not key:
            raise OptionError(f"{what} {pair!r} has an empty KEY; write KEY=VALUE")
        if key in options:
            raise OptionError(f"{what} {key!r} is given twice; give it once")
        try:
            value: Any = json.loads(text, parse_constant=_refuse_constant)
        except ValueError as exn:
            if text in ("NaN", "Infinity", "-Infinity"):
                raise OptionError(f"{what} {key}={text}: the value must be finite") from exn
            value = text
        options[key] = value
    return options


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _flat(value: Any, depth: int = 0) -> list[Any] | None:
    """The leaves of nested lists (at most 3 deep), or None when not a list of lists."""
    if not isinstance(value, list) or depth > 2:
        return None
    leaves: list[Any] = []
    for x in value:
        if isinstance(x, list):
            inner = _flat(x, depth + 1)
            if inner is None:
                return None
            leaves.extend(inner)
        else:
            leaves.append(x)
    return leaves


def check_option_values(options: dict[str, Any]) -> None:
    """Check the command-line values of the known method options (:data:`OPTION_KINDS`).

    Raises
    ------
    OptionError
        A value of the wrong kind, with what the option takes.
    """
    for key, value in options.items():
        kind = OPTION_KINDS.get(key)
        if kind == "bool" and not isinstance(value, bool):
            raise OptionError(f"option {key} must be true or false, got {value!r}")
        if kind == "number" and not _is_number(value):
            raise OptionError(f"option {key} must be a number, got {value!r}")
        if kind in ("name", "norm") and not isinstance(value, (str, int, float)):
            raise OptionError(f"option {key} must be a name, got {value!r}")
        if kind in _ARRAY_BOUNDS:
            lo, hi, unit = _ARRAY_BOUNDS[kind]
            leaves = _flat(value)
            if leaves is None or not leaves or not all(_is_number(x) for x in leaves):
                raise OptionError(f"option {key} must be a JSON array of numbers, "
                                  f"e.g. {key}=[1,2,3], got {value!r}")
            if not all(lo <= x <= hi for x in leaves):
                raise OptionError(f"option {key}: every value must lie in [{lo:g}, {hi:g}] "
                                  f"{unit}")


def check_walk(duration: float, period: float, grid_dt: float | None) -> None:
    """The walk's flags together: at most :data:`MAX_WALK_CYCLES` cycles and
    :data:`MAX_GRID_SAMPLES` grid instants."""
    if duration / period > MAX_WALK_CYCLES:
        raise InputError(f"--duration / --period is {duration / period:g} gait cycles; "
                         f"at most {MAX_WALK_CYCLES}")
    if grid_dt is not None and duration / grid_dt > MAX_GRID_SAMPLES:
        raise InputError(f"--duration / --grid-dt is {duration / grid_dt:g} instants; "
                         f"at most {MAX_GRID_SAMPLES}")
