"""Exploration metrics on hand-made maps."""

import numpy as np

from boxmap.explore.metrics import coverage, hamming, ssim, tsdf_ssim
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN


def gt():
    g = np.full((20, 30), OCCUPIED, np.uint8)
    g[5:15, 5:25] = FREE  # bbox of free space: rows 5..14, cols 5..24 (200 px)
    return g


def test_hamming_is_exact():
    g = gt()
    assert hamming(g, g) == 0.0
    m = g.copy()
    m[5:7, 5:10] = UNKNOWN  # 10 free pixels missed: unknown counts as not free
    m[0:3, 0:3] = FREE  # outside the free bounding box: not counted
    assert hamming(m, g) == 10 / 200
    m[14, 24] = OCCUPIED
    assert hamming(m, g) == 11 / 200


def test_ssim_of_identical_maps_is_one():
    g = gt()
    assert tsdf_ssim(g, g) == 1.0
    x = np.random.default_rng(0).uniform(-1, 1, (32, 32))
    assert np.isclose(ssim(x, x), 1.0)
    half = g.copy()
    half[5:15, 15:25] = UNKNOWN
    assert tsdf_ssim(half, g) < 0.95


def test_coverage_is_the_observed_room_share():
    g = gt()
    room_id = np.full(g.shape, -1, np.int16)
    room_id[5:15, 5:15] = 0
    room_id[5:15, 16:25] = 1
    acc = np.full(g.shape, UNKNOWN, np.uint8)
    acc[5:15, 5:15] = FREE
    assert coverage(acc, room_id) == 100 / 190
    acc[5:15, 16:25] = FREE
    assert coverage(acc, room_id) == 1.0
