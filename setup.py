"""Build of forcedist's one compiled module, ``forcedist._kernel`` (the rest: pyproject.toml).

The module is optional: where it cannot be built (no C compiler), forcedist runs the
same checks in numpy (``forcedist.kernel``).  It is built against numpy's headers
(a build requirement, ``pyproject.toml``) to read the arrays it is handed straight off
them (``get_view`` in ``forcedist/_kernel.c``); without numpy at build time it takes
them through the buffer protocol alone, with the same answers.  On POSIX systems it
uses threads (pthreads) for the simplex's batches.
"""

import os

from setuptools import Extension, setup

try:
    import numpy
except ImportError:  # the buffer protocol alone
    include_dirs: list[str] = []
    macros: list[tuple[str, str | None]] = []
else:
    include_dirs = [numpy.get_include()]
    macros = [("FD_NUMPY", None)]
# POSIX threads for the simplex's batches (``lp_gathered``); elsewhere they run on one
link_args: list[str] = []
if os.name == "posix":
    macros.append(("FD_THREADS", None))
    link_args = ["-pthread"]

setup(ext_modules=[Extension("forcedist._kernel", ["forcedist/_kernel.c", "forcedist/_lp.c"],
                             depends=["forcedist/_lp.h"], include_dirs=include_dirs,
                             define_macros=macros,
                             extra_compile_args=["-O3", "-std=c11", *link_args],
                             extra_link_args=link_args, optional=True)])
