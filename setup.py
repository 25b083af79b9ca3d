"""Build of forcedist's one compiled module, ``forcedist._kernel`` (everything else is pyproject.toml).

The module is optional: where it cannot be built (no C compiler), forcedist runs the
same checks in numpy (``forcedist.kernel``).
"""

from setuptools import Extension, setup

setup(ext_modules=[Extension("forcedist._kernel", ["forcedist/_kernel.c", "forcedist/_lp.c"],
                             depends=["forcedist/_lp.h"],
                             extra_compile_args=["-O3", "-std=c11"], optional=True)])
