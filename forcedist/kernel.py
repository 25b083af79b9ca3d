"""The compiled per-solve kernel (``forcedist._kernel``, built from ``_kernel.c``), when built.

:data:`compiled` is the module, or ``None`` where it was not built (no C
compiler at install time) or where ``FORCEDIST_KERNEL=0`` is set: the callers
(:func:`forcedist.solvers.native.certify.certify_optimal`,
:func:`forcedist.model.solution.verify` and the friction rows of
:class:`forcedist.formulations.convex.StanceProblem`) then compute the same in numpy.
Both paths compute the same quantities; the tests compare them.  This module
sits on the ground floor with :mod:`forcedist.errors`: it imports nothing of
forcedist's.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from types import ModuleType

#: Set to ``0`` to run the numpy checks even where the kernel is built.
ENVIRONMENT = "FORCEDIST_KERNEL"


def _load() -> ModuleType | None:
    if os.environ.get(ENVIRONMENT, "1").strip() == "0":
        return None
    try:
        import forcedist._kernel as _kernel
    except ImportError:
        return None
    return _kernel


#: ``forcedist._kernel``, or ``None`` (see the module docstring).
compiled: ModuleType | None = _load()

#: Set to a count of threads for the kernel's batches (``solve_many``'s simplex groups);
#: unset: the cores this process may run on.
THREADS_ENVIRONMENT = "FORCEDIST_THREADS"

_threads: ContextVar[int | None] = ContextVar("forcedist_threads", default=None)


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not on every platform
        return os.cpu_count() or 1


def threads() -> int:
    """The threads a kernel batch may use here: :func:`using_threads`'s count, else
    ``FORCEDIST_THREADS``, else the cores this process may run on (at least 1)."""
    chosen = _threads.get()
    if chosen is not None:
        return chosen
    given = os.environ.get(THREADS_ENVIRONMENT, "").strip()
    if given.isdigit() and int(given) > 0:
        return int(given)
    return max(_cores(), 1)


@contextmanager
def using_threads(count: int | None) -> Iterator[None]:
    """Kernel batches inside the block use ``count`` threads (``None``: as outside it)."""
    if count is None:
        yield
        return
    token = _threads.set(count)
    try:
        yield
    finally:
        _threads.reset(token)
