"""forcedist's verification of a force set, against the model's own separate computations.

:func:`forcedist.model.solution.verify` runs on every answer, so it takes one product
and, for a few contacts, Python floats.  Here it must give what
:func:`forcedist.model.metrics.compute_metrics`, :func:`~forcedist.model.metrics.residuals`
and :func:`~forcedist.model.solution.violations` (numpy, one quantity at a time)
give, for every friction model, on both sides of its 16-contact switch, with forces
inside and outside friction, limits and linear constraints.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import forcedist.kernel as kernel
from forcedist.model.friction import FrictionModel, get_friction
from forcedist.model.metrics import LOADED_FRACTION, compute_metrics, residuals
from forcedist.model.solution import SCALAR_CONTACTS, verify, violations
from forcedist.model.stance import Contact, LinearConstraints, Stance

FRICTIONS = ["pyramid", "cone", "polyhedral-8", "polyhedral-6-outer"]


def _stance(n: int, seed: int, limits: bool) -> tuple[Stance, np.ndarray]:
    rng = np.random.default_rng(seed)
    pos = rng.normal(0, 1.0, (n, 3))
    normals = np.column_stack([rng.normal(0, 0.3, (n, 2)), np.ones(n)])
    forces = rng.normal(0, 300.0, (n, 3)) + np.array([0.0, 0.0, 500.0])
    wrench = np.concatenate([forces.sum(axis=0) + rng.normal(0, 1.0, 3),
                             np.cross(pos, forces).sum(axis=0) + rng.normal(0, 1.0, 3)])
    contacts = tuple(Contact(f"c{i}", pos[i], normals[i], float(rng.uniform(0.3, 0.9)),
                             float(rng.uniform(400, 900)) if limits else None)
                     for i in range(n))
    lc = LinearConstraints(rng.normal(0, 1.0, (4, 3 * n)), rng.normal(0, 100.0, 4)) \
        if limits else None
    return Stance(contacts, wrench=wrench, linear_constraints=lc), forces


@pytest.mark.parametrize("friction", FRICTIONS)
@pytest.mark.parametrize("n", [3, 6, SCALAR_CONTACTS, SCALAR_CONTACTS + 1, 40])
@pytest.mark.parametrize("limits", [False, True])
def test_verify_matches_the_separate_computations(friction: str, n: int,
                                                  limits: bool) -> None:
    model = get_friction(friction)
    for seed in range(5):
        stance, forces = _stance(n, seed, limits)
        ok, viol, metrics = verify(stance, forces, model)
        expected = compute_metrics(stance, forces)
        for key, value in expected.items():
            if value is None:
                assert metrics[key] is None
            else:
                assert metrics[key] == pytest.approx(value, rel=1e-12, abs=1e-9), key
        force_res, moment_res = residuals(stance, forces)
        assert metrics["force_residual"] == pytest.approx(force_res, rel=1e-9, abs=1e-15)
        assert metrics["moment_residual"] == pytest.approx(moment_res, rel=1e-9, abs=1e-15)
        for key, value in violations(stance, forces, model).items():
            assert viol[key] == pytest.approx(value, rel=1e-12, abs=1e-9), key
        assert not ok  # the random residual of about 1 N is far above 1e-9 of the load


def test_a_balanced_force_set_inside_friction_is_verified() -> None:
    """Four feet carrying a 1,000 N load straight down: verified; tilt one force past its
    pyramid and the friction violation is the hand-worked distance beyond the facet."""
    pos = np.array([[1.0, 1.0, 0.0], [1.0, -1.0, 0.0], [-1.0, 1.0, 0.0], [-1.0, -1.0, 0.0]])
    contacts = tuple(Contact(f"c{i}", pos[i], np.array([0.0, 0.0, 1.0]), 0.5)
                     for i in range(4))
    stance = Stance(contacts, wrench=np.array([0.0, 0.0, 1000.0, 0.0, 0.0, 0.0]))
    forces = np.tile([0.0, 0.0, 250.0], (4, 1))
    ok, viol, _ = verify(stance, forces, get_friction("pyramid"))
    assert ok and viol["friction"] == 0.0
    forces[0] = [200.0, 0.0, 250.0]  # mu' = 0.5/sqrt(2): (200 - mu' 250)/sqrt(1 + mu'^2)
    forces[1] = [-200.0, 0.0, 250.0]
    m = 0.5 / np.sqrt(2.0)
    ok, viol, _ = verify(stance, forces, get_friction("pyramid"))
    assert not ok and viol["friction"] == pytest.approx((200 - m * 250) / np.sqrt(1 + m * m))
    ok, viol, _ = verify(stance, forces, get_friction("cone"))
    assert viol["friction"] == pytest.approx((200 - 0.5 * 250) / np.sqrt(1.25))


def _straightforward(stance: Stance, forces: np.ndarray, friction: FrictionModel
                     ) -> tuple[bool, dict[str, float], dict[str, float | None]]:
    """verify's quantities one numpy formula at a time, from the same product."""
    F = forces
    scale = stance.load_scale
    v = stance.verification_matrix @ F.reshape(-1)
    r = v[:6] - stance.centroid_wrench
    zeta = v[6:].reshape(stance.n, 3)
    mags = np.linalg.norm(F, axis=1)
    fn, ft = zeta[:, 2], np.linalg.norm(zeta[:, :2], axis=1)
    loaded = fn > LOADED_FRACTION * scale
    force_res = float(np.linalg.norm(r[:3])) / scale
    moment_res = float(np.linalg.norm(r[3:])) / (scale * max(stance.size, 1e-12))
    metrics: dict[str, float | None] = {
        "max_force": float(mags.max()), "sum_force": math.fsum(mags.tolist()),
        "max_friction_ratio": float((ft[loaded] / fn[loaded]).max()) if loaded.any() else None,
        "min_normal_force": float(fn.min()),
        "force_residual": force_res, "moment_residual": moment_res,
    }
    lc = stance.linear_constraints
    viol = {
        "friction": float(friction.violation(zeta, stance.mus).max()),
        "normal_limits": max(0.0, float((fn - stance.max_normal_forces).max())),
        "linear_constraints": lc.violation(F) if lc is not None else 0.0,
    }
    ok = force_res <= 1e-6 and moment_res <= 1e-6 and max(viol.values()) <= 1e-6 * scale
    return ok, viol, metrics


@pytest.fixture(params=["kernel", "numpy"])
def checks(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """verify through the compiled kernel, then through numpy (the kernel switched off)."""
    if request.param == "kernel":
        if os.environ.get(kernel.ENVIRONMENT, "1").strip() == "0":
            pytest.skip(f"{kernel.ENVIRONMENT}=0: the numpy checks were asked for")
        assert kernel.compiled is not None, "forcedist._kernel is not built"
    else:
        monkeypatch.setattr(kernel, "compiled", None)
    return str(request.param)


# the fixture's switch holds for the whole test, every example alike
@settings(derandomize=True, deadline=None, max_examples=300,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(n=st.integers(2, SCALAR_CONTACTS + 8), seed=st.integers(0, 2**32 - 1),
       limits=st.booleans(), balanced=st.booleans(), friction=st.sampled_from(FRICTIONS))
def test_verify_matches_the_straightforward_formulas(checks: str, n: int, seed: int,
                                                     limits: bool, balanced: bool,
                                                     friction: str) -> None:
    """Both paths (the compiled kernel, numpy on both sides of its switch to Python
    floats), forces inside and outside friction: the metrics to 1e-14 relative, the
    residuals also to 1e-15 of the load (a residual is a difference that cancels: the
    kernel sums it in compensated arithmetic, the reference in BLAS's order), the
    violations to 1e-14 relative or 1e-14 of the load (a violation near zero cancels
    too), the verdict alike."""
    stance, forces = _stance(n, seed, limits)
    rng = np.random.default_rng(seed)
    if rng.random() < 0.5:  # pressed along the normals, mostly inside friction
        forces = stance.normals * rng.uniform(0.0, 900.0, (n, 1)) + rng.normal(0, 20.0, (n, 3))
    if rng.random() < 0.2:
        forces[rng.integers(n)] = 0.0
    if balanced:
        stance = stance.with_wrench(np.concatenate(
            [forces.sum(axis=0), np.cross(stance.positions, forces).sum(axis=0)]))
    model = get_friction(friction)
    ok, viol, metrics = verify(stance, forces, model)
    ok_ref, viol_ref, metrics_ref = _straightforward(stance, forces, model)
    assert list(metrics) == list(metrics_ref) and list(viol) == list(viol_ref)
    for key, value in metrics_ref.items():
        assert (metrics[key] is None) == (value is None), key
        if value is not None:
            assert type(metrics[key]) is float
            floor = 1e-15 if key.endswith("_residual") else 0.0
            assert metrics[key] == pytest.approx(value, rel=1e-14, abs=floor), key
    for key, value in viol_ref.items():
        assert type(viol[key]) is float
        assert viol[key] == pytest.approx(value, rel=1e-14, abs=1e-14 * stance.load_scale), key
    assert ok == ok_ref
