"""Laser missed returns (``Laser.miss_prob``): a missed beam reports nothing and marks nothing."""

import numpy as np
import pytest

from boxmap.sim import Laser
from boxmap.world.grid import UNKNOWN


@pytest.fixture(scope="module")
def world(world_of):
    return world_of(1_000_001, 4)


def centre(world):
    r, c = np.argwhere(world.room_id >= 0)[len(np.argwhere(world.room_id >= 0)) // 2]
    return (c + 0.5, r + 0.5)


def test_missed_beams_mark_a_subset_of_the_full_scan(world):
    pose = centre(world)
    full_scan, full = Laser().scan_world(world.occupancy, pose)
    scan, local = Laser(miss_prob=0.3).scan_world(world.occupancy, pose, rng=np.random.default_rng(0))
    missed = ~scan.hits & full_scan.hits
    assert 0.2 < missed.mean() < 0.4
    assert (scan.ranges[missed] == Laser().max_range).all()
    assert (scan.ranges[scan.hits] == full_scan.ranges[scan.hits]).all()
    known = local != UNKNOWN
    assert (local[known] == full[known]).all() and known.sum() < (full != UNKNOWN).sum()


def test_missed_returns_are_seeded_and_off_by_default(world):
    pose = centre(world)
    a = Laser(miss_prob=0.2).scan_world(world.occupancy, pose, rng=np.random.default_rng(3))[1]
    b = Laser(miss_prob=0.2).scan_world(world.occupancy, pose, rng=np.random.default_rng(3))[1]
    assert (a == b).all()
    rng = np.random.default_rng(3)
    state = rng.bit_generator.state
    Laser().scan_world(world.occupancy, pose, rng=rng)
    assert rng.bit_generator.state == state
    with pytest.raises(ValueError):
        Laser(miss_prob=1.0)
