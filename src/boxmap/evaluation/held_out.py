"""The held-out crops models are scored and pictured on: the validation (or test) set of training."""

from __future__ import annotations

from omegaconf import OmegaConf

from boxmap.configs import compose
from boxmap.data.selfpred import SelfPredictionCrops
from boxmap.data.stream import ExplorationCrops
from boxmap.world.apartment import APARTMENT_ROOMS
from boxmap.world.office import OFFICE_ROOMS
from boxmap.world.plans import PlanSource, split_start

STREAM_SEEDS = {"train": 0, "val": 1, "test": 2}
"""Stream seed of each split's crops (the training run's validation set uses 1)."""

INPUTS = ("pretrain", "exploration")
"""Which channel 0 the crops carry: the accumulated measurements (``pretrain``, the pre-training inputs) or
the rendering of the scored model's own previous graph along the episode (``exploration``, the inputs it
meets when it explores and that fine-tuning trains on: :mod:`boxmap.data.selfpred`)."""


def held_out_crops(split: str = "val", n_plans: int = 16, n_crops: int = 64, seed: int | None = None,
                   n_rooms=None, labels: dict | None = None, inputs: str = "pretrain",
                   weights=None, folder: str | None = None, generator: str = "home",
                   views: int = 1) -> ExplorationCrops:
    """Frontier-episode crops of the split's first ``n_plans`` generated plans (or, with ``folder``, of the
    first ``n_plans`` files of its ``split`` part: :func:`boxmap.world.plans.plan_files`), with the room
    counts, the episodes' ``explore`` settings and the label rule of ``conf/data/stream.yaml`` unless given;
    with ``inputs="exploration"`` channel 0 is the graph of ``weights`` rolled out along each episode (each
    crop predicted in ``views`` mirror images, :mod:`boxmap.model.tta`);
    ``generator="office"`` or ``"apartment"``: plans of that generator, of
    :data:`~boxmap.world.office.OFFICE_ROOMS` or :data:`~boxmap.world.apartment.APARTMENT_ROOMS` rooms
    unless ``n_rooms`` is given."""
    if inputs not in INPUTS:
        raise ValueError(f"inputs must be one of {INPUTS}, not {inputs!r}")
    data = OmegaConf.to_container(compose("config").data, resolve=True)
    start = split_start(split)
    seed = STREAM_SEEDS[split] if seed is None else int(seed)
    if n_rooms is None:
        n_rooms = {"office": OFFICE_ROOMS, "apartment": APARTMENT_ROOMS}.get(generator, data["n_rooms"])
    n_rooms = tuple(n_rooms)
    kind, extra = ExplorationCrops, {}
    if inputs == "exploration":
        kind, extra = SelfPredictionCrops, {"fallback_weights": None if weights is None else str(weights),
                                            "views": int(views)}
    if folder:
        source = PlanSource(n_plans=n_plans, folder=str(folder), split=split)
    else:
        source = PlanSource(n_plans=n_plans, seed_start=start, n_rooms=n_rooms, generator=generator)
    return kind(
        source,
        length=n_crops,
        seed=seed,
        explore=data["explore"],
        labels=data["labels"] if labels is None else labels,
        **extra,
    )
