"""A stream of training crops: frontier exploration from random starts on floorplans (paper §IV-D).

Each worker runs the frontier explorer on its share of the plans and yields one sample
(:mod:`boxmap.data.crops`) at every measurement. Plans come from a range of generator seeds or from a
folder of plan files; train, validation and test use disjoint seed ranges (see ``SPLITS``).

Sharding: plan ``k`` of the source (in order) goes to global worker ``k mod (world_size * num_workers)``
(global worker = rank * num_workers + worker id), so no two workers ever see the same plan. Every random
choice (start pose, augmentation) is drawn from ``(seed, epoch, plan index, start index)``, so a stream is
reproducible whatever the number of workers.

Resuming: every sample carries ``sample_id = (epoch, plan index, start index, sample index in the episode)``;
:meth:`ExplorationCrops.resume_after` takes the last id each global worker had delivered (kept by
:class:`~boxmap.data.datamodule.BoxMapDataModule` in the checkpoint) and continues each worker's stream
right after it: the interrupted episode is run again from its seed and its delivered samples are skipped.
``rotate`` turns the DataLoader's worker ids so that the worker whose batch came next before the
interruption delivers the first batch after it.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator

import numpy as np
import torch
from torch.utils.data import IterableDataset, get_worker_info

from boxmap.data.augment import random_dihedral
from boxmap.data.crops import CropMaker
from boxmap.errors import BoxMapError
from boxmap.explore.episode import ExploreConfig, run_episode
from boxmap.explore.strategies.frontier import FrontierStrategy
from boxmap.geometry.conventions import GAMMA_PX
from boxmap.world.plans import PlanSource
from boxmap.world.raster import rasterize

DATA_EXPLORER = {"lam": 0.05, "min_frontier": 3, "gain": "disk"}
"""The frontier explorer training crops come from (the settings the shipped model was trained on; the
evaluation's frontier baseline is tuned apart, ``conf/strategy/frontier.yaml``)."""


def data_explorer() -> FrontierStrategy:
    """The frontier explorer of the training crops and the fine-tuning rollouts (:data:`DATA_EXPLORER`)."""
    return FrontierStrategy(**DATA_EXPLORER)


def shard_index(rotate: int = 0) -> tuple[int, int]:
    """(global worker index, number of global workers) over DDP ranks and DataLoader workers; DataLoader
    worker ``w`` plays worker ``(w + rotate) mod num_workers`` of its rank."""
    info = get_worker_info()
    wid, nw = (info.id, info.num_workers) if info is not None else (0, 1)
    wid = (wid + int(rotate)) % nw
    rank, world = 0, 1
    if torch.distributed.is_available() and torch.distributed.is_initialized():
        rank, world = torch.distributed.get_rank(), torch.distributed.get_world_size()
    return rank * nw + wid, world * nw


def episode_samples(
    plan,
    plan_id: int,
    rng: np.random.Generator,
    gamma_px: float,
    explore: dict | None = None,
    labels: dict | None = None,
):
    """All samples of one frontier episode from a random start on ``plan`` (``labels``: CropMaker kwargs)."""
    world = rasterize(plan)
    maker = CropMaker(world, gamma_px=gamma_px, **(labels or {}))
    samples: list[dict] = []

    def grab(prev, local, pose):
        samples.append(maker.sample(prev, local, pose, plan_id))

    cfg = ExploreConfig(**(explore or {}))
    run_episode(
        world,
        data_explorer(),
        seed=int(rng.integers(2**31)),
        config=cfg,
        keep_snapshots=False,
        on_measurement=grab,
    )
    return samples


class ExplorationCrops(IterableDataset):
    """Streams samples of frontier episodes.

    Args:
        source: where the plans come from (:class:`PlanSource` or its kwargs).
        starts_per_plan: episodes per plan per epoch, each from its own random start.
        gamma_px: TSDF truncation of the ``tsdf`` targets.
        length: stop after this many samples (validation and test: a fixed set); ``None`` loops over the
            plans ``epochs`` times.
        epochs: passes over the plans when ``length`` is ``None``; ``None`` is forever (training).
        augment: random 90-degree rotations and flips.
        seed: base of every random draw.
        explore: :class:`~boxmap.explore.episode.ExploreConfig` overrides (e.g. ``max_updates``).
        labels: :class:`~boxmap.data.crops.CropMaker` keywords choosing which boxes are labels
            (``min_visible``, ``min_observed``, ``min_observed_door``).
    """
    def __init__(
        self,
        source: PlanSource | dict,
        starts_per_plan: int = 1,
        gamma_px: float = GAMMA_PX,
        length: int | None = None,
        epochs: int | None = None,
        augment: bool = False,
        seed: int = 0,
        explore: dict | None = None,
        labels: dict | None = None,
    ):
        super().__init__()
        self.source = PlanSource(**source) if isinstance(source, dict) else source
        self.starts_per_plan = int(starts_per_plan)
        self.gamma_px = float(gamma_px)
        self.length = length
        self.epochs = epochs
        self.augment = augment
        self.seed = int(seed)
        self.explore = dict(explore or {})
        self.labels = dict(labels or {})
        self.epoch = 0
        self.positions: dict[int, tuple[int, int, int, int]] = {}
        self.rotate = 0
        self._unreadable: set[int] = set()

    def episode(self, plan, k: int, rng: np.random.Generator) -> list[dict]:
        """The samples of one episode on plan ``k`` (subclasses change how they are made)."""
        return episode_samples(plan, k, rng, self.gamma_px, self.explore, self.labels)

    def _plan(self, k: int):
        """Plan ``k`` of the source; an unreadable plan file is skipped with a warning naming it (once)."""
        try:
            return self.source.get(k)
        except BoxMapError as e:
            if k not in self._unreadable:
                self._unreadable.add(k)
                warnings.warn(f"skipping plan {k}: {e}", UserWarning, stacklevel=2)
            return None

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def resume_after(self, positions: dict, rotate: int = 0) -> None:
        """Continue global worker ``g``'s stream after sample id ``positions[g]`` (workers not named start
        at the beginning of epoch :attr:`epoch`); ``rotate``: see :func:`shard_index`."""
        self.positions = {int(g): tuple(int(v) for v in p) for g, p in positions.items()}
        self.rotate = int(rotate)

    def __iter__(self) -> Iterator[dict]:
        me, n_shards = shard_index(self.rotate)
        limit = None
        if self.length is not None:  # a fixed set split over the shards
            limit = self.length // n_shards + (1 if me < self.length % n_shards else 0)
        last = self.positions.get(me, (self.epoch, -1, -1, -1))  # the last id delivered: go on after it
        produced, epoch = 0, last[0]
        while True:
            before = produced
            for k in range(me, len(self.source), n_shards):
                if (epoch, k) < last[:2]:
                    continue
                plan = self._plan(k)
                if plan is None:
                    continue
                for s in range(self.starts_per_plan):
                    if (epoch, k, s) < last[:3]:
                        continue
                    rng = np.random.default_rng([self.seed, epoch, k, s])
                    for i, sample in enumerate(self.episode(plan, k, rng)):
                        if self.augment:  # drawn for skipped samples too: the rng goes on as it did
                            sample = random_dihedral(sample, rng)
                        if (epoch, k, s, i) <= last:
                            continue
                        sample["sample_id"] = (epoch, k, s, i)
                        yield sample
                        produced += 1
                        if limit is not None and produced >= limit:
                            return
            resumed = epoch == last[0] and last[1] >= 0
            epoch += 1  # training loops forever; a fixed set larger than one pass goes around again
            if (produced == before and not resumed) or (
                self.length is None and self.epochs and epoch - self.epoch >= self.epochs
            ):
                return


def collate(samples: list[dict]) -> dict:
    """Stack the images; keep the boxes per sample (their counts differ). An optional ``measured``
    (``uint8 [S, S]`` occupancy crop, fine-tuning samples) is stacked too."""
    out = {
        "input": torch.from_numpy(np.stack([s["input"] for s in samples])),
        "tsdf": torch.from_numpy(np.stack([s["tsdf"] for s in samples])),
        "sdf": torch.from_numpy(np.stack([s["sdf"] for s in samples])),
        "pose": torch.from_numpy(np.stack([s["pose"] for s in samples])),
        "plan_id": torch.tensor([s["plan_id"] for s in samples], dtype=torch.int64),
    }
    if all("sample_id" in s for s in samples):  # (epoch, plan, start, index): where the stream stands
        out["sample_id"] = torch.tensor([s["sample_id"] for s in samples], dtype=torch.int64).reshape(-1, 4)
    if all("measured" in s for s in samples):  # fine-tuning: the measured map, channel 0 is predicted
        out["measured"] = torch.from_numpy(np.stack([s["measured"] for s in samples]))
    out["targets"] = [
        {
            k: torch.from_numpy(np.asarray(s[k]))
            for k in ("room_boxes", "room_ids", "door_boxes", "door_rooms")
        }
        for s in samples
    ]
    return out
