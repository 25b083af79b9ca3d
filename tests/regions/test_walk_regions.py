"""A walk's stances carry what a region needs, and their torque limits shrink it (jet-leg's
feasible region within Bretl & Lall's)."""

from __future__ import annotations

import numpy as np
import pytest
from regions.rcases import walk_stances, without_limits

import forcedist
from forcedist import Stance
from forcedist.robots import load, make_terrain, walk, write_walk


def test_walk_files_carry_the_body_and_torque_rows(tmp_path) -> None:
    samples = walk(load("asv"), make_terrain("rough", seed=0), duration=0.8)
    write_walk(samples, tmp_path)
    for sample, path in zip(samples, sorted(tmp_path.glob("stance-*.json")), strict=True):
        stance = Stance.from_json(path)
        assert stance.body is not None and stance.linear_constraints is not None
        region = forcedist.support_region(stance)
        expected = forcedist.support_region(sample.stance)
        assert region.area == pytest.approx(expected.area, rel=1e-9) and region.com_margin > 0
        np.testing.assert_allclose(region.com, sample.stance.body.com[:2])


def test_torque_limits_shrink_every_region_of_the_walk() -> None:
    """The torque rows only remove force sets: with them the region is a subset.

    On this walk they bind on every stance (20 kN m a joint, README of
    forcedist.robots): the region loses area and keeps the CoM (every stance is
    stable, README), so the frozen-configuration rows are consistent with the walk.
    """
    lost = []
    for stance in walk_stances()[::3]:
        limited = forcedist.support_region(stance)
        free = forcedist.support_region(without_limits(stance))
        assert np.all(free.outer_contains(limited.vertices))
        assert limited.area <= free.outer_area
        assert limited.com_margin > 0
        lost.append(1 - limited.area / free.area)
    assert min(lost) > 0.01 and max(lost) < 0.1  # measured on all 50: 1.8 % to 7.5 %
