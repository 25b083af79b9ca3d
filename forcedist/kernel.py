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
