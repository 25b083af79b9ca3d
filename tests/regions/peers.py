"""The peer libraries of the region tests (the ``peers`` extra), run as the tests need them.

- pypoman (GPL-3.0) is imported in the test process only (never by forcedist).
- hpp-centroidal-dynamics' wheel loads its C++ library from ``cmeel.prefix/lib``,
  which must be on ``LD_LIBRARY_PATH`` before the process starts: it runs in a
  subprocess (``hpp_peer.py``) with that environment, given stances as JSON on
  stdin and answering the polytope inequalities as JSON on stdout.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

HPP_SCRIPT = Path(__file__).with_name("hpp_peer.py")


def cmeel_lib() -> Path:
    """Where the cmeel wheels (pinocchio's, hpp's) keep their shared libraries."""
    return Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "lib"


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = os.pathsep.join(
        p for p in (str(cmeel_lib()), env.get("LD_LIBRARY_PATH", "")) if p)
    return env


@cache
def hpp_unavailable() -> str | None:
    """Why hpp-centroidal-dynamics cannot run here, or ``None`` when it can."""
    done = subprocess.run([sys.executable, "-c", "import hpp_centroidal_dynamics"],
                          env=_env(), capture_output=True, text=True, timeout=120)
    if done.returncode == 0:
        return None
    last = (done.stderr.strip().splitlines() or ["(no message)"])[-1]
    return ("hpp-centroidal-dynamics (the peers extra: pip install -e '.[peers]') does not "
            f"import with {cmeel_lib()} on LD_LIBRARY_PATH: {last}")


def hpp_polytopes(cases: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """hpp's gravito-inertial wrench cone H w <= h for each case (positions, normals, mu).

    Returns one dict per case: ``{"ok": True, "H": ..., "h": ...}`` or
    ``{"ok": False, "error": ...}`` (cdd's double description can fail).
    """
    done = subprocess.run([sys.executable, str(HPP_SCRIPT)], input=json.dumps(cases),
                          env=_env(), capture_output=True, text=True, timeout=300)
    if done.returncode != 0:
        raise RuntimeError(f"hpp_peer.py failed: {done.stderr.strip()[-2000:]}")
    out: list[dict[str, Any]] = json.loads(done.stdout.strip().splitlines()[-1])
    return out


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
