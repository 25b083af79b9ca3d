"""The peer libraries of the region tests (the ``peers`` extra), run as the tests need them.

- pypoman (GPL-3.0) is imported in the test process only (never by forcedist).
- hpp-centroidal-dynamics runs in a subprocess with its library path
  (:mod:`peers.hpp`, shared with the margin's cross-check).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from peers import hpp


def hpp_unavailable() -> str | None:
    """Why hpp-centroidal-dynamics cannot run here, or ``None`` when it can."""
    return hpp.available()


def hpp_polytopes(cases: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """hpp's gravito-inertial wrench cone H w <= h for each case (positions, normals, mu).

    Returns one dict per case: ``{"ok": True, "H": ..., "h": ...}`` or
    ``{"ok": False, "error": ...}`` (cdd's double description can fail).
    """
    return hpp.run([{**case, "algorithm": "EQUILIBRIUM_ALGORITHM_PP", "polytope": True}
                    for case in cases])


def hpp_com_inequalities(H: NDArray[np.float64], h: NDArray[np.float64], height: float,
                         gravity: float = 9.81) -> tuple[NDArray[np.float64],
                                                         NDArray[np.float64]]:
    """hpp's static-equilibrium CoM polygon on the plane z = ``height``: A (x, y) <= b.

    hpp writes the gravito-inertial wrench of a unit mass at c as w = D c + d,
    with d = (g, 0) and D = [0; [-g]×] for g = (0, 0, -9.81), and the CoM is in
    equilibrium when H (D c + d) <= h (its ``checkRobustEquilibrium``).  The
    cone is homogeneous, so mass and the magnitude of g do not matter.
    """
    g = np.array([0.0, 0.0, -gravity])
    D = np.zeros((6, 3))
    D[3:] = np.array([[0, g[2], -g[1]], [-g[2], 0, g[0]], [g[1], -g[0], 0]])  # [-g]×
    d = np.concatenate([g, np.zeros(3)])
    HD, Hd = H @ D, H @ d
    A = HD[:, :2]
    b = h - Hd - HD[:, 2] * height
    norms = np.linalg.norm(A, axis=1)
    keep = norms > 1e-12 * max(float(norms.max()), 1e-300)
    return A[keep] / norms[keep, None], b[keep] / norms[keep]


def clip_polygon(A: NDArray[np.float64], b: NDArray[np.float64], box: float = 1e3
                 ) -> NDArray[np.float64]:
    """Vertices of {x : A x <= b} (Sutherland-Hodgman clipping of a large square)."""
    poly = [np.array(p, dtype=float) for p in ([-box, -box], [box, -box], [box, box],
                                               [-box, box])]
    for a, beta in zip(A, b, strict=True):
        out: list[NDArray[np.float64]] = []
        for k in range(len(poly)):
            p, q = poly[k], poly[(k + 1) % len(poly)]
            fp, fq = a @ p - beta, a @ q - beta
            if fp <= 0:
                out.append(p)
            if fp * fq < 0:
                out.append(p + (q - p) * fp / (fp - fq))
        poly = out
        if not poly:
            break
    return np.array(poly).reshape(-1, 2)
