"""Robot: pose validation, 8-connected moves, step and distance counting."""

from __future__ import annotations

import math

import numpy as np
import pytest

from boxmap.errors import PoseError
from boxmap.sim import Robot
from boxmap.world.grid import FREE, OCCUPIED


def room(h, w):
    occ = np.full((h, w), FREE, dtype=np.uint8)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = OCCUPIED
    return occ


def test_rejects_bad_poses():
    occ = room(8, 10)
    for cell in [(-1, 3), (8, 3), (3, 10), (3, -1)]:
        with pytest.raises(PoseError, match="outside"):
            Robot(occ, cell)
    with pytest.raises(PoseError, match="wall"):
        Robot(occ, (0, 4))
    with pytest.raises(ValueError):
        Robot(occ, (1.5, 2))
    r = Robot(occ, (2, 3))
    assert r.cell == (2, 3) and r.uv == (3.5, 2.5) and r.steps == 0 and r.distance_m == 0.0
    with pytest.raises(PoseError):
        r.place((7, 7))
    assert r.cell == (2, 3)


def test_follow_counts_moves():
    occ = room(8, 10)
    r = Robot(occ, (1, 1), resolution=0.14)
    path = np.array([[1, 1], [1, 2], [2, 3], [3, 4], [3, 5]])  # 2 axis moves + 2 diagonal moves
    assert r.follow(path) == 4
    assert r.cell == (3, 5) and r.steps == 4
    assert r.distance_m == pytest.approx(0.14 * (2 + 2 * math.sqrt(2)))
    assert r.follow([[3, 5]]) == 0 and r.steps == 4
    r.follow(np.array([[3, 5], [4, 5]]))
    assert r.steps == 5 and r.cell == (4, 5)


def test_follow_rejects_bad_paths_atomically():
    occ = room(8, 10)
    occ[3, 4] = OCCUPIED
    r = Robot(occ, (2, 2))
    bad = [
        ([[2, 3], [2, 4]], ValueError),  # does not start at the robot
        ([[2, 2], [2, 4]], ValueError),  # jump of two cells
        ([[2, 2], [2, 2]], ValueError),  # not a move
        ([[2, 2], [2, 3], [3, 4]], PoseError),  # into a wall
        ([[2, 2], [1, 1], [0, 0]], PoseError),  # into the border
        ([[2, 2], [1, 2], [0, 2], [-1, 2]], PoseError),  # out of the map
        ([[2.5, 2], [2, 3]], ValueError),
        (np.zeros((0, 2), int), ValueError),
        (np.zeros((3,), int), ValueError),
    ]
    for path, err in bad:
        with pytest.raises(err):
            r.follow(np.asarray(path))
        assert r.cell == (2, 2) and r.steps == 0 and r.distance_m == 0.0


def test_no_squeezing_through_a_diagonal_wall():
    occ = room(8, 8)
    occ[2, 3] = occ[3, 2] = OCCUPIED  # 1-px diagonal wall piece
    r = Robot(occ, (2, 2))
    with pytest.raises(PoseError, match="diagonal wall"):
        r.follow([[2, 2], [3, 3]])
    occ2 = room(8, 8)
    occ2[2, 3] = OCCUPIED  # one side blocked only: allowed (a planner's corner move)
    r2 = Robot(occ2, (2, 2))
    assert r2.follow([[2, 2], [3, 3]]) == 1
