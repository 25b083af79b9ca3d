"""Walks: the stances of a robot following a body trajectory with a gait over terrain.

:func:`walk` samples the paper's instants, just before and just after every
lift-off and touch-down (section 7), plus an optional uniform time grid.  At
each instant:

- footholds: a leg touching down is placed at its nominal foot position (the
  standing posture, body frame) carried by the body pose at the middle of the
  coming support interval, moved off any edge (``terrain.foothold``: a
  staircase's risers) and dropped onto the terrain (``terrain.height``); it
  stays there until it lifts off.  A sole keeps the body's heading and lies in
  the terrain's tangent plane at its centre.
- legs: the supporting legs reach their footholds by inverse kinematics
  (``kinematics.inverse_kinematics``); the error is kept in the sample.
- load: the foundation's equation (1) (``forcedist.RigidBody``) with the
  robot's total mass and composite inertia, the body's CoM acceleration from
  the trajectory, and its angular velocity and acceleration (legs massless,
  as in the paper, section 2).
- contacts: the terrain's normals at the footholds, friction ``mu``; the joint
  torque limits of the supporting legs as ``linear_constraints``.

The body's height is the robot's standing height plus the trajectory's z plus
the terrain's ``trend`` under the body.
"""

from __future__ import annotations

import logging
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from forcedist.errors import InputError
from forcedist.model.body import RigidBody
from forcedist.model.stance import Contact, Stance
from forcedist.robots.gait import (
    DEFAULT_PERIOD,
    VARIABLE_STROKE,
    Gait,
    make_gait,
    variable_duty_factor,
)
from forcedist.robots.kinematics import inverse_kinematics, torque_constraints
from forcedist.robots.robot import Robot
from forcedist.robots.sample import StanceSample
from forcedist.robots.terrain import Terrain
from forcedist.robots.trajectory import BodyState, Trajectory, make_trajectory

log = logging.getLogger(__name__)

#: Size of the ASV (largest horizontal distance of a standing foot from the feet's centroid, m).
ASV_SIZE = float(np.hypot(1.5, 1.2))
#: Default sway gain of the crawl: the CoM moves 0.35 of the half-width (gain x sqrt 2).
CRAWL_SWAY = 0.25
#: A walk without events is sampled at this many intervals (11 instants).
STAND_SAMPLES = 10


def _tilt(n: NDArray[np.float64]) -> NDArray[np.float64]:
    """The smallest rotation taking +z to the unit vector n (Rodrigues' formula)."""
    axis = np.cross([0.0, 0.0, 1.0], n)
    s, c = float(np.linalg.norm(axis)), float(n[2])
    if s < 1e-12:
        return np.eye(3)
    k = axis / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * K @ K


def walk_scale(robot: Robot) -> float:
    """Default length scale of a robot's walk: its size over the ASV's, to 4 digits."""
    return round(robot.size / ASV_SIZE, 4)


class _Walker:
    """Footholds and stances of one walk (keeps the footholds of each support interval)."""

    def __init__(self, robot: Robot, terrain: Terrain, gait: Gait, trajectory: Trajectory,
                 mu: float, torque_limits: bool, leg_gravity: bool, sway: float) -> None:
        self.robot, self.terrain, self.gait, self.trajectory = robot, terrain, gait, trajectory
        self.xy = np.array([robot.nominal_contacts[[robot.feet.index(c) for c in leg.contacts]]
                            [:, :2].mean(axis=0) for leg in robot.legs])
        self.sway_gain = sway
        self.centre = np.append(self.xy.mean(axis=0) - robot.com_offset[:2], 0.0)
        self.mu, self.torque_limits, self.leg_gravity = mu, torque_limits, leg_gravity
        self._footholds: dict[tuple[str, float], tuple[NDArray[np.float64],
                                                       NDArray[np.float64]]] = {}

    def body(self, t: float, sway: bool = True) -> BodyState:
        """Body state: the trajectory, the terrain trend under it, and the gait's sway.

        The trend's rates are central differences; the sway is a body-frame offset,
        so its world rates include the frame's rotation (yaw only).
        """
        s = self.trajectory.state(t)
        h = 1e-4

        def level(tt: float) -> float:
            p = self.trajectory.state(tt).position
            return float(self.terrain.trend(p[0], p[1]))

        z0, zp, zm = level(t), level(t + h), level(t - h)
        lift = np.array([0.0, 0.0, self.robot.height + z0])
        dz = np.array([0.0, 0.0, (zp - zm) / (2 * h)])
        ddz = np.array([0.0, 0.0, (zp - 2 * z0 + zm) / h**2])
        pos, vel, acc = s.position + lift, s.velocity + dz, s.acceleration + ddz
        if sway and self.sway_gain:
            d, dd, ddd = (np.append(v, 0.0) for v in self.gait.sway(t, self.xy, self.sway_gain))
            d = d + self.centre  # and the CoM over the feet's centroid
            R = s.rotation
            omega, alpha = np.array([0, 0, s.yaw_rate]), np.array([0, 0, s.yaw_acceleration])
            r, rd, rdd = R @ d, R @ dd, R @ ddd
            pos = pos + r
            vel = vel + rd + np.cross(omega, r)
            acc = (acc + rdd + 2 * np.cross(omega, rd) + np.cross(alpha, r)
                   + np.cross(omega, np.cross(omega, r)))
        return BodyState(pos, vel, acc, s.yaw, s.yaw_rate, s.yaw_acceleration)

    def footholds(self, leg_name: str, t: float) -> tuple[NDArray[np.float64],
                                                          NDArray[np.float64]]:
        """World positions (k, 3) and normals (k, 3) of a leg's contacts in its interval at t."""
        touch, lift = self.gait.stance_interval(leg_name, t)
        key = (leg_name, round(touch, 9))
        if key in self._footholds:
            return self._footholds[key]
        mid = 0.0 if not np.isfinite(touch) else 0.5 * (touch + lift)
        body = self.body(mid, sway=False)  # footholds follow the trajectory, not the sway
        leg = self.robot.leg(leg_name)
        idx = [self.robot.feet.index(c) for c in leg.contacts]
        local = self.robot.nominal_contacts[idx]
        world = body.position + local @ body.rotation.T
        centre = world.mean(axis=0)
        n = self.terrain.normal(centre[0], centre[1])
        ground = float(self.terrain.height(centre[0], centre[1]))
        if len(idx) == 1:
            x, y = self.terrain.foothold(float(world[0, 0]), float(world[0, 1]))
            ground = float(self.terrain.height(x, y))
            n = self.terrain.normal(x, y)
            pos = np.array([[x, y, ground]])
        else:  # a sole: rigidly tilted from level into the tangent plane at its centre
            offsets = world - centre
            offsets[:, 2] = 0.0
            pos = np.array([centre[0], centre[1], ground]) + offsets @ _tilt(n).T
        result = (pos, np.tile(n, (len(idx), 1)))
        self._footholds[key] = result
        return result

    def sample(self, t: float, event: str, leg: str | None, legs: tuple[str, ...]
               ) -> StanceSample:
        robot = self.robot
        body = self.body(t)
        contacts, targets = [], {}
        for leg_name in robot.leg_names:
            if leg_name not in legs:
                continue
            pos, nor = self.footholds(leg_name, t)
            for c, p, n in zip(robot.leg(leg_name).contacts, pos, nor, strict=True):
                contacts.append(Contact(c, p, n))
                targets[c] = p
        if len(contacts) < 2:
            raise InputError(f"t = {t:.4g} s: {len(contacts)} contact(s) in support; "
                             "a stance needs at least two (raise the duty factor)")
        q = robot.configuration(body.position, body.quaternion)
        q, error = inverse_kinematics(robot, q, targets)
        support = tuple(c.name for c in contacts)
        rigid = RigidBody(
            mass=robot.mass, com=body.position + body.rotation @ robot.com_offset,
            inertia=robot.inertia, orientation=body.quaternion,
            angular_velocity=np.array([0.0, 0.0, body.yaw_rate]),
            acceleration=body.acceleration,
            angular_acceleration=np.array([0.0, 0.0, body.yaw_acceleration]),
        )
        rows = (torque_constraints(robot, q, support, gravity=self.leg_gravity)
                if self.torque_limits else None)
        stance = Stance(tuple(contacts), body=rigid, mu=self.mu, linear_constraints=rows)
        return StanceSample(float(t), event, leg, support, stance, stance.load, q, error)


def walk(robot: Robot, terrain: Terrain, gait: str = "wave", trajectory: str = "paper",
         duration: float = 3.0, mu: float = 0.4, grid_dt: float | None = None, *,
         duty_factor: float | str | None = None, period: float = DEFAULT_PERIOD,
         scale: float | None = None, torque_limits: bool = True, leg_gravity: bool = False,
         sway: float | None = None, scale_terrain: bool = True) -> list[StanceSample]:
    """The stances of a walk, sorted by time (see the module docstring).

    Parameters
    ----------
    robot, terrain
        From :func:`forcedist.robots.load` and :func:`forcedist.robots.make_terrain`.
    gait
        ``wave`` (default), ``crawl``, ``trot`` or ``stand`` (:mod:`forcedist.robots.gait`).
    trajectory
        ``paper`` (default), ``paper-quintic``, ``constant-velocity``, ``turning``, ``rest``.
    duration
        Length of the walk (s); samples lie in [0, duration].
    mu
        Friction coefficient of every contact.
    grid_dt
        Also sample every ``grid_dt`` seconds from 0 (event ``"grid"``).  A gait
        without lift-offs (``stand``) is sampled every ``duration / 10`` s when
        ``grid_dt`` is not given.
    duty_factor, period
        Of the gait (default duty factor per gait and leg count; period 1.5 s).
        ``duty_factor="variable"``: the paper's "variable duty factor", a constant
        stroke as the body accelerates (``gait.variable_duty_factor``).
    scale
        Length scale of the walk; default the robot's size over the ASV's (to 4
        digits; 1 for the ASV): the paper's trajectory and, with
        ``scale_terrain``, the terrain (``Terrain.scaled``) are scaled by it, so a
        quadruped makes the ASV's walk over the same terrain at its own size.
    scale_terrain
        Scale the terrain with the walk (default); ``False`` keeps it as given.
    torque_limits
        Add the supporting legs' joint-torque limits as ``linear_constraints``.
    leg_gravity
        Include the legs' own gravity in those torques (the paper neglects it).
    sway
        Gain of the body's sway away from the swinging legs (``Gait.sway``);
        default :data:`CRAWL_SWAY` for a four-legged wave (crawl), else 0.
    """
    if mu <= 0:
        raise InputError("walk: duration and mu must be positive")
    g, path, s = _gait_and_path(robot, gait, trajectory, duration, grid_dt, duty_factor,
                                period, scale)
    if scale_terrain and s != 1.0:
        terrain = terrain.scaled(s)
    if sway is None:
        sway = CRAWL_SWAY if gait in ("wave", "crawl") and len(robot.legs) == 4 else 0.0
    walker = _Walker(robot, terrain, g, path, mu,
                     torque_limits, leg_gravity, float(sway))
    return [walker.sample(i.time, i.event, i.leg, i.support)
            for i in _instants(g, duration, grid_dt)]


class Instant(NamedTuple):
    """A sampled instant of a walk, before any stance is built (:func:`walk_instants`)."""

    time: float
    event: str
    leg: str | None
    support: tuple[str, ...]


def walk_instants(robot: Robot, gait: str = "wave", trajectory: str = "paper",
                  duration: float = 3.0, grid_dt: float | None = None, *,
                  duty_factor: float | str | None = None, period: float = DEFAULT_PERIOD,
                  scale: float | None = None) -> list[Instant]:
    """The instants :func:`walk` samples, with the legs in support, without building stances.

    Cheap (no inverse kinematics, no terrain): the same times, events, legs and
    supports as :func:`walk` with the same arguments, in the same order.  The
    terrain does not enter: a walk's instants follow from its gait and trajectory.
    """
    g, _, _ = _gait_and_path(robot, gait, trajectory, duration, grid_dt, duty_factor,
                             period, scale)
    return _instants(g, duration, grid_dt)


def _gait_and_path(robot: Robot, gait: str, trajectory: str, duration: float,
                   grid_dt: float | None, duty_factor: float | str | None, period: float,
                   scale: float | None) -> tuple[Gait, Trajectory, float]:
    """The gait, the body trajectory and the length scale of a walk (arguments checked)."""
    if duration <= 0:
        raise InputError("walk: duration and mu must be positive")
    if grid_dt is not None and grid_dt <= 0:
        raise InputError(f"walk: grid_dt must be positive, got {grid_dt}")
    xy = np.array([robot.nominal_contacts[[robot.feet.index(c) for c in leg.contacts]][:, :2]
                   .mean(axis=0) for leg in robot.legs])
    s = walk_scale(robot) if scale is None else float(scale)
    path = make_trajectory(trajectory, scale=s)
    if duty_factor == "variable":
        beta, nominal = variable_duty_factor(
            lambda tt: float(np.linalg.norm(path.state(tt).velocity[:2])), len(robot.legs),
            period, VARIABLE_STROKE * s)
        g = make_gait(gait, robot.leg_names, xy, nominal, period, variable=beta)
    elif isinstance(duty_factor, str):
        raise InputError(f"duty factor must be a number or 'variable', got {duty_factor!r}")
    else:
        g = make_gait(gait, robot.leg_names, xy, duty_factor, period)
    return g, path, s


def _instants(g: Gait, duration: float, grid_dt: float | None) -> list[Instant]:
    """Just before and after every (merged) event, then the grid; sorted by time (stable)."""
    out: list[Instant] = []
    events = g.events(-1e-9, duration)  # events at t = 0 included
    state: tuple[str, ...] = ()
    i = 0
    while i < len(events):  # simultaneous events of one kind are merged
        t, kind, _ = events[i]
        j = i
        while j < len(events) and events[j][0] == t and events[j][1] == kind:
            j += 1
        legs = [e[2] for e in events[i:j]]
        if i == 0 or events[i - 1][0] != t:
            state = g.support(t - 1e-7 * g.period)
        before = state
        state = tuple(x for x in g.legs
                      if (x in before or x in legs) and not (kind == "liftoff" and x in legs))
        name = "+".join(legs)
        out.append(Instant(t, f"{kind}-before", name, before))
        out.append(Instant(t, f"{kind}-after", name, state))
        i = j
    if not events and grid_dt is None:  # a gait without events (stand): sample a grid
        grid_dt = duration / STAND_SAMPLES
    if grid_dt is not None:
        for k in range(int(np.floor(duration / grid_dt + 1e-9)) + 1):
            t = k * grid_dt
            out.append(Instant(t, "grid", None, g.support(t)))
    out.sort(key=lambda inst: inst.time)
    return out
