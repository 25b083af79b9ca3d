"""Run hpp-centroidal-dynamics on stances given as JSON on stdin (see ``peers.py``).

Input: a list of {"positions": (n, 3), "normals": (n, 3), "mu": float}.  Output
(last line of stdout): per case {"ok", "H", "h"} from ``getPolytopeInequalities``
after ``setNewContacts`` with the polytope projection algorithm (PP) and four
generators per contact (the paper's pyramid: hpp's generators lie on the cone,
at 45 degrees to tangents built from ŷ, as forcedist's foot frames are).
"""

import json
import sys

import hpp_centroidal_dynamics as hpp
import numpy as np


def main() -> None:
    cases = json.loads(sys.stdin.read())
    out = []
    for case in cases:
        eq = hpp.Equilibrium("forcedist", 1.0, 4, hpp.SolverLP.SOLVER_LP_CLP)
        ok = eq.setNewContacts(np.array(case["positions"], dtype=float),
                               np.array(case["normals"], dtype=float), float(case["mu"]),
                               hpp.EquilibriumAlgorithm.EQUILIBRIUM_ALGORITHM_PP)
        if not ok:
            out.append({"ok": False, "error": "setNewContacts failed (cdd)"})
            continue
        H, h = eq.getPolytopeInequalities()
        out.append({"ok": True, "H": np.asarray(H).tolist(),
                    "h": np.asarray(h).reshape(-1).tolist()})
    sys.stdout.write(json.dumps(out) + "\n")


if __name__ == "__main__":
    main()
