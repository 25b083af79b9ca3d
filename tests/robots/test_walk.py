"""The ASV's 3-second walk over rough terrain (the paper's case) and a quadruped's walk."""

from __future__ import annotations

import numpy as np
import pytest

import forcedist
from forcedist.model.body import STANDARD_GRAVITY
from forcedist.robots import load, make_terrain, walk
from forcedist.robots.asv import load_asv
from forcedist.robots.trajectory import FOOT


@pytest.fixture(scope="module")
def rough():
    return make_terrain("rough", seed=0)


@pytest.fixture(scope="module")
def samples(asv, rough):
    return walk(asv, rough, gait="wave", trajectory="paper", duration=3.0, mu=0.4)


def test_samples_are_the_papers_instants(samples, asv) -> None:
    times = [s.time for s in samples]
    assert times == sorted(times) and times[0] == 0.0 and times[-1] <= 3.0
    assert len(samples) % 2 == 0
    for before, after in zip(samples[::2], samples[1::2], strict=True):
        assert before.time == after.time and before.leg == after.leg
        kind = before.event.split("-")[0]
        assert (before.event, after.event) == (f"{kind}-before", f"{kind}-after")
        gained = set(after.support) - set(before.support)
        lost = set(before.support) - set(after.support)
        assert (gained, lost) == (({before.leg}, set()) if kind == "touchdown"
                                  else (set(), {before.leg}))
        np.testing.assert_allclose(before.stance.wrench, after.stance.wrench)
    # two cycles of 1.5 s: every leg lifts off and touches down twice (+ L3 at t = 0 and 3 s)
    for leg in asv.feet:
        assert sum(1 for s in samples[::2] if s.leg == leg) in (4, 5)
    assert {len(s.support) for s in samples} == {4, 5}
    for s in samples:
        assert s.stance.names == list(s.support)
        assert [f for f in asv.feet if f in s.support] == list(s.support)  # robot order


def test_wrench_is_equation_1_of_the_cubic(samples, asv) -> None:
    """m (a + g z) with the cubic's acceleration computed here from the paper's numbers."""
    p, v, T = np.array([7.45, 2.7, 0.28]) * FOOT, np.array([3.18, 1.17, 0.26]) * FOOT, 3.0
    a2, a3 = (3 * p - v * T) / T**2, (v * T - 2 * p) / T**3
    for s in samples:
        t = s.time
        acc = 2 * a2 + 6 * a3 * t
        force = asv.mass * (acc + [0, 0, STANDARD_GRAVITY])
        np.testing.assert_allclose(s.stance.wrench[:3], force, rtol=1e-9, atol=1e-6)
        com = a2 * t**2 + a3 * t**3 + [0, 0, asv.height] + asv.com_offset
        np.testing.assert_allclose(s.stance.wrench[3:], np.cross(com, force), rtol=1e-9,
                                   atol=1e-6)
        np.testing.assert_allclose(s.load, np.linalg.norm(force))


def test_footholds_are_on_the_terrain_and_fixed_while_in_support(samples, rough) -> None:
    held: dict[str, np.ndarray] = {}
    for s in samples:
        st = s.stance
        np.testing.assert_allclose(st.positions[:, 2], rough.height(st.positions[:, 0],
                                                                    st.positions[:, 1]))
        np.testing.assert_allclose(st.normals, rough.normal(st.positions[:, 0],
                                                            st.positions[:, 1]))
        assert s.ik_error < 1e-5  # every foothold reached by the legs
        for name, pos in zip(st.names, st.positions, strict=True):
            if name in held and not (s.event == "touchdown-after" and s.leg == name):
                np.testing.assert_allclose(pos, held[name])
            held[name] = pos
        if s.event == "liftoff-after":
            held.pop(s.leg)
    tilts = [np.degrees(np.arccos(s.stance.normals[:, 2])).max() for s in samples]
    assert 10 < max(tilts) < 35  # rough enough to matter against atan(0.4) = 21.8 degrees


def test_every_stance_is_stable_and_solvable(samples, is_stable) -> None:
    for s in samples:
        assert s.stance.linear_constraints is not None
        assert is_stable(s.stance)
    methods = forcedist.method_names()
    for s in samples[::7]:
        for method in methods:
            options = {}
            if "reference" in forcedist.get_formulation(method).options:  # a required option
                options["reference"] = np.tile([0.0, 0.0, s.load / s.stance.n], (s.stance.n, 1))
            sol = forcedist.solve(s.stance, method, **options)
            assert sol.status == "optimal", (method, s.time, sol.status, sol.message)


def test_tight_torque_limits_make_stances_infeasible(rough, is_stable) -> None:
    weak = load_asv()
    weak.torque_limit[np.isfinite(weak.torque_limit)] = 3000.0  # N m: a quarter of the need
    for s in walk(weak, rough, duration=0.5):
        assert not is_stable(s.stance)
        free = forcedist.Stance(s.stance.contacts, body=s.stance.body, mu=s.stance.mu)
        assert is_stable(free)


def test_grid_samples_and_other_trajectories(asv) -> None:
    flat = make_terrain("flat")
    grid = [s for s in walk(asv, flat, grid_dt=0.5) if s.event == "grid"]
    assert [s.time for s in grid] == [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
    assert all(s.leg is None for s in grid)
    turn = walk(asv, flat, trajectory="turning", duration=2.0)
    last = turn[-1].stance.body
    assert last is not None and last.orientation[3] > 0  # yawed left
    assert all(s.ik_error < 1e-5 for s in turn)


@pytest.mark.parametrize(("name", "gait"), [("anymal", "crawl"), ("solo12", "wave"),
                                          ("go1", "crawl")])
def test_quadruped_walk_is_statically_stable(name, gait, is_stable) -> None:
    """The crawl with its sway: every stance of the scaled paper walk on flat ground is stable."""
    robot = load(name)
    samples = walk(robot, make_terrain("flat"), gait=gait, trajectory="paper")
    assert {len(s.support) for s in samples} == {3, 4}
    assert all(s.ik_error < 1e-5 for s in samples)
    assert all(is_stable(s.stance) for s in samples)
    # without the sway the centre of mass sits on a diagonal of the support: some are not
    still = walk(robot, make_terrain("flat"), gait=gait, trajectory="paper", sway=0.0)
    assert not all(is_stable(s.stance) for s in still)


def test_quadruped_on_scaled_rough_terrain(is_stable) -> None:
    robot = load("anymal")
    terrain = make_terrain("rough", seed=0)
    samples = walk(robot, terrain, gait="crawl")
    scale = round(robot.size / 1.9209, 4)
    small = terrain.scaled(scale)
    for s in samples:
        p = s.stance.positions
        np.testing.assert_allclose(p[:, 2], small.height(p[:, 0], p[:, 1]))
        assert s.ik_error < 1e-5
    assert np.mean([is_stable(s.stance) for s in samples]) > 0.9


def test_humanoid_double_support(is_stable) -> None:
    """Talos stands on both soles (4 corners each): a grid of 11 instants, all stable."""
    talos = load("talos")
    samples = walk(talos, make_terrain("rough", seed=1), gait="stand", trajectory="rest")
    assert [s.event for s in samples] == ["grid"] * 11
    np.testing.assert_allclose([s.time for s in samples], np.linspace(0, 3, 11))
    for s in samples:
        assert s.support == tuple(talos.feet) and s.stance.n == 8
        assert s.ik_error < 1e-5  # each sole lies in the terrain's tangent plane at its centre
        assert is_stable(s.stance)
        sole = s.stance.positions[:4]
        n = s.stance.normals[0]
        np.testing.assert_allclose((sole - sole.mean(axis=0)) @ n, 0.0, atol=1e-9)


def test_asv_climbs_steps_with_feet_on_the_treads(asv, is_stable) -> None:
    steps = make_terrain("steps", rise=0.3, run=1.5, start=1.0)
    samples = walk(asv, steps, duration=3.0)
    for s in samples:
        p = s.stance.positions
        u = (p[:, 0] - 1.0) / 1.5
        on_stairs = p[:, 0] > 1.0 - 1.5 / 8
        assert np.all(np.abs(u - np.round(u))[on_stairs] * 1.5 >= 1.5 / 8 - 1e-9)
        np.testing.assert_allclose(p[:, 2], steps.height(p[:, 0], p[:, 1]))
        np.testing.assert_allclose(s.stance.normals, np.tile([0, 0, 1.0], (s.stance.n, 1)))
        assert s.ik_error < 1e-5 and is_stable(s.stance)
    assert samples[-1].stance.positions[:, 2].max() >= 0.3  # the front feet are up a step


@pytest.mark.parametrize(("name", "trajectory", "terrain"), [
    ("anymal", "turning", "flat"), ("asv", "paper", "steps"), ("go1", "paper", "slope"),
])
def test_body_rates_are_derivatives_of_the_body_position(name, trajectory, terrain) -> None:
    """Velocity and acceleration of the body (trajectory + trend + sway in a turning frame)."""
    from forcedist.robots.gait import make_gait
    from forcedist.robots.trajectory import make_trajectory
    from forcedist.robots.walk import CRAWL_SWAY, _Walker

    robot = load(name)
    xy = robot.nominal_contacts[:, :2]
    gait = make_gait("wave", robot.feet, xy)
    sway = CRAWL_SWAY if len(robot.feet) == 4 else 0.0
    walker = _Walker(robot, make_terrain(terrain), gait,
                     make_trajectory(trajectory, scale=0.3), 0.4, False, False, sway)
    h = 1e-4
    for t in (0.3, 1.1, 2.2):
        b = walker.body(t)
        p_plus, p_minus = walker.body(t + h).position, walker.body(t - h).position
        np.testing.assert_allclose(b.velocity, (p_plus - p_minus) / (2 * h), atol=1e-6)
        acc = (p_plus - 2 * b.position + p_minus) / h**2
        np.testing.assert_allclose(b.acceleration, acc, atol=1e-4)


def test_variable_duty_factor_walk(asv, rough, is_stable) -> None:
    samples = walk(asv, rough, duty_factor="variable")
    assert {len(s.support) for s in samples} == {4, 5}
    for s in samples:
        assert s.ik_error < 1e-5 and is_stable(s.stance)
    with pytest.raises(forcedist.errors.InputError, match="variable"):
        walk(asv, rough, duty_factor="sometimes")


@pytest.mark.parametrize(("robot", "gait", "grid_dt"), [
    ("asv", "wave", None), ("asv", "wave", 0.25), ("solo12", "trot", None),
    ("asv", "stand", None)])
def test_walk_instants_are_the_walks_instants(robot: str, gait: str, grid_dt: float | None
                                              ) -> None:
    """The cheap schedule (no IK, no terrain) lists the instants walk() samples, in order."""
    from forcedist.robots import load, make_terrain, walk, walk_instants

    r = load(robot)
    samples = walk(r, make_terrain("rough", seed=3), gait=gait, duration=2.0, grid_dt=grid_dt)
    instants = walk_instants(r, gait=gait, duration=2.0, grid_dt=grid_dt)
    assert [(i.time, i.event, i.leg) for i in instants] == [
        (s.time, s.event, s.leg) for s in samples]
    assert [i.support for i in instants] == [s.support for s in samples]
