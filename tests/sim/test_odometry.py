"""Odometry drift (:mod:`boxmap.sim.odometry`): exact at zero noise, seeded, the error grows with the distance
driven, and the scan and path transforms are the rigid motion the belief says."""

import math

import numpy as np
import pytest

from boxmap.explore.episode import ExploreConfig, run_episode
from boxmap.explore.strategies import make_strategy
from boxmap.sim import Laser, Odometry
from boxmap.sim.odometry import connect, rotation
from boxmap.world.grid import FREE, OCCUPIED

SHAPE = (2000, 2000)
RES = 0.14
STEPS = np.array([[1, 0], [0, 1], [1, 1], [-1, 1], [-1, 0], [0, -1], [-1, -1], [1, -1]])


def drive(odo: Odometry, rng: np.random.Generator, n: int, length: int = 30) -> None:
    """``n`` straight segments of ``length`` cells in random 8-neighbour directions (true motion)."""
    cell = np.array(odo.cell)
    for _ in range(n):
        step = STEPS[rng.integers(8)]
        path = cell + np.arange(length + 1)[:, None] * step
        dist = length * RES * (math.sqrt(2) if step.all() else 1.0)
        odo.moved(path, dist)
        cell = path[-1]
    odo.true_cell = tuple(cell)


def mean_error(noise: float, n: int, trials: int = 200) -> float:
    errs = []
    for seed in range(trials):
        odo = Odometry((1000, 1000), SHAPE, noise, RES, np.random.default_rng(seed))
        drive(odo, np.random.default_rng(10_000 + seed), n)
        errs.append(odo.error_px(odo.true_cell))
    return float(np.mean(errs))


def test_the_error_grows_with_the_distance_and_the_noise():
    short, long = mean_error(0.02, 2), mean_error(0.02, 16)
    assert long > 1.8 * short > 0  # a random walk: about sqrt(8) = 2.8 times
    assert mean_error(0.04, 8) > 1.6 * mean_error(0.02, 8)


def test_zero_noise_is_exact_and_draws_nothing():
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    odo = Odometry((1000, 1000), SHAPE, 0.0, RES, rng)
    drive(odo, np.random.default_rng(1), 10)
    assert odo.error_px(odo.true_cell) == 0.0 and odo.heading == 0.0 and odo.cell == odo.true_cell
    assert rng.bit_generator.state == state
    local = np.zeros((20, 20), np.uint8)
    planned = np.array([[3, 3], [4, 4]])
    assert odo.to_belief(local, (5, 5)) is local and (odo.true_path(planned, (9, 9)) == planned).all()


def test_the_scan_moves_with_the_belief():
    """A wall cell seen at offset d from the true cell lands at b + R(φ) d in the believed map."""
    odo = Odometry((50, 50), (100, 100), 0.01, RES, np.random.default_rng(0))
    odo.uv, odo.heading = np.array([57.5, 44.5]), 0.3
    local = np.zeros((100, 100), np.uint8)
    local[50, 50] = FREE
    local[50 + 10, 50 + 20] = OCCUPIED  # d = (du, dv) = (20, 10)
    out = odo.to_belief(local, (50, 50))
    want = odo.uv + rotation(0.3) @ np.array([20.0, 10.0])
    got = np.argwhere(out == OCCUPIED)
    assert len(got) == 1 and np.hypot(*(got[0][::-1] + 0.5 - want)) <= 1.0
    assert out[odo.cell] == FREE


def test_the_driven_path_is_the_plan_turned_and_connected():
    odo = Odometry((50, 50), (100, 100), 0.01, RES, np.random.default_rng(0))
    planned = np.array([[50, 50 + k] for k in range(30)])
    assert (odo.true_path(planned, (20, 20)) == planned - 30).all()  # no heading error: a translation
    odo.heading = 0.2
    path = odo.true_path(planned, (20, 20))
    assert (path[0] == (20, 20)).all() and (np.abs(np.diff(path, axis=0)).max(axis=1) == 1).all()
    end = path[-1] + 0.5 - np.array([20.5, 20.5])
    assert abs(math.atan2(end[0], end[1]) + 0.2) < 0.06  # rows grow with v: the plan turned by -φ
    assert len(connect(np.array([[0, 0], [0, 0], [3, 5]]))) == 6


def test_a_drifting_episode_is_seeded(world_of):
    world = world_of(1_000_002, 3)
    cfg = ExploreConfig(max_updates=5, odom_noise=0.03)

    def run(seed):
        r = run_episode(world, make_strategy("frontier"), seed=seed, config=cfg, keep_snapshots=False)
        return r.poses, r.steps, r.pose_errors_m

    a = run(4)
    assert a == run(4)
    assert a[2][0] == 0.0 and max(a[2]) > 0
    assert run(5) != a


def test_zero_drift_maps_from_the_true_pose(world_of):
    """``odom_noise=0`` (the default) runs what an episode without odometry ran: every believed pose is the
    true one and every integrated scan is the true-frame scan from it."""
    world = world_of(1_000_002, 3)
    laser = Laser(resolution=world.spec.resolution)
    seen = []
    res = run_episode(world, make_strategy("frontier"), seed=4, config=ExploreConfig(), keep_snapshots=False,
                      on_measurement=lambda prev, local, pose: seen.append((local.copy(), pose)))
    assert set(res.pose_errors_m) == {0.0} and len(seen) == res.updates > 1
    for local, pose in seen:
        assert (local == laser.scan_world(world.occupancy, (pose[1] + 0.5, pose[0] + 0.5))[1]).all()
    with pytest.raises(ValueError):
        Odometry((1, 1), (5, 5), -0.1, RES, None)
