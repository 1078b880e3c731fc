"""A TorchRL environment of the exploration episode: the action is a goal cell, the reward minus the path.

:class:`ExplorationEnv` (``batch_size = []``) drives the dynamics of
:func:`boxmap.explore.episode.run_episode` (:class:`~boxmap.explore.episode.Episode`, the one place they
live): a measurement at the start and at every reached goal, A* on the accumulated map with the robot's
inflation.

* observation ``local_map`` ``float32 [2, 128, 128]``: the accumulated map and the latest scan cropped at
  the robot (free +1, occupied -1, unknown 0: the network's input layout); ``pose`` ``int64 [2]`` the robot
  cell ``(row, col)``;
* action ``action`` ``int64 [2]``: the goal cell (clipped to the plan's grid). The robot's own cell means
  "stop" (terminates the episode: how a strategy that has nothing left says so);
* reward ``[1]``: minus the number of steps (pixels) of the A* path followed; a goal that cannot be reached
  costs ``unreachable_penalty`` and the robot stays (no measurement);
* ``terminated`` when the policy stops or no frontier is left; ``truncated`` at ``max_updates``
  measurements, at ``max_actions`` actions, or when the path would pass ``max_steps`` (the robot stays).

The environment is stateful (the simulator lives in it), so it does not support ``reset(set_state=True)``;
its RNG is created in ``__init__`` and reseeded by ``set_seed``. Plans: one
:class:`~boxmap.world.raster.Raster` or a list of them, cycled through episode by episode.
:class:`StrategyPolicy` makes any strategy of :mod:`boxmap.explore.strategies` act as a policy of this
environment.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from boxmap.explore.episode import Decision, Episode, EpisodeState, ExploreConfig, hand_ground_truth
from boxmap.mapping.inputs import network_input
from boxmap.pathing import find_frontiers
from boxmap.world.grid import CROP_SIZE


class ExplorationEnv(EnvBase):
    """See the module docstring. ``max_size`` bounds the grid side (the pose and action specs)."""

    batch_locked = True

    def __init__(self, worlds, config: ExploreConfig | None = None, seed: int = 0, max_size: int = 512,
                 max_actions: int = 200, unreachable_penalty: float = 100.0, device: str = "cpu"):
        super().__init__(device=device, batch_size=torch.Size([]))
        self.worlds = list(worlds) if isinstance(worlds, (list, tuple)) else [worlds]
        for w in self.worlds:
            if max(w.occupancy.shape) > max_size:
                raise ValueError(f"a plan grid {w.occupancy.shape} exceeds max_size {max_size}")
        self.cfg = config or ExploreConfig()
        self.max_size = int(max_size)
        self.max_actions = int(max_actions)
        self.unreachable_penalty = float(unreachable_penalty)
        self.rng = np.random.default_rng(seed)
        self._episode = -1
        self.episode: Episode | None = None
        s = CROP_SIZE
        self.observation_spec = Composite(
            local_map=Bounded(low=-1.0, high=1.0, shape=(2, s, s), dtype=torch.float32, device=self.device),
            pose=Bounded(low=0, high=self.max_size - 1, shape=(2,), dtype=torch.int64, device=self.device),
            shape=(),
        )
        self.action_spec = Bounded(low=0, high=self.max_size - 1, shape=(2,), dtype=torch.int64,
                                   device=self.device)
        self.reward_spec = Unbounded(shape=(1,), dtype=torch.float32, device=self.device)
        self.done_spec = Composite(
            done=Categorical(2, shape=(1,), dtype=torch.bool, device=self.device),
            terminated=Categorical(2, shape=(1,), dtype=torch.bool, device=self.device),
            truncated=Categorical(2, shape=(1,), dtype=torch.bool, device=self.device),
            shape=(),
        )

    # --- internals -------------------------------------------------------------------------------------
    def _set_seed(self, seed: int | None) -> None:
        self.rng = np.random.default_rng(seed)

    @property
    def world(self):
        return self.worlds[self._episode % len(self.worlds)]

    @property
    def state(self) -> EpisodeState | None:
        return self.episode.state if self.episode is not None else None

    @property
    def robot(self):
        return self.episode.robot

    @property
    def gmap(self):
        return self.episode.map

    def _obs(self) -> dict:
        pose = self.episode.odometry.cell  # what the robot believes (its true cell without drift)
        x = network_input(self.gmap.grid, self.state.last_local, pose)
        return {
            "local_map": torch.as_tensor(x, dtype=torch.float32, device=self.device),
            "pose": torch.as_tensor(np.array(pose, dtype=np.int64), device=self.device),
        }

    def _done(self, terminated: bool, truncated: bool) -> dict:
        b = lambda v: torch.tensor([bool(v)], device=self.device)  # noqa: E731
        return {"done": b(terminated or truncated), "terminated": b(terminated), "truncated": b(truncated)}

    def _decision(self, action: torch.Tensor) -> Decision:
        """The action as a decision: the goal cell clipped to the grid; the robot's own cell is "stop"."""
        h, w = self.world.occupancy.shape
        a = action.detach().cpu().numpy().astype(np.int64).reshape(2)
        goal = (int(np.clip(a[0], 0, h - 1)), int(np.clip(a[1], 0, w - 1)))
        return Decision(None, "stop") if goal == self.episode.odometry.cell else Decision(goal)

    def _reward_and_flags(self, stop: str | None) -> tuple[float, bool, bool]:
        """``(reward, terminated, truncated)`` after :meth:`Episode.step` ended with ``stop``."""
        if stop == "unreachable":  # the robot stays: the policy may choose again
            reward, terminated = -self.unreachable_penalty, False
        elif stop in (None, "max_updates"):  # moved and measured
            reward, terminated = -float(self.episode.last_path.steps), not find_frontiers(self.gmap.grid)
        else:  # the policy's "stop", or "max_steps" (the robot stays)
            reward, terminated = 0.0, stop != "max_steps"
        capped = self.gmap.n_updates >= self.episode.config.max_updates or self.n_actions >= self.max_actions
        truncated = (not terminated) and (stop == "max_steps" or capped)
        return reward, terminated, truncated

    # --- EnvBase ---------------------------------------------------------------------------------------
    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        self._episode += 1
        self.episode = Episode(self.world, self.rng, self.cfg)
        self.n_actions = 0
        self.episode.reset()
        return TensorDict({**self._obs(), **self._done(False, False)}, batch_size=self.batch_size,
                          device=self.device)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        self.n_actions += 1
        stop = self.episode.step(self._decision(tensordict["action"]))
        reward, terminated, truncated = self._reward_and_flags(stop)
        return TensorDict(
            {**self._obs(), "reward": torch.tensor([reward], dtype=torch.float32, device=self.device),
             **self._done(terminated, truncated)},
            batch_size=self.batch_size, device=self.device,
        )

    # --- helpers ---------------------------------------------------------------------------------------
    @property
    def coverage(self) -> float:
        return self.episode.coverage

    @property
    def steps(self) -> int:
        return int(self.robot.steps)


class StrategyPolicy:
    """A strategy as a policy of :class:`ExplorationEnv`: reads the env's episode state, writes ``action``.

    The strategy is reset at each new episode of the env; when it has no goal left, the action is the
    robot's own cell (stop).
    """

    def __init__(self, env: ExplorationEnv, strategy, seed: int = 0):
        self.env = env
        self.strategy = strategy
        self.rng = np.random.default_rng(seed)
        self._episode = None
        self.last_decision = None

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        env = self.env
        if self._episode != env._episode:
            self.strategy.reset(env.world.spec, self.rng, env.episode.start)
            hand_ground_truth(self.strategy, env.world, lambda: env.episode.robot.cell)
            self._episode = env._episode
        d = self.strategy.decide(env.state)
        self.last_decision = d
        goal = d.goal if d.goal is not None else env.episode.odometry.cell
        td.set("action", torch.as_tensor(np.array(goal, dtype=np.int64), device=env.device))
        return td
