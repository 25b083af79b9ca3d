"""Stances of the support-region tests: hand-made ones, a walk's, and a hypothesis strategy."""

from __future__ import annotations

import dataclasses
from functools import cache

import numpy as np
from hypothesis import strategies as st

from forcedist import Contact, LinearConstraints, RigidBody, Stance

G = 9.80665
SQUARE = np.array([[1.0, 1.0, 0.0], [-1.0, 1.0, 0.0], [-1.0, -1.0, 0.0], [1.0, -1.0, 0.0]])


def square(mu: float = 0.5, com: tuple[float, float, float] = (0.1, 0.2, 1.0),
           acceleration: tuple[float, float, float] = (0.0, 0.0, 0.0), mass: float = 10.0,
           linear_constraints: LinearConstraints | None = None,
           max_normal_force: float | None = None) -> Stance:
    """Four feet at (+-1, +-1, 0) on flat ground; contact 0 (at (1, 1)) may have a limit."""
    contacts = tuple(Contact(f"c{i}", p, [0.0, 0.0, 1.0], None,
                             max_normal_force if i == 0 else None)
                     for i, p in enumerate(SQUARE))
    body = RigidBody(mass=mass, com=np.array(com), inertia=np.diag([1.0, 2.0, 3.0]),
                     acceleration=np.array(acceleration))
    return Stance(contacts, body=body, mu=mu, linear_constraints=linear_constraints)


def with_com(stance: Stance, com: np.ndarray) -> Stance:
    """The same stance with the body's CoM moved (its motion kept)."""
    assert stance.body is not None
    body = dataclasses.replace(stance.body, com=np.asarray(com, dtype=float))
    return Stance(stance.contacts, body=body, mu=stance.mu,
                  linear_constraints=stance.linear_constraints)


def without_limits(stance: Stance) -> Stance:
    """The same stance without its linear constraints (torque rows)."""
    return Stance(stance.contacts, body=stance.body, mu=stance.mu)


def hexapod(seed: int = 0, n: int = 6, tilt: float = 0.2, rough: float = 0.15,
            mu: float = 0.5) -> Stance:
    """An ASV-sized stance on uneven ground with n feet down, a body accelerating and turning."""
    rng = np.random.default_rng(seed)
    xy = np.array([[1.5, 1.2], [0.0, 1.25], [-1.5, 1.2], [1.5, -1.2], [0.0, -1.25], [-1.5, -1.2]])
    xy = xy[:n] + rng.normal(0, 0.05, (n, 2))
    pos = np.column_stack([xy, rng.normal(0, rough, n)])
    normals = np.column_stack([rng.normal(0, tilt, (n, 2)), np.ones(n)])
    contacts = tuple(Contact(f"c{i}", p, q) for i, (p, q) in enumerate(zip(pos, normals,
                                                                           strict=True)))
    body = RigidBody(mass=3175.0, com=np.array([0.1, 0.05, 1.3]),
                     inertia=np.diag([700.0, 6000.0, 6300.0]),
                     angular_velocity=np.array([0.0, 0.0, 0.3]),
                     acceleration=np.array([0.6, -0.3, 0.4]),
                     angular_acceleration=np.array([0.1, 0.2, 0.5]))
    return Stance(contacts, body=body, mu=mu)


@cache
def walk_stances() -> tuple[Stance, ...]:
    """The ASV's default walk over rough terrain, seed 0 (torque limits as linear constraints)."""
    from forcedist.robots import load, make_terrain, walk

    return tuple(s.stance for s in walk(load("asv"), make_terrain("rough", seed=0)))


def random_stance(seed: int, n: int, static: bool = False, mu: float | None = None,
                  mass: float | None = None) -> Stance:
    """A random stance with a body: feet around it on uneven ground, tilted normals.

    ``static``: no motion (gravity alone), one mu and unit normals (hpp's setting).
    """
    rng = np.random.default_rng(seed)
    angles = 2 * np.pi * np.arange(n) / n + rng.uniform(-0.4, 0.4, n)
    radius = rng.uniform(0.4, 1.5, n)
    pos = np.column_stack([radius * np.cos(angles), radius * np.sin(angles),
                           rng.normal(0, 0.15, n)])
    normals = np.column_stack([rng.normal(0, 0.25, (n, 2)), np.ones(n)])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    mu = float(rng.uniform(0.3, 1.0)) if mu is None else mu
    mass = float(np.exp(rng.uniform(0.0, np.log(5000.0)))) if mass is None else mass
    com = np.array([*rng.normal(0, 0.2, 2), rng.uniform(0.3, 1.2)])
    inertia = mass * np.diag(rng.uniform(0.05, 0.3, 3))
    if static:
        body = RigidBody(mass=mass, com=com, inertia=inertia)
        mus: list[float | None] = [None] * n
    else:
        body = RigidBody(mass=mass, com=com, inertia=inertia,
                         angular_velocity=rng.normal(0, 0.3, 3),
                         acceleration=rng.normal(0, 1.0, 3),
                         angular_acceleration=rng.normal(0, 0.5, 3))
        mus = [float(m) for m in mu * rng.uniform(0.8, 1.2, n)]
    contacts = tuple(Contact(f"c{i}", p, q, m) for i, (p, q, m) in
                     enumerate(zip(pos, normals, mus, strict=True)))
    return Stance(contacts, body=body, mu=mu)


@st.composite
def body_stances(draw: st.DrawFn, min_contacts: int = 3, max_contacts: int = 8,
                 static: bool = False) -> Stance:
    """Hypothesis strategy over :func:`random_stance` (3 to 8 contacts by default)."""
    n = draw(st.integers(min_contacts, max_contacts))
    seed = draw(st.integers(0, 2**31 - 1))
    mu = draw(st.floats(0.3, 1.0))
    mass = draw(st.floats(1.0, 5000.0))
    return random_stance(seed, n, static, mu, mass)
