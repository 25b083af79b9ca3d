"""Run hpp-centroidal-dynamics in a subprocess (its wheel needs its own library path).

The 9.0.2 wheel's extension imports only with its ``cmeel.prefix/lib`` on
``LD_LIBRARY_PATH``, which must be set before the process starts: the helper starts a
Python subprocess with it and exchanges JSON.  :func:`available` says why not when the
peer cannot run (not installed), for a ``pytest.skip`` with the reason.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

SCRIPT = r"""
import json, sys
import numpy as np
import hpp_centroidal_dynamics as hpp
out = []
for case in json.load(sys.stdin):
    eq = hpp.Equilibrium("forcedist", case.get("mass", 1.0), case.get("generators", 4),
                         hpp.SolverLP.SOLVER_LP_CLP if case.get("polytope")
                         else hpp.SolverLP.SOLVER_LP_QPOASES)
    P, N = np.array(case["positions"], dtype=float), np.array(case["normals"], dtype=float)
    algorithm = getattr(hpp.EquilibriumAlgorithm, case["algorithm"])
    if not eq.setNewContacts(P, N, float(case["mu"]), algorithm):
        out.append({"ok": False, "error": "setNewContacts failed (cdd)"})
        continue
    row = {"ok": True}
    if "com" in case:
        status, value = eq.computeEquilibriumRobustness(np.array(case["com"], dtype=float))
        row.update(status=str(status), robustness=float(value))
    if case.get("polytope"):
        H, h = eq.getPolytopeInequalities()
        row.update(H=np.asarray(H).tolist(), h=np.asarray(h).reshape(-1).tolist())
    out.append(row)
json.dump(out, sys.stdout)
"""


def _prefix() -> Path | None:
    if importlib.util.find_spec("hpp_centroidal_dynamics") is None:
        return None
    for root in map(Path, sys.path):
        candidate = root / "cmeel.prefix" / "lib"
        if candidate.is_dir() and any(candidate.glob("libhpp-centroidal-dynamics*")):
            return candidate
    return None


def available() -> str | None:
    """``None`` when hpp can run here, else why not."""
    if _prefix() is None:
        return ("hpp-centroidal-dynamics is not installed (the optional `peers` extra: "
                "pip install -e '.[peers]')")
    return None


def run(cases: list[dict[str, Any]], timeout: float = 300.0) -> list[dict[str, Any]]:
    """Each case: positions, normals (unit), mu, algorithm name, and mass and com for the
    robustness, ``polytope: true`` for the polytope inequalities H w <= h (the PP algorithm).

    Each answer: ``ok`` (False when cdd's double description failed), and ``status`` and
    ``robustness`` and/or ``H`` and ``h``.
    """
    prefix = _prefix()
    assert prefix is not None, available()
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = f"{prefix}:{env.get('LD_LIBRARY_PATH', '')}".rstrip(":")
    done = subprocess.run([sys.executable, "-c", SCRIPT], input=json.dumps(cases),
                          capture_output=True, text=True, env=env, timeout=timeout, check=True)
    return list(json.loads(done.stdout))
