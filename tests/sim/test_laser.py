"""Laser: exactness (no ray through walls), agreement with the plain-Python reference, maps, noise."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from boxmap.errors import PoseError
from boxmap.sim import CORNER_EPS, Laser, reference_scan
from boxmap.world.generate import generate
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN, crop_centered
from boxmap.world.raster import rasterize

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
DIAGONALS = [(1, 1), (1, -1), (-1, 1), (-1, -1)]


def room(h: int, w: int) -> np.ndarray:
    occ = np.full((h, w), FREE, dtype=np.uint8)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = OCCUPIED
    return occ


def add_chain(occ: np.ndarray, rng: np.random.Generator, length: int) -> None:
    """An 8-connected 1-px chain of occupied cells, mostly diagonal steps (the walls rays slip through)."""
    h, w = occ.shape
    r, c = int(rng.integers(0, h)), int(rng.integers(0, w))
    d = DIAGONALS[int(rng.integers(4))]
    for _ in range(length):
        occ[r, c] = OCCUPIED
        if rng.random() < 0.15:
            d = (
                DIAGONALS[int(rng.integers(4))]
                if rng.random() < 0.7
                else [(0, 1), (1, 0), (0, -1), (-1, 0)][int(rng.integers(4))]
            )
        r, c = r + d[0], c + d[1]
        if not (0 <= r < h and 0 <= c < w):
            break


@st.composite
def scenes(draw, max_side: int = 40):
    """(occupancy, pose (u, v)) with random occupied cells, diagonal chains, UNKNOWN specks, a free pose."""
    h = draw(st.integers(2, max_side))
    w = draw(st.integers(2, max_side))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    occ = room(h, w) if draw(st.booleans()) else np.full((h, w), FREE, dtype=np.uint8)
    density = draw(st.sampled_from([0.0, 0.03, 0.1, 0.25]))
    occ[rng.random((h, w)) < density] = OCCUPIED
    for _ in range(draw(st.integers(0, 4))):
        add_chain(occ, rng, int(rng.integers(2, 2 * max(h, w))))
    if draw(st.booleans()):
        occ[(rng.random((h, w)) < 0.05) & (occ == FREE)] = UNKNOWN
    free = np.argwhere(occ != OCCUPIED)
    if len(free) == 0:
        r, c = h // 2, w // 2
        occ[r, c] = FREE
    else:
        r, c = free[int(rng.integers(len(free)))]
    if draw(st.booleans()):
        pose = (c + 0.5, r + 0.5)
    else:
        pose = (c + float(rng.random()), r + float(rng.random()))
    return occ, pose


lasers = st.builds(
    Laser,
    beams=st.sampled_from([1, 7, 90, 360]),
    max_range=st.sampled_from([0.5, 2.0, 4.2, 9.0]),
    resolution=st.sampled_from([0.1, 0.14, 0.25]),
    fov=st.sampled_from([2 * math.pi, math.pi / 2]),
)


def in_grid(occ, rc):
    return (rc[:, 0] >= 0) & (rc[:, 0] < occ.shape[0]) & (rc[:, 1] >= 0) & (rc[:, 1] < occ.shape[1])


# --- properties on random grids ---------------------------------------------------------------------
@SETTINGS
@given(scenes(), lasers)
def test_never_through_walls_and_hits_on_walls(scene, laser):
    occ, pose = scene
    scan, world = laser.scan_world(occ, pose)
    # (a) FREE only where the ground truth is not occupied
    assert not np.any((world == FREE) & (occ == OCCUPIED))
    # OCCUPIED only where the ground truth is occupied
    assert not np.any((world == OCCUPIED) & (occ != OCCUPIED))
    # (b) every hit cell is a ground-truth wall, or outside the grid (boundary)
    hc = scan.hit_cells[scan.hits]
    inside = in_grid(occ, hc)
    assert np.all(occ[hc[inside, 0], hc[inside, 1]] == OCCUPIED)
    assert np.all(world[hc[inside, 0], hc[inside, 1]] == OCCUPIED)
    # (c) ranges in [0, max_range], max_range exactly where nothing was hit
    assert scan.ranges.dtype == np.float32 and scan.ranges.shape == (laser.beams,)
    assert np.all(scan.ranges >= 0) and np.all(scan.ranges <= np.float32(laser.max_range))
    assert np.all(scan.ranges[~scan.hits] == np.float32(laser.max_range))
    # the robot's own cell is known free
    assert world[int(pose[1]), int(pose[0])] == FREE


@SETTINGS
@given(scenes(), lasers)
def test_numba_equals_reference(scene, laser):
    occ, pose = scene
    scan, world = laser.scan_world(occ, pose)
    ref, ref_world = reference_scan(
        occ, pose, laser.beams, laser.max_range, laser.resolution, laser.fov, return_map=True
    )
    np.testing.assert_array_equal(scan.hits, ref.hits)
    np.testing.assert_allclose(scan.ranges, ref.ranges, rtol=0, atol=1e-6 * laser.max_range)
    np.testing.assert_array_equal(scan.hit_cells[scan.hits], ref.hit_cells[ref.hits])
    np.testing.assert_allclose(scan.angles, ref.angles, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(world, ref_world)
    plain = laser.scan(occ, pose)
    np.testing.assert_array_equal(plain.ranges, scan.ranges)


@SETTINGS
@given(scenes(max_side=150), st.sampled_from([9.0, 14.0]), st.sampled_from([16, 33, 128]))
def test_local_map_is_robot_centred_crop(scene, max_range, size):
    occ, pose = scene
    laser = Laser(beams=90, max_range=max_range)
    scan, local = laser.scan_map(occ, pose, size=size)
    _, world = laser.scan_world(occ, pose)
    assert local.shape == (size, size) and local.dtype == np.uint8
    robot_cell = (int(math.floor(pose[1])), int(math.floor(pose[0])))
    np.testing.assert_array_equal(local, crop_centered(world, robot_cell, size))
    assert local[size // 2, size // 2] == FREE


@SETTINGS
@given(st.integers(12, 40), st.integers(-6, 6), st.booleans(), st.integers(0, 2**32 - 1))
def test_full_diagonal_wall_separates(n, offset, anti, seed):
    """A 1-px diagonal wall across the whole grid: nothing behind it is ever seen, from any pose."""
    occ = np.full((n, n), FREE, dtype=np.uint8)
    r, c = np.indices((n, n))
    key = (r + c - (n - 1)) if anti else (r - c)
    occ[key == offset] = OCCUPIED
    rng = np.random.default_rng(seed)
    side = np.argwhere(key < offset)
    rr, cc = side[int(rng.integers(len(side)))]
    pose = (cc + 0.5, rr + 0.5) if rng.random() < 0.5 else (cc + rng.random(), rr + rng.random())
    scan, world = Laser(beams=360, max_range=20.0, resolution=0.14).scan_world(occ, pose)
    assert not np.any(world[key > offset] != UNKNOWN)
    ref = reference_scan(occ, pose, 360, 20.0, 0.14)
    np.testing.assert_array_equal(scan.hits, ref.hits)
    np.testing.assert_allclose(scan.ranges, ref.ranges, atol=2e-5)


# --- specific cases ---------------------------------------------------------------------------------
def test_exact_diagonal_ray_stops_at_diagonal_wall():
    # wall cells r + c == 15 (8-connected anti-diagonal chain); ray at 45 deg from the centre of (5, 5)
    # walks (6, 6), (7, 7) and passes exactly through the corner between wall cells (7, 8) and (8, 7).
    occ = np.full((20, 20), FREE, dtype=np.uint8)
    r, c = np.indices(occ.shape)
    occ[r + c == 15] = OCCUPIED
    laser = Laser(beams=8, max_range=20.0, resolution=1.0)
    scan, world = laser.scan_world(occ, (5.5, 5.5))
    assert scan.hits[1]
    assert scan.ranges[1] == pytest.approx(math.sqrt(2) * 2.5, abs=1e-5)
    assert tuple(scan.hit_cells[1]) in {(7, 8), (8, 7)}
    assert world[7, 8] == OCCUPIED and world[8, 7] == OCCUPIED
    assert world[7, 7] == FREE and world[8, 8] == UNKNOWN
    assert not np.any(world[r + c > 15] != UNKNOWN)
    # an off-centre pose on the same diagonal passes exactly through corners too
    s3, w3 = laser.scan_world(occ, (5.25, 5.25))
    assert s3.hits[1] and s3.ranges[1] == pytest.approx(math.sqrt(2) * 2.75, abs=1e-5)
    assert not np.any(w3[r + c > 15] != UNKNOWN)
    # and the same from the other side, the opposite diagonal direction
    scan2 = laser.scan(occ, (12.5, 12.5))
    assert scan2.hits[5] and scan2.ranges[5] == pytest.approx(math.sqrt(2) * 4.5, abs=1e-5)


def test_ranges_in_a_room():
    occ = room(10, 12)
    laser = Laser(beams=4, max_range=9.0, resolution=0.14)
    scan = laser.scan(occ, (5.5, 4.5))  # col 5, row 4
    # +u: wall column 11 entered at u = 11; +v: wall row 9 at v = 9; -u: u = 1; -v: v = 1
    np.testing.assert_allclose(scan.ranges, np.float32([5.5, 4.5, 4.5, 3.5]) * np.float32(0.14), rtol=1e-6)
    assert scan.hits.all()
    np.testing.assert_array_equal(scan.hit_cells, [[4, 11], [9, 5], [4, 0], [0, 5]])
    np.testing.assert_allclose(scan.angles, [0, math.pi / 2, math.pi, 3 * math.pi / 2], atol=1e-6)


def test_grid_boundary_is_a_wall_and_max_range():
    occ = np.full((10, 10), FREE, dtype=np.uint8)
    scan = Laser(beams=4, max_range=100.0, resolution=1.0).scan(occ, (2.5, 7.5))
    assert scan.hits.all()
    np.testing.assert_allclose(scan.ranges, [7.5, 2.5, 2.5, 7.5], rtol=1e-6)
    np.testing.assert_array_equal(scan.hit_cells, [[7, 10], [10, 2], [7, -1], [-1, 2]])
    # short range: nothing hit, ranges are max_range, free cells only within range
    laser = Laser(beams=360, max_range=2.0, resolution=1.0)
    scan, world = laser.scan_world(occ, (5.5, 5.5))
    assert not scan.hits.any() and np.all(scan.ranges == 2.0)
    r, c = np.nonzero(world == FREE)
    # a cell is entered below 2 px only if its nearest point is within 2 px of the pose
    near = np.hypot(np.clip(5.5, c, c + 1) - 5.5, np.clip(5.5, r, r + 1) - 5.5)
    assert np.all(near < 2.0) and np.all(world != OCCUPIED)


def test_corner_eps_and_defaults():
    laser = Laser()
    assert (laser.beams, laser.max_range, laser.fov, laser.noise_std, laser.resolution) == (
        360,
        9.0,
        2 * math.pi,
        0.0,
        0.14,
    )
    assert laser.range_px == pytest.approx(9.0 / 0.14)
    assert 0 < CORNER_EPS < 1e-6


def test_out_buffer_reuse():
    occ = room(30, 30)
    occ[10:20, 15] = OCCUPIED
    laser = Laser()
    buf = np.full((128, 128), 7, dtype=np.uint8)
    for pose in [(5.5, 5.5), (25.5, 20.5)]:
        _, fresh = laser.scan_map(occ, pose)
        _, again = laser.scan_map(occ, pose, out=buf)
        assert again is buf
        np.testing.assert_array_equal(fresh, buf)
    with pytest.raises(ValueError):
        laser.scan_map(occ, (5.5, 5.5), out=np.zeros((64, 64), np.uint8))


# --- noise ------------------------------------------------------------------------------------------
@SETTINGS
@given(scenes(), st.integers(0, 2**32 - 1))
def test_noise_deterministic_clipped_and_never_through_walls(scene, seed):
    occ, pose = scene
    laser = Laser(beams=90, max_range=4.0, noise_std=0.05)
    s1, m1 = laser.scan_world(occ, pose, rng=np.random.default_rng(seed))
    s2, m2 = laser.scan_world(occ, pose, rng=np.random.default_rng(seed))
    np.testing.assert_array_equal(s1.ranges, s2.ranges)
    np.testing.assert_array_equal(m1, m2)
    exact = Laser(beams=90, max_range=4.0).scan(occ, pose)
    np.testing.assert_array_equal(s1.hits, exact.hits)
    assert np.all(s1.ranges >= 0) and np.all(s1.ranges <= np.float32(4.0))
    np.testing.assert_array_equal(s1.ranges[~s1.hits], exact.ranges[~exact.hits])
    assert not np.any((m1 == FREE) & (occ == OCCUPIED))
    s3, m3 = laser.scan_map(occ, pose, rng=np.random.default_rng(seed))
    np.testing.assert_array_equal(s3.ranges, s1.ranges)
    np.testing.assert_array_equal(m3, crop_centered(m1, (int(pose[1]), int(pose[0]))))


def test_noise_changes_ranges_and_zero_noise_is_exact():
    occ = room(40, 40)
    pose = (20.5, 20.5)
    noisy = Laser(noise_std=0.1)
    a = noisy.scan(occ, pose, rng=np.random.default_rng(1))
    b = noisy.scan(occ, pose, rng=np.random.default_rng(2))
    exact = Laser().scan(occ, pose)
    assert not np.array_equal(a.ranges, b.ranges)
    assert (a.ranges - exact.ranges).std() == pytest.approx(0.1, rel=0.25)
    zero = Laser(noise_std=0.0).scan(occ, pose, rng=np.random.default_rng(1))
    np.testing.assert_array_equal(zero.ranges, exact.ranges)
    np.testing.assert_array_equal(exact.ranges, reference_scan(occ, pose).ranges)
    with pytest.raises(ValueError, match="rng"):
        noisy.scan(occ, pose)


def test_noise_under_half_a_cell_keeps_walls_on_the_walls():
    """Walls lie on cell boundaries: a small negative error must not draw the wall one cell into the room."""
    occ = rasterize(generate(3, 5)).occupancy
    pose = tuple(float(x) + 0.5 for x in np.argwhere(occ == FREE)[len(np.argwhere(occ == FREE)) // 2][::-1])
    exact = Laser().scan_world(occ, pose)[1]
    noisy = Laser(noise_std=0.02).scan_world(occ, pose, rng=np.random.default_rng(0))[1]  # 0.14 px
    walls = noisy == OCCUPIED
    assert (occ[walls] == OCCUPIED).mean() > 0.99  # the half-cell rule keeps the wall cell
    agree = (noisy == exact).mean()
    assert agree > 0.99
    big = Laser(noise_std=0.3).scan_world(occ, pose, rng=np.random.default_rng(0))[1]  # 2 px: it shows
    assert (occ[big == OCCUPIED] == FREE).any()


def test_the_robot_cell_is_never_a_wall_however_noisy():
    occ = room(20, 20)
    pose = (1.5, 10.5)  # in the cell next to the west wall: short readings end in the robot's cell
    laser = Laser(noise_std=0.3)  # 2 px
    for seed in range(20):
        m = laser.scan_world(occ, pose, rng=np.random.default_rng(seed))[1]
        assert m[10, 1] == FREE


# --- validation -------------------------------------------------------------------------------------
def test_pose_and_argument_validation():
    occ = room(10, 10)
    laser = Laser()
    for bad in [(-0.1, 5.0), (5.0, 10.0), (10.0, 5.0), (float("nan"), 5.0)]:
        with pytest.raises(PoseError):
            laser.scan(occ, bad)
    with pytest.raises(PoseError, match="wall"):
        laser.scan_map(occ, (0.5, 5.5))
    with pytest.raises(PoseError):
        reference_scan(occ, (0.5, 0.5))
    with pytest.raises(ValueError):
        laser.scan(occ.astype(bool), (5.5, 5.5))
    with pytest.raises(ValueError):
        laser.scan(np.zeros(5, np.uint8), (0.5, 0.5))
    for kw in [dict(beams=0), dict(max_range=-1.0), dict(fov=7.0), dict(noise_std=-0.1), dict(resolution=0)]:
        with pytest.raises(ValueError):
            Laser(**kw)
    # other integer dtypes are accepted
    s = laser.scan(occ.astype(np.int64), (5.5, 5.5))
    np.testing.assert_array_equal(s.ranges, laser.scan(occ, (5.5, 5.5)).ranges)
