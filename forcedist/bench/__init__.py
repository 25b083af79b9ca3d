"""``forcedist bench``: forcedist's timings as ratios to what it is built on.

- :mod:`forcedist.bench.solve`: each case through :func:`forcedist.solve` (the
  native default route), through cvxpy, and beside every back-end called directly
  on prebuilt matrices (the floor), :func:`forcedist.solve_many`, and the peer
  hpp-centroidal-dynamics where installed; the certificate's share of a solve;
  the batched closed forms against numpy's pinv;
- :mod:`forcedist.bench.growth`: from 4 to 64 contacts, and the crossover of the
  default LP route;
- :mod:`forcedist.bench.regions`: support regions (issue 12's targets).

Timings are interleaved (:mod:`forcedist.bench.timing`) and judged as ratios in
one run: the machine may be shared.
"""

from forcedist.bench.stances import asv_six, perturbed, quadruped, ring, standard_stances

__all__ = ["asv_six", "perturbed", "quadruped", "ring", "standard_stances"]
