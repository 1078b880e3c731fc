"""The held-out crops models are scored and pictured on: the validation (or test) set of training."""

from __future__ import annotations

from omegaconf import OmegaConf

from boxmap.configs import compose
from boxmap.data.stream import ExplorationCrops
from boxmap.world.plans import PlanSource, split_start

STREAM_SEEDS = {"train": 0, "val": 1, "test": 2}
"""Stream seed of each split's crops (the training run's validation set uses 1)."""


def held_out_crops(split: str = "val", n_plans: int = 16, n_crops: int = 64, seed: int | None = None,
                   n_rooms=None, labels: dict | None = None) -> ExplorationCrops:
    """Frontier-episode crops of the split's first ``n_plans`` generated plans, with the room counts, the
    episodes' ``explore`` settings and the label rule of ``conf/data/stream.yaml`` unless given."""
    data = OmegaConf.to_container(compose("config").data, resolve=True)
    start = split_start(split)
    seed = STREAM_SEEDS[split] if seed is None else int(seed)
    n_rooms = tuple(data["n_rooms"] if n_rooms is None else n_rooms)
    return ExplorationCrops(
        PlanSource(n_plans=n_plans, seed_start=start, n_rooms=n_rooms),
        length=n_crops,
        seed=seed,
        explore=data["explore"],
        labels=data["labels"] if labels is None else labels,
    )
