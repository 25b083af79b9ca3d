"""Formulations used only by the study-runner tests (imported as a spec plugin).

- ``study-fake-lp``: a real LP solved through the solver layer (minimise the
  largest world force component under the pyramid, nondimensional), so the
  test study has solver rows; sleeps ``STUDY_FAKES_DELAY`` seconds first and
  reports a nested timing in its extras (as the tie-break does).
- ``study-fake-warm``: the equilibrating forces, with the load of the previous
  solve in this process in ``extras["warm_from"]`` (forgotten by
  ``clear_cache``): a stand-in for a warm-starting back-end, whose answer
  depends on what ran before it; sleeps ``STUDY_FAKES_DELAY`` seconds too.
- ``study-fake-raise``: an optimiser whose "solver" raises an exception.
- ``study-fake-hang``: an optimiser that sleeps far past any test time limit.
- ``study-fake-crash``: an optimiser whose "solver" kills its own process
  (SIGKILL), as a native crash would.

And the column set ``study-fake-columns`` (an extra, spec-driven set of columns).
"""

from __future__ import annotations

import os
import signal
import time
from typing import Any

import cvxpy as cp
import numpy as np

from forcedist.formulations.base import Formulation, Result, register
from forcedist.formulations.equilibrating import equilibrating_forces
from forcedist.model.frames import foot_frames
from forcedist.model.friction import FrictionModel
from forcedist.model.grasp import grasp_matrix, shift_wrench
from forcedist.model.stance import Stance
from forcedist.solvers import solve_cvxpy
from forcedist.studies.columns import ColumnSet, register_columns


@register
class StudyFakeLP(Formulation):
    """Minimise the largest world force component (test LP)."""

    name = "study-fake-lp"
    problem_class = "LP"

    def solve(self, stance: Stance, friction: FrictionModel, solver: str | None,
              **options: Any) -> Result:
        time.sleep(float(os.environ.get("STUDY_FAKES_DELAY", "0")))
        scale, size = stance.load, stance.size
        G = grasp_matrix(stance.positions - stance.centroid)
        G[3:] /= size
        w = shift_wrench(stance.wrench, stance.centroid) / scale
        w[3:] /= size
        q = cp.Variable(3 * stance.n)
        t = cp.Variable()
        frames = foot_frames(stance.normals)
        cons = [G @ q == w, q <= t, -q <= t]
        mu_eff = stance.mus / np.sqrt(2.0)
        for i in range(stance.n):
            zeta = frames[i].T @ q[3 * i: 3 * i + 3]
            cons += [cp.abs(zeta[0]) <= mu_eff[i] * zeta[2],
                     cp.abs(zeta[1]) <= mu_eff[i] * zeta[2]]
        problem = cp.Problem(cp.Minimize(t), cons)
        outcome = solve_cvxpy(problem, solver, "LP")
        if outcome.status not in ("optimal", "inaccurate"):
            return Result(outcome.status, solver=outcome.solver)
        # A nested timing, as the tie-break reports its own: differs from run to run.
        extras = {"phase": {"name": "only", "solve_time_s": outcome.solve_time_s}}
        return Result(outcome.status, forces=np.asarray(q.value).reshape(-1, 3) * scale,
                      objective=float(t.value) * scale, solver=outcome.solver,
                      solve_time_s=outcome.solve_time_s, extras=extras)


@register
class StudyFakeWarm(Formulation):
    """Equilibrating forces, remembering the previous solve (test of solve history)."""

    name = "study-fake-warm"
    problem_class = "LP"

    def __init__(self) -> None:
        self.previous: float | None = None

    def clear_cache(self) -> None:
        self.previous = None

    def solve(self, stance: Stance, friction: FrictionModel, solver: str | None,
              **options: Any) -> Result:
        time.sleep(float(os.environ.get("STUDY_FAKES_DELAY", "0")))
        forces, _ = equilibrating_forces(stance)
        extras = {"warm_from": self.previous}
        self.previous = stance.load
        return Result("optimal", forces=forces, solver=solver, extras=extras)


class _Broken(Formulation):
    problem_class = "LP"

    def solve(self, stance: Stance, friction: FrictionModel, solver: str | None,
              **options: Any) -> Result:
        self.fail()
        return Result("error")

    def fail(self) -> None:
        raise NotImplementedError


@register
class StudyFakeRaise(_Broken):
    """A solver that raises."""

    name = "study-fake-raise"

    def fail(self) -> None:
        raise RuntimeError("fake back-end blew up")


@register
class StudyFakeHang(_Broken):
    """A solver that hangs."""

    name = "study-fake-hang"

    def fail(self) -> None:
        time.sleep(600)


@register
class StudyFakeCrash(_Broken):
    """A solver that crashes its process."""

    name = "study-fake-crash"

    def fail(self) -> None:
        os.kill(os.getpid(), signal.SIGKILL)


# ----- an extra column set (the spec's ``columns = ["study-fake-columns"]``) ----------
def _fake_columns(legs: Any) -> dict[str, str]:
    return {"fake.loaded": "int64", "fake.heaviest": "str", "fake.top_fz": "float64"}


def _fake_compute(stances: Any, solutions: Any, variant: Any) -> dict[str, Any]:
    """Contacts with a positive normal force, the heaviest leg's name, its fz."""
    loaded, heaviest, top = [], [], []
    for stance, forces in zip(stances, solutions.forces, strict=True):
        f = forces[: stance.n]
        fn = np.einsum("ij,ij->i", f, stance.normals)
        loaded.append(int((fn > 0).sum()))
        heaviest.append(stance.names[int(np.argmax(f[:, 2]))])
        top.append(float(f[:, 2].max()))
    return {"fake.loaded": np.array(loaded), "fake.heaviest": np.array(heaviest, dtype=object),
            "fake.top_fz": np.array(top)}


register_columns(ColumnSet("study-fake-columns", "test columns", _fake_columns, _fake_compute))
