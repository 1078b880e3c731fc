"""GlobalMap update rule and free coverage."""

from __future__ import annotations

import numpy as np
import pytest

from boxmap.sim import GlobalMap, Laser, free_coverage
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN


def room(h, w):
    occ = np.full((h, w), FREE, dtype=np.uint8)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = OCCUPIED
    return occ


def test_latest_observation_wins_and_unknown_keeps():
    g = GlobalMap((3, 4))
    assert g.grid.dtype == np.uint8 and not g.known_mask.any() and g.n_updates == 0
    assert g.memory_bytes == 12
    a = np.array([[1, 2, 0, 0], [0, 0, 0, 0], [2, 2, 2, 2]], np.uint8)
    b = np.array([[2, 1, 0, 1], [0, 0, 0, 0], [0, 0, 0, 0]], np.uint8)
    g.integrate(a)
    g.integrate(b)
    np.testing.assert_array_equal(g.grid, [[2, 1, 0, 1], [0, 0, 0, 0], [2, 2, 2, 2]])
    np.testing.assert_array_equal(g.known_mask, g.grid != UNKNOWN)
    assert g.n_updates == 2
    with pytest.raises(ValueError):
        g.integrate(np.zeros((4, 3), np.uint8))
    g.reset()
    assert not g.known_mask.any() and g.n_updates == 0


def test_integrate_crop_matches_world_integration():
    occ = room(60, 50)
    occ[30, 5:45] = OCCUPIED
    laser = Laser(max_range=4.0)  # 28.6 px: the whole scan fits a 64 px crop
    a, b = GlobalMap(occ.shape), GlobalMap(occ.shape)
    for pose in [(10.5, 10.5), (40.5, 50.5), (2.5, 57.5)]:
        _, world = laser.scan_world(occ, pose)
        _, local = laser.scan_map(occ, pose, size=64)
        a.integrate(world)
        b.integrate_crop(local, (int(pose[1]), int(pose[0])))
    np.testing.assert_array_equal(a.grid, b.grid)
    assert not np.any((a.grid == FREE) & (occ == OCCUPIED))


def test_free_coverage():
    gt = room(6, 6)  # 16 free cells
    g = GlobalMap(gt.shape)
    assert free_coverage(g.grid, gt) == 0.0
    m = np.zeros_like(gt)
    m[1:3, 1:5] = FREE  # 8 of them
    m[0, :] = FREE  # known free, but a wall in the ground truth: not counted
    g.integrate(m)
    assert free_coverage(g.grid, gt) == pytest.approx(0.5)
    g.integrate(np.where(gt == FREE, FREE, UNKNOWN).astype(np.uint8))
    assert free_coverage(g.grid, gt) == 1.0
    assert free_coverage(np.zeros((2, 2), np.uint8), np.full((2, 2), OCCUPIED, np.uint8)) == 1.0
    with pytest.raises(ValueError):
        free_coverage(np.zeros((2, 2), np.uint8), gt)
