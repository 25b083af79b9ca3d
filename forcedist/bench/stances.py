"""The benchmark's stances: the ASV with six feet down, a quadruped, a walk stance, rings of n.

Each comes with :func:`perturbed` copies (feet moved about 2 % of the stance size,
normals tilted about 0.03 rad, the load changed about 5 %), so that a re-solve
never sees the same numbers twice.
"""

from __future__ import annotations

import json
from importlib import resources

import numpy as np

from forcedist.model.body import RigidBody
from forcedist.model.stance import Contact, Stance


def asv_six() -> Stance:
    """The ASV stance of ``data/asv-uneven.json`` (a body block) with its sixth foot (R2) down."""
    data = json.loads(resources.files("forcedist").joinpath("data/asv-uneven.json").read_text())
    data["contacts"].insert(2, {"name": "R2", "position": [0.03, -1.24, 0.05],
                                "normal": [0.06, 0.08, 0.994]})
    return Stance.from_dict(data)


def quadruped() -> Stance:
    """A 30 kg quadruped accelerating over uneven ground, four feet down (a body block)."""
    pos = np.array([[0.38, 0.21, 0.02], [0.4, -0.19, -0.03], [-0.39, 0.2, 0.01],
                    [-0.41, -0.2, 0.04]])
    normals = np.array([[0.05, -0.08, 1.0], [-0.1, 0.04, 1.0], [0.12, 0.02, 1.0],
                        [-0.03, 0.1, 1.0]])
    body = RigidBody(mass=30.0, com=np.array([0.02, 0.01, 0.35]),
                     inertia=np.diag([0.3, 1.0, 1.1]), acceleration=np.array([0.5, 0.2, 0.0]))
    contacts = tuple(Contact(f"c{i}", p, n) for i, (p, n) in enumerate(zip(pos, normals,
                                                                           strict=True)))
    return Stance(contacts, body=body, mu=0.6)


def asv_walk_four() -> Stance:
    """The first four-foot stance of the ASV's default walk (rough, seed 0), torque rows on."""
    from forcedist.robots import load, make_terrain, walk

    samples = walk(load("asv"), make_terrain("rough", seed=0), duration=0.6)
    return next(s.stance for s in samples if s.stance.n == 4)


def ring(n: int, seed: int = 0) -> Stance:
    """n feet on a rough ring under a 3 t body (stable, uneven): the growth benchmark's stance."""
    rng = np.random.default_rng(seed)
    angles = 2 * np.pi * np.arange(n) / n + rng.uniform(-0.2, 0.2, n)
    radius = rng.uniform(1.0, 1.6, n)
    pos = np.column_stack([radius * np.cos(angles), radius * np.sin(angles),
                           rng.normal(0, 0.08, n)])
    normals = np.column_stack([rng.normal(0, 0.15, (n, 2)), np.ones(n)])
    force = 3000.0 * np.array([0.3, -0.2, 9.81])
    com = np.array([*rng.normal(0, 0.1, 2), 1.2])
    return Stance.from_arrays(pos, normals, 0.6, np.concatenate([force, np.cross(com, force)]))


def standard_stances() -> dict[str, Stance]:
    """The six-contact ASV stance and the four-contact quadruped."""
    return {"asv-six": asv_six(), "quadruped": quadruped()}


def perturbed(stance: Stance, count: int, seed: int = 0) -> list[Stance]:
    """``count`` stances of the same structure (see the module docstring)."""
    rng = np.random.default_rng(seed)
    w = np.asarray(stance.wrench)
    out = []
    for _ in range(count):
        contacts = tuple(
            Contact(c.name, c.position + rng.normal(0, 0.02 * stance.size, 3),
                    c.unit_normal + rng.normal(0, 0.03, 3), c.mu, c.max_normal_force)
            for c in stance.contacts)
        wrench = w + rng.normal(0, 0.05, 6) * np.abs(w).max()
        out.append(Stance(contacts, wrench=wrench, mu=stance.mu,
                          linear_constraints=stance.linear_constraints))
    return out
