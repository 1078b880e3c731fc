"""The visible information gain: walls block, unknown cells do not, the radius holds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from boxmap.pathing import (
    GAINS,
    find_frontiers,
    frontier_rewards,
    information_gain,
    visible_gain,
    visible_mask,
)
from boxmap.pathing.visibility import fan_beams
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN


def open_unknown(h=41, w=41):
    """All unknown but the centre cell, which is free."""
    occ = np.full((h, w), UNKNOWN, np.uint8)
    occ[h // 2, w // 2] = FREE
    return occ


def centre_dist(shape, rc):
    rr, cc = np.mgrid[0 : shape[0], 0 : shape[1]]
    return np.hypot(rr - rc[0], cc - rc[1])


def test_unknown_cells_are_transparent_and_the_radius_holds():
    occ, rc, r = open_unknown(), (20, 20), 10.0
    seen = visible_mask(occ, rc, r)
    d = centre_dist(occ.shape, rc)
    assert seen[d <= r - 1].all()  # every cell well inside the radius: no unknown cell blocks
    assert not seen[d > r].any()
    assert visible_gain(occ, [rc], r)[0] == np.count_nonzero(seen) - 1  # all but the free centre cell
    # with nothing known but the centre, the disk count and the visible count agree
    assert visible_gain(occ, [rc], r)[0] == information_gain(occ, [rc], r)[0]


def test_a_wall_blocks_the_cells_behind_it():
    occ = open_unknown()
    occ[:, 24] = OCCUPIED  # a known wall 4 cells right of the point
    rc, r = (20, 20), 15.0
    seen = visible_mask(occ, rc, r)
    assert not seen[:, 25:].any()  # nothing behind the wall
    assert not seen[:, 24].any()  # the wall is no visible unknown cell (and not entered)
    assert seen[20, 21:24].all() and seen[20, 10:20].all()
    behind = np.count_nonzero((centre_dist(occ.shape, rc) <= r)[:, 25:])
    assert behind > 0
    assert information_gain(occ, [rc], r)[0] - visible_gain(occ, [rc], r)[0] >= behind
    # a door in the wall lets a cone through
    occ[20, 24] = FREE
    seen = visible_mask(occ, rc, r)
    assert seen[20, 25:30].all() and not seen[5, 30]


def test_gain_counts_only_unknown_cells_and_edges():
    occ = open_unknown()
    rc, r = (20, 20), 6.0
    base = visible_gain(occ, [rc], r)[0]
    occ[20, 21:24] = FREE  # known free cells are seen through but not counted
    assert visible_gain(occ, [rc], r)[0] == base - 3
    occ[3, 3] = OCCUPIED
    assert visible_gain(occ, [(3, 3), rc], r).tolist() == [0, base - 3]  # from a wall: nothing
    assert visible_gain(occ, np.zeros((0, 2), int), r).shape == (0,)
    # the grid's edge is a wall: a corner point sees a quarter disk
    corner = visible_gain(open_unknown(), [(0, 0)], 10.0)[0]
    assert 0.2 * math.pi * 100 < corner < 0.3 * math.pi * 121
    with pytest.raises(ValueError):
        visible_gain(occ, [(50, 3)], r)
    with pytest.raises(ValueError):
        visible_gain(occ, [rc], 0.0)
    assert fan_beams(64.0) >= 2 * math.pi * 64


def test_frontier_rewards_with_either_gain():
    occ = np.full((30, 30), UNKNOWN, np.uint8)
    occ[5:25, 5:12] = FREE
    occ[5:25, 12] = OCCUPIED  # the right side is walled, its frontier ...
    occ[4, 5:12] = OCCUPIED
    occ[12:18, 12] = FREE  # ... but for an opening
    fr = find_frontiers(occ, min_size=1)
    robot = (15, 8)
    for gain in GAINS:
        got = frontier_rewards(occ, fr, robot, lam=0.1, radius_px=10, gain=gain)
        count = (information_gain if gain == "disk" else visible_gain)(occ, [f.goal for f in fr], 10)
        want = [0.1 * g - math.dist(f.goal, robot) for f, g in zip(fr, count, strict=True)]
        np.testing.assert_allclose(got, want)
    goals = [f.goal for f in fr]
    assert (visible_gain(occ, goals, 10) <= information_gain(occ, goals, 10)).all()
    with pytest.raises(ValueError, match="gain"):
        frontier_rewards(occ, fr, robot, lam=0.1, gain="cone")
