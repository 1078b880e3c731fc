"""BoxMapDataModule: train / val / test streams of exploration crops from disjoint plan seed ranges.

Where the training stream stands is part of every checkpoint (:meth:`BoxMapDataModule.state_dict`): the id
of the last sample each global worker (DDP rank x DataLoader worker) delivered to a training step, and the
number of training batches. A run resumed from it (``ckpt_path=...``) continues each worker's stream right
after that sample (:meth:`boxmap.data.stream.ExplorationCrops.resume_after`), so the resumed run trains on
the very batches the uninterrupted run would have. A checkpoint without that state (or of another number of
workers) starts fresh episodes instead.
"""

from __future__ import annotations

import atexit
import multiprocessing
import signal
import sys
import warnings

import lightning.pytorch as pl
import torch
from torch.utils.data import DataLoader

from boxmap.data.selfpred import SelfPredictionCrops
from boxmap.data.shards import ShardDataset
from boxmap.data.stream import ExplorationCrops, collate
from boxmap.errors import BoxMapError
from boxmap.geometry.conventions import GAMMA_PX
from boxmap.world.plans import SPLITS, MixedSource, PlanSource, generator_of


def _room_count(n_rooms):
    """Rooms per generated plan as :class:`~boxmap.world.plans.PlanSource` takes them: an int, or a tuple
    ``(lo, hi)`` (a config's list)."""
    return n_rooms if isinstance(n_rooms, int) else tuple(int(v) for v in n_rooms)


class BoxMapDataModule(pl.LightningDataModule):
    """Args:
    batch_size, num_workers: of the loaders (workers shard the plans, see :mod:`boxmap.data.stream`).
    gamma_px: TSDF truncation of the targets.
    n_rooms: rooms per generated plan, an int or an inclusive ``[lo, hi]`` range.
    shards: a folder of pre-built shards (``data_pipeline.build``); not streamed then.
    plans: a folder of plan files to explore instead of generated plans; each split reads its own part
        of it (:func:`boxmap.world.plans.folder_split`).
    mix_plans: a folder whose train part is interleaved with the generated training plans, one of its
        plans after each generated one (:class:`~boxmap.world.plans.MixedSource`); validation and test
        stay generated (a folder's val part is measured by ``evaluate eval.plans_split=val``).
    mix_generated: ``{"generator": name, "n_rooms": [lo, hi]}`` (:data:`~boxmap.world.plans.GENERATORS`):
        plans of another generator interleaved with the training plans the same way (offices among homes;
        ``evaluate eval.generator=office eval.split=val`` measures their validation seeds).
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
        mix_plans: str | None = None,
        mix_generated: dict | None = None,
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
        self.n_rooms = _room_count(n_rooms)
        self.shards = shards
        self.plans = plans
        self.mix_plans = mix_plans
        self.mix_generated = None
        if mix_generated:  # a bad key or name fails when the module is built, not in a data worker
            unknown = sorted(set(mix_generated) - {"generator", "n_rooms"})
            if unknown:
                raise BoxMapError(f"unknown data.mix_generated keys {unknown} (known: generator, n_rooms)")
            generator = str(mix_generated.get("generator", "home"))
            generator_of(generator, "data.mix_generated.generator")
            self.mix_generated = {"generator": generator,
                                  "n_rooms": _room_count(mix_generated.get("n_rooms", self.n_rooms))}
        self.seed = int(seed)
        self.explore = dict(explore or {})
        self.labels = dict(labels or {})
        self.split_cfg = {"train": dict(train or {}), "val": dict(val or {}), "test": dict(test or {})}
        self.selfpred = dict(selfpred) if selfpred else None
        self._positions: dict[int, list[int]] = {}  # global worker -> last sample id it delivered
        self._batches = 0
        self._resume: dict | None = None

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
            source = PlanSource(n_plans=n_plans, folder=self.plans, split=split)
        else:
            source = PlanSource(n_plans=n_plans, seed_start=SPLITS[split][0], n_rooms=self.n_rooms)
            if self.mix_plans and split == "train":
                source = MixedSource(source, PlanSource(folder=self.mix_plans, split="train"))
            if self.mix_generated and split == "train":
                source = MixedSource(source, PlanSource(n_plans=n_plans, seed_start=SPLITS[split][0],
                                                        **self.mix_generated))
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
        if split == "train" and self.trainer is not None:
            self._continue(ds)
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
            worker_init_fn=_leave_signals_to_trainer if workers > 0 else None,
        )

    def n_shards(self) -> int:
        """Global workers of the training stream: DDP ranks x DataLoader workers."""
        world = self.trainer.world_size if self.trainer is not None else 1
        return int(world) * max(self.num_workers, 1)

    def _continue(self, ds) -> None:
        """Set the training stream ``ds`` to go on where the restored checkpoint stood, or (no state in the
        checkpoint) to draw fresh episodes at the global step."""
        state = self._resume
        if state and hasattr(ds, "resume_after") and int(state["n_shards"]) == self.n_shards():
            ds.resume_after(dict(state["positions"]), rotate=int(state["batches"]) % max(self.num_workers, 1))
            return
        if state:
            warnings.warn(
                f"the checkpoint's stream had {state['n_shards']} workers, this run {self.n_shards()}: "
                "fresh episodes from here", UserWarning, stacklevel=2,
            )
        if hasattr(ds, "set_epoch"):
            ds.set_epoch(self.trainer.global_step)

    def on_before_batch_transfer(self, batch, dataloader_idx: int):
        """Note the last sample id of every training batch (a batch comes from one worker)."""
        if self.trainer is not None and self.trainer.training and isinstance(batch, dict) \
                and "sample_id" in batch:
            last = [int(v) for v in batch["sample_id"][-1]]
            self._positions[last[1] % self.n_shards()] = last
            self._batches += 1
        return batch

    def state_dict(self) -> dict:
        """``{"stream": {"n_shards", "batches", "positions": {global worker: [epoch, plan, start, i]}}}``,
        gathered over the DDP ranks (every rank calls it when a checkpoint is saved)."""
        if self.shards or self.trainer is None:
            return {}
        n = self.n_shards()
        local = torch.full((n, 4), -1, dtype=torch.int64)
        for g, p in self._positions.items():
            local[g] = torch.tensor(p)
        merged = local
        if self.trainer.world_size > 1:
            merged = self.trainer.strategy.all_gather(local).reshape(-1, n, 4).max(dim=0).values
        positions = {g: [int(v) for v in merged[g]] for g in range(n) if merged[g, 0] >= 0}
        return {"stream": {"n_shards": n, "batches": self._batches, "positions": positions}}

    def load_state_dict(self, state: dict) -> None:
        stream = (state or {}).get("stream")
        if stream:
            self._resume = stream
            rank, nw = (self.trainer.global_rank if self.trainer else 0), max(self.num_workers, 1)
            mine = {int(g): list(p) for g, p in stream["positions"].items()}
            self._positions = {g: p for g, p in mine.items() if g // nw == rank}  # this rank's workers
            self._batches = int(stream["batches"])

    def train_dataloader(self) -> DataLoader:
        return self._loader("train", self.num_workers)

    def val_dataloader(self) -> DataLoader:
        return self._loader("val", 0)  # a fixed set, produced in order

    def test_dataloader(self) -> DataLoader:
        return self._loader("test", 0)


def _leave_signals_to_trainer(_worker_id: int) -> None:
    """DataLoader workers ignore SIGINT and SIGTERM sent to the whole process group: the training process
    finishes its batch, saves a checkpoint and stops them (:mod:`boxmap.training.interrupts`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _kill_workers_left() -> None:
    """At exit, kill the daemon processes still running: DataLoader workers whose iterator was never shut
    down. multiprocessing's own exit hook would send them SIGTERM, which they ignore, then wait for ever."""
    workers = [p for p in multiprocessing.active_children() if p.daemon]
    if workers:
        signal.signal(signal.SIGCHLD, signal.SIG_DFL)  # torch's handler would report the kill as a failure
    for p in workers:
        p.kill()


atexit.register(_kill_workers_left)  # runs before multiprocessing's hook, registered when it was imported
