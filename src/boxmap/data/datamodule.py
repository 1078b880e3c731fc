"""BoxMapDataModule: train / val / test streams of exploration crops from disjoint plan seed ranges."""

from __future__ import annotations

import sys

import lightning.pytorch as pl
from torch.utils.data import DataLoader

from boxmap.data.selfpred import SelfPredictionCrops
from boxmap.data.shards import ShardDataset
from boxmap.data.stream import ExplorationCrops, collate
from boxmap.geometry.conventions import GAMMA_PX
from boxmap.world.plans import SPLITS, PlanSource


class BoxMapDataModule(pl.LightningDataModule):
    """Args:
    batch_size, num_workers: of the loaders (workers shard the plans, see :mod:`boxmap.data.stream`).
    gamma_px: TSDF truncation of the targets.
    n_rooms: rooms per generated plan, an int or an inclusive ``[lo, hi]`` range.
    shards: a folder of pre-built shards (``data_pipeline.build``); not streamed then.
    plans: a folder of plan files to explore instead of generated plans (split by file order).
    seed: base of every random draw of the streams.
    explore: :class:`~boxmap.explore.episode.ExploreConfig` overrides for the data episodes.
    labels: :class:`~boxmap.data.crops.CropMaker` keywords choosing the label boxes (``min_observed``...).
    train, val, test: per split ``n_plans``, and ``starts_per_plan``, ``augment``, ``length``.
    selfpred: fine-tuning: ``{"weights_path": file the trainer refreshes, "fallback_weights": pretrained
        weights}``; channel 0 of every split is then the model's own previous prediction
        (:mod:`boxmap.data.selfpred`). ``None``: channel 0 is the accumulated occupancy (pre-training).
    """
    def __init__(
        self,
        batch_size: int = 16,
        num_workers: int = 1,
        gamma_px: float = GAMMA_PX,
        n_rooms=(3, 6),
        shards: str | None = None,
        plans: str | None = None,
        seed: int = 0,
        explore: dict | None = None,
        labels: dict | None = None,
        train: dict | None = None,
        val: dict | None = None,
        test: dict | None = None,
        selfpred: dict | None = None,
    ):
        super().__init__()
        self.batch_size = int(batch_size)
        self.num_workers = int(num_workers)
        self.gamma_px = float(gamma_px)
        self.n_rooms = n_rooms if isinstance(n_rooms, int) else tuple(int(v) for v in n_rooms)
        self.shards = shards
        self.plans = plans
        self.seed = int(seed)
        self.explore = dict(explore or {})
        self.labels = dict(labels or {})
        self.split_cfg = {"train": dict(train or {}), "val": dict(val or {}), "test": dict(test or {})}
        self.selfpred = dict(selfpred) if selfpred else None

    def dataset(self, split: str):
        cfg = dict(self.split_cfg[split])
        n_plans = int(cfg.pop("n_plans", 16))
        if self.shards:

            return ShardDataset(
                self.shards,
                split=split,
                length=cfg.get("length"),
                seed=self.seed,
                shuffle=split == "train",
                augment=bool(cfg.get("augment", False)),
                gamma_px=self.gamma_px,
            )
        if self.plans:
            source = PlanSource(n_plans=n_plans, folder=self.plans)
        else:
            source = PlanSource(n_plans=n_plans, seed_start=SPLITS[split][0], n_rooms=self.n_rooms)
        cls, extra = ExplorationCrops, {}
        if self.selfpred:

            cls, extra = SelfPredictionCrops, dict(self.selfpred)
        ds = cls(
            source,
            starts_per_plan=int(cfg.pop("starts_per_plan", 1)),
            gamma_px=self.gamma_px,
            length=cfg.pop("length", None),
            augment=bool(cfg.pop("augment", False)),
            seed=self.seed + {"train": 0, "val": 1, "test": 2}[split],
            explore=self.explore,
            labels=self.labels,
            **extra,
        )
        if cfg:
            raise ValueError(f"unknown data.{split} keys: {sorted(cfg)}")
        return ds

    def _loader(self, split: str, workers: int) -> DataLoader:
        ds = self.dataset(split)
        if split == "train" and self.trainer is not None and hasattr(ds, "set_epoch"):
            ds.set_epoch(self.trainer.global_step)  # a resumed run draws fresh episodes
        # fork where it is the platform's default: torchrl's import switches the global start method to
        # spawn, which would make every worker re-import torch
        ctx = "fork" if workers > 0 and sys.platform.startswith("linux") else None
        return DataLoader(
            ds,
            batch_size=self.batch_size,
            num_workers=workers,
            collate_fn=collate,
            persistent_workers=False,
            pin_memory=False,
            multiprocessing_context=ctx,
        )

    def train_dataloader(self) -> DataLoader:
        return self._loader("train", self.num_workers)

    def val_dataloader(self) -> DataLoader:
        return self._loader("val", 0)  # a fixed set, produced in order

    def test_dataloader(self) -> DataLoader:
        return self._loader("test", 0)
