"""Strategies are sealed from the ground truth: scrambling the plan's rooms and doors after their reset
(the occupancy stays: the simulator needs it) leaves every trajectory unchanged, with exact odometry and with
drift; the ground-truth strategies do see it (the scramble bites)."""

import copy

import numpy as np
import pytest

from boxmap.explore.episode import Episode, ExploreConfig, hand_ground_truth
from boxmap.explore.strategies import make_strategy
from boxmap.mapping.predictors import ModelPredictor, load_predictor

SEALED = ("greedy", "rh", "frontier", "frontier_nn", "hybrid")
CFG = ExploreConfig(max_updates=3)


@pytest.fixture(scope="module")
def world(world_of):
    return world_of(1_000_004, 3)


@pytest.fixture(scope="module")
def network():
    return ModelPredictor(load_predictor())


def scramble(world, rng: np.random.Generator) -> None:
    """Garbage in place of the rooms and doors of ``world`` (same shapes and types)."""
    h, w = world.occupancy.shape
    for boxes in (world.room_boxes, world.door_boxes):
        corners = rng.uniform(0, min(h, w), boxes.shape).reshape(-1, 2, 2)
        boxes[:] = np.sort(corners, axis=1).reshape(boxes.shape)
    world.room_id[:] = rng.integers(-1, 7, world.room_id.shape)
    world.room_box_room[:] = rng.integers(0, 7, world.room_box_room.shape)
    world.door_rooms[:] = rng.integers(0, 7, world.door_rooms.shape)


def trajectory(world, name: str, predictor, seed: int, cfg: ExploreConfig, scrambled: bool):
    """``(believed poses, goals, steps, stop)`` of one episode, the plan scrambled after the reset or not."""
    w = copy.deepcopy(world)
    rng = np.random.default_rng(seed)
    episode = Episode(w, rng, cfg)
    strategy = make_strategy(name, predictor=predictor)
    strategy.reset(w.spec, rng, episode.start)
    hand_ground_truth(strategy, w, lambda: episode.robot.cell)
    if scrambled:
        scramble(w, np.random.default_rng(seed + 1))
    stop = episode.reset()
    while stop is None:
        stop = episode.step(strategy.decide(episode.state))
    return episode.poses, episode.goals, episode.robot.steps, stop


CASES = [(s, 0.0) for s in SEALED] + [("greedy", 0.02), ("frontier", 0.02)]


@pytest.mark.parametrize("name, odom_noise", CASES)
def test_a_scrambled_plan_changes_nothing(world, network, name, odom_noise):
    cfg = ExploreConfig(max_updates=CFG.max_updates, odom_noise=odom_noise)
    plain = trajectory(world, name, network, 2, cfg, scrambled=False)
    assert plain[2] > 0
    assert trajectory(world, name, network, 2, cfg, scrambled=True) == plain


def test_the_scramble_bites_the_ground_truth_strategies(world):
    """The oracle and ``greedy_gt`` read the plan: the same scramble changes what they do."""
    for name in ("greedy_gt", "oracle"):
        assert trajectory(world, name, None, 2, CFG, scrambled=True) != \
            trajectory(world, name, None, 2, CFG, scrambled=False), name


def test_only_the_ground_truth_strategies_are_handed_the_plan(network):
    assert all(not getattr(make_strategy(s, predictor=network), "uses_ground_truth", False) for s in SEALED)
    assert all(make_strategy(s, predictor="oracle").uses_ground_truth
               for s in ("greedy_gt", "rh_gt", "oracle"))
