"""Robots, terrain and gaits: stances of walking vehicles, produced by forcedist itself.

>>> from forcedist.robots import load, make_terrain, walk
>>> robot = load("asv")
>>> samples = walk(robot, make_terrain("rough", seed=0), gait="wave", trajectory="paper")
"""

from forcedist.robots.asv import PAPER_LEGS
from forcedist.robots.catalog import robot_names
from forcedist.robots.gait import Gait, make_gait
from forcedist.robots.loader import load
from forcedist.robots.robot import Leg, Robot
from forcedist.robots.sample import EVENTS, StanceSample, write_walk
from forcedist.robots.terrain import Terrain, make_terrain
from forcedist.robots.trajectory import make_trajectory
from forcedist.robots.walk import Instant, walk, walk_instants, walk_scale

__all__ = [
    "EVENTS",
    "PAPER_LEGS",
    "Gait",
    "Instant",
    "Leg",
    "Robot",
    "StanceSample",
    "Terrain",
    "load",
    "make_gait",
    "make_terrain",
    "make_trajectory",
    "robot_names",
    "walk",
    "walk_instants",
    "walk_scale",
    "write_walk",
]
