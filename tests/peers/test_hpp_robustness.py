"""forcedist's signed margin against hpp-centroidal-dynamics' equilibrium robustness.

hpp writes each contact force as F = sum_j b_j g_j over 4 unit generators
g_j = (mu e_j + n) / sqrt(1 + mu^2), e_j the tangent diagonals (its T1 = n x y_hat,
T2 = n x T1 are -x, -y of forcedist's foot frame, so the generators are the edges of
forcedist's pyramid), maximises b0 = min b_j and reports e_max = b0 |f0 x g_0| with
f0 = sum_j g_j, i.e. b0 * 4 mu / (1 + mu^2).

The distance of F to the facet through g_k, g_{k+1} is h (b_{k+2} + b_{k+3}), h the
distance of a generator to the opposite facet, h = 2 mu / (sqrt(2 + mu^2) sqrt(1 + mu^2)).
Over the decompositions of F the largest min b_j is (smallest facet distance) / (2 h), so
hpp's b0 is forcedist's margin_N / (2 h), and

    e_max = margin_N * sqrt((2 + mu^2) / (1 + mu^2)),

the factor the issue measured to 4e-6 on 6,000 stances.  Checked here on 1,000 random
stances (hpp in a subprocess, gravity 9.81 as hpp uses), stable and unstable: hpp's dual
LP (DLP) to 1e-6 relative (plus 1e-9 of the weight); its primal LP2 to 1e-5, qpOASES
stopping short on some unstable stances (measured: 3.7e-6 relative, 6e-5 N on 17 N,
where forcedist agrees with an independent HiGHS LP to 1e-12, test_margin.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from formulations.test_margin import random_stance
from peers import hpp

import forcedist

COUNT = 1000


def factor(mu: float) -> float:
    """hpp's robustness over forcedist's margin_N (pyramid, 4 generators)."""
    return float(np.sqrt((2 + mu**2) / (1 + mu**2)))


@pytest.mark.skipif(hpp.available() is not None, reason=str(hpp.available()))
@pytest.mark.parametrize(("algorithm", "rel"), [("EQUILIBRIUM_ALGORITHM_DLP", 1e-6),
                                              ("EQUILIBRIUM_ALGORITHM_LP2", 1e-5)])
def test_margin_times_factor_is_hpp_robustness(algorithm: str, rel: float) -> None:
    stances = [random_stance(seed) for seed in range(COUNT)]
    cases = []
    for s in stances:
        f = s.force
        mass = float(f[2] / 9.81)
        com = np.cross(f, s.moment) / float(f @ f)  # the point of the vertical axis at z=0
        com[2] = 0.0
        # the CoM's height does not matter for a vertical load: any point of its axis
        cases.append({"positions": s.positions.tolist(), "normals": s.normals.tolist(),
                      "mu": float(s.mus[0]), "mass": mass, "com": com.tolist(),
                      "generators": 4, "algorithm": algorithm})
    answers = hpp.run(cases)
    compared = 0
    for seed, (stance, answer) in enumerate(zip(stances, answers, strict=True)):
        if "OPTIMAL" not in answer["status"]:
            continue
        sol = forcedist.solve(stance, "feasibility", friction="pyramid")
        expected = sol.extras["margin_N"] * factor(float(stance.mus[0]))
        tol = rel * abs(expected) + 1e-9 * stance.load
        assert answer["robustness"] == pytest.approx(expected, abs=tol), (seed, answer)
        compared += 1
    assert compared >= 0.95 * COUNT
