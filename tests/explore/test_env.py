"""The TorchRL exploration environment."""

import torch
from torchrl.envs.utils import check_env_specs

from boxmap.explore.env import ExplorationEnv, StrategyPolicy
from boxmap.explore.episode import ExploreConfig, run_episode
from boxmap.explore.strategies import make_strategy
from boxmap.world.floorplan import Box, Floorplan, Room
from boxmap.world.generate import generate
from boxmap.world.raster import rasterize


def test_check_env_specs_and_strategy_policies():
    env = ExplorationEnv([rasterize(generate(3, 4)), rasterize(generate(4, 4))], seed=0, max_actions=20)
    check_env_specs(env, seed=0)
    td = env.reset(set_state=False)
    assert td["local_map"].shape == (2, 128, 128) and td["pose"].dtype == torch.int64
    for name in ("frontier", "greedy_gt"):
        env.set_seed(1)
        roll = env.rollout(50, StrategyPolicy(env, make_strategy(name)))
        assert bool(roll["next", "terminated"][-1])
        assert float(-roll["next", "reward"].sum()) == env.steps
        assert env.coverage > 0.9
    # an unreachable goal costs the penalty and moves nothing
    out = env.step(env.reset(set_state=False).set("action", torch.tensor([0, 0])))
    assert float(out["next", "reward"]) == -env.unreachable_penalty and env.robot.cell != (0, 0)


def test_env_and_run_episode_share_the_dynamics():
    """The env drives the same Episode as run_episode: same seed and strategy, same poses and steps."""
    world = rasterize(generate(3, 4))
    for name in ("frontier", "greedy_gt", "oracle"):
        env = ExplorationEnv(world, seed=0)
        env.set_seed(7)
        env.rollout(100, StrategyPolicy(env, make_strategy(name)))
        res = run_episode(world, make_strategy(name), seed=7, keep_snapshots=False)
        assert res.poses == env.episode.poses and res.steps == env.steps, name


def test_max_steps_truncates_without_moving():
    env = ExplorationEnv(rasterize(generate(3, 4)), seed=0, config=ExploreConfig(max_steps=30))
    env.set_seed(7)
    roll = env.rollout(100, StrategyPolicy(env, make_strategy("frontier")))
    assert bool(roll["next", "truncated"][-1]) and not bool(roll["next", "terminated"][-1])
    assert float(roll["next", "reward"][-1]) == 0.0 and env.steps <= 30


def test_truncation_follows_the_caps_scaled_to_the_world():
    """A hall of two homes' area gets twice the measurements before the env truncates (for_world)."""
    hall = rasterize(Floorplan((Room((Box(0.5, 0.5, 24.5, 24.5),)),)))
    env = ExplorationEnv(hall, seed=0, config=ExploreConfig(max_updates=2))
    env.set_seed(3)
    roll = env.rollout(100, StrategyPolicy(env, make_strategy("frontier")))
    cap = env.episode.config.max_updates
    assert cap > 2 * 2  # 576 m² of free area over a home's 282
    assert bool(roll["next", "truncated"][-1]) and env.gmap.n_updates == cap
