"""The built-in solver routes, as one table of data.

Plain names are cvxpy's interfaces; ``qpsolvers:NAME`` go through qpsolvers
(QP standard form, an LP being a QP with P = 0), ``scipy:highs`` through
:func:`scipy.optimize.linprog` and ``native:NAME`` call the back-end's own
Python API on data compiled once (:mod:`forcedist.solvers.native`).
``reliable`` lists the classes for which a route's ``infeasible`` stands
without a second opinion: interior-point
Clarabel for all three, HiGHS for LPs.
"""

from __future__ import annotations

from forcedist.solvers import highs_
from forcedist.solvers.cvxpy_ import cvxpy_backend
from forcedist.solvers.native.route import native_backend
from forcedist.solvers.qpsolvers_ import QpsolversInterface
from forcedist.solvers.routes import (
    LP_ONLY,
    LP_QP,
    LP_QP_SOCP,
    LP_SOCP,
    QP_ONLY,
    Backend,
    Route,
    register_route,
)
from forcedist.solvers.scipy_ import ScipyHighsInterface

_SOCP_NO = ("SOCP", "a QP solver: second-order cones are not in its problem form")
_QP_NO = ("QP", "an LP solver: no quadratic objective")
_QUADPROG_LP = ("LP", "quadprog needs a positive-definite P (Goldfarb-Idnani dual method); "
                "an LP has P = 0")


def _backend(pkg: str, solver: str | QpsolversInterface) -> Backend:
    backend = cvxpy_backend(solver)
    return highs_.quiet(backend) if pkg == "highspy" else backend


def _cvxpy(name: str, classes: frozenset[str], pkg: str, reliable: frozenset[str] = frozenset(),
           install: str = "", refuses: tuple[tuple[str, str], ...] = ()) -> Route:
    return Route(
        name, classes, _backend(pkg, name.upper()), f"cvxpy:{name}", reliable,
        modules=("cvxpy", pkg), package=pkg, install=install or f"pip install {pkg}",
        refuses=refuses, cvxpy_solver=name.upper(),
    )


def _qpsolvers(name: str, classes: frozenset[str], module: str, pkg: str,
               refuses: tuple[tuple[str, str], ...] = (_SOCP_NO,)) -> Route:
    return Route(
        f"qpsolvers:{name}", classes, _backend(pkg, QpsolversInterface(name)),
        f"qpsolvers:{name}", modules=("qpsolvers", module), package=pkg,
        install=f"pip install qpsolvers {pkg}", refuses=refuses,
    )


def _native(key: str, classes: frozenset[str], module: str, pkg: str,
            reliable: frozenset[str] = frozenset(),
            refuses: tuple[tuple[str, str], ...] = (_SOCP_NO,)) -> Route:
    return Route(
        f"native:{key}", classes, native_backend(key), f"native:{key}", reliable,
        modules=(module,), package=pkg, install=f"pip install {pkg}", refuses=refuses,
        native=True,
    )


BUILTIN_ROUTES: tuple[Route, ...] = (
    _cvxpy("clarabel", LP_QP_SOCP, "clarabel", LP_QP_SOCP),
    _cvxpy("ecos", LP_SOCP, "ecos", install="pip install 'forcedist[ecos]'  (ECOS is GPL-3.0)",
           refuses=(("QP", "ECOS takes no quadratic objective through cvxpy"),)),
    _cvxpy("scs", LP_QP_SOCP, "scs"),
    _cvxpy("highs", LP_QP, "highspy", LP_ONLY, refuses=(_SOCP_NO,)),
    _cvxpy("osqp", LP_QP, "osqp", refuses=(_SOCP_NO,)),
    _cvxpy("piqp", LP_QP, "piqp", refuses=(_SOCP_NO,)),
    Route("proxqp", LP_QP, cvxpy_backend("PROXQP"), "cvxpy:proxqp",
          modules=("cvxpy", "proxsuite"), package="proxsuite", install="pip install proxsuite",
          refuses=(_SOCP_NO,), cvxpy_solver="PROXQP"),
    _cvxpy("daqp", LP_QP, "daqp", refuses=(_SOCP_NO,)),
    _qpsolvers("clarabel", LP_QP, "clarabel", "clarabel"),
    _qpsolvers("daqp", LP_QP, "daqp", "daqp"),
    _qpsolvers("highs", LP_QP, "highspy", "highspy"),
    _qpsolvers("osqp", LP_QP, "osqp", "osqp"),
    _qpsolvers("piqp", LP_QP, "piqp", "piqp"),
    _qpsolvers("proxqp", LP_QP, "proxsuite", "proxsuite"),
    _qpsolvers("quadprog", QP_ONLY, "quadprog", "quadprog", refuses=(_QUADPROG_LP, _SOCP_NO)),
    Route("scipy:highs", LP_ONLY, cvxpy_backend(ScipyHighsInterface()), "scipy:highs",
          modules=("scipy",), package="scipy", install="pip install scipy",
          refuses=(_QP_NO, ("SOCP", "an LP solver: no cones"))),
    # The native routes (forcedist.solvers.native): the back-end's own API on data
    # compiled once from the same declaration; statuses decided by certificates.
    _native("clarabel", LP_QP_SOCP, "clarabel", "clarabel", LP_QP_SOCP, refuses=()),
    _native("daqp", LP_QP, "daqp", "daqp"),
    _native("highs", LP_ONLY, "highspy", "highspy", LP_ONLY,
            refuses=(("QP", "HiGHS's QP solver stops about 1e-6 short of the optimum on "
                            "these problems (measured), which forcedist cannot certify; "
                            "its LPs are exact"), _SOCP_NO)),
    _native("osqp", LP_QP, "osqp", "osqp"),
    _native("piqp", LP_QP, "piqp", "piqp"),
    _native("proxqp", LP_QP, "proxsuite", "proxsuite"),
    _native("quadprog", QP_ONLY, "quadprog", "quadprog", refuses=(_QUADPROG_LP, _SOCP_NO)),
    # forcedist's own LP solver (forcedist/_lp.c), in the compiled kernel.
    Route("native:simplex", LP_ONLY, native_backend("simplex"), "native:simplex",
          modules=("forcedist._kernel",), package="forcedist",
          install="pip install --force-reinstall forcedist (where a C compiler is found: "
                  "it builds forcedist._kernel)",
          refuses=(_QP_NO, ("SOCP", "an LP solver: no cones")), native=True),
)

for _route in BUILTIN_ROUTES:
    register_route(_route)
