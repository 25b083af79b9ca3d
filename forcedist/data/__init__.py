"""Example stances shipped with forcedist: ``forcedist.data.path("asv-uneven.json")``.

The files are package data, found through :mod:`importlib.resources`, so an
example runs from any working directory.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from forcedist.errors import UnknownNameError


def names() -> list[str]:
    """The names of the shipped data files, sorted."""
    return sorted(p.name for p in resources.files(__name__).iterdir()
                  if p.is_file() and p.name.endswith(".json"))


def path(name: str) -> Path:
    """The path of a shipped data file, e.g. ``path("asv-uneven.json")``.

    Raises
    ------
    UnknownNameError
        An unknown name (an :class:`~forcedist.errors.InputError`); the message
        lists the valid names.
    """
    valid = names()
    if name not in valid:
        raise UnknownNameError("data file", name, valid)
    # forcedist is installed as files (never zipped), so the resource is a real path
    return Path(str(resources.files(__name__).joinpath(name)))
