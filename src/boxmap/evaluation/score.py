"""``python -m boxmap.predict score``: room and door F1 of a model on held-out crops, raw and refined."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from boxmap.evaluation.held_out import held_out_crops
from boxmap.mapping.refine import measured_of_input, refine_prediction
from boxmap.model.weights import Predictor, weights_path_of
from boxmap.objectives.metrics import f1_scores, prediction_counts


def score(
    path: str | Path | None = None,
    split: str = "val",
    n_plans: int = 16,
    n_crops: int = 64,
    seed: int | None = None,
    n_rooms=None,
    labels: dict | None = None,
    threshold: float = 0.5,
    progress: bool = True,
    inputs: str = "pretrain",
    folder: str | None = None,
    generator: str = "home",
    views: int = 1,
) -> dict:
    """Room and door F1 @ IoU 0.5 of a model on held-out crops, as the network gives them and after
    :func:`boxmap.mapping.refine.refine_prediction` on the measured map.

    The crops are the validation set of training (frontier episodes on the split's first ``n_plans``
    generated plans, stream seed 1 for ``val`` and 2 for ``test``; ``n_rooms`` (None: the config's), the
    episodes' ``explore`` settings and the ``labels`` (None: the config's) of ``conf/data/stream.yaml``),
    so the numbers equal ``val/room_f1``, ``val/room_f1_refined`` ... of a training run. With
    ``inputs="exploration"`` channel 0 of every crop is the model's own graph rolled out along the episode
    (:data:`boxmap.evaluation.held_out.INPUTS`). With ``folder`` the crops come from the plan files of its
    ``split`` part instead (real plans: :func:`boxmap.world.plans.folder_split`); with ``generator``, plans of
    that generator (:data:`boxmap.world.plans.GENERATORS`). ``views``: each crop predicted in that many
    mirror images, the boxes fused (:mod:`boxmap.model.tta`), the exploration inputs' rollouts too.
    """
    ds = held_out_crops(split, n_plans, n_crops, seed, n_rooms, labels, inputs=inputs, weights=path,
                        folder=folder, generator=generator, views=views)
    predictor = Predictor.load(path, threshold=threshold, views=views)
    counts = {k: [0, 0, 0] for k in ("room", "door", "room_refined", "door_refined")}
    n = 0
    for s in tqdm(ds, total=n_crops, desc="score", unit="crop", disable=not progress, file=sys.stderr):
        pred = predictor.predict(s["input"])[0]
        target = {k: torch.from_numpy(np.asarray(s[k])) for k in ("room_boxes", "door_boxes")}
        refined = refine_prediction(pred, measured_of_input(s["input"]))
        for tag, p in (("", pred), ("_refined", refined)):
            c = prediction_counts([p], [target])
            for kind in ("room", "door"):
                counts[kind + tag] = [a + b for a, b in zip(counts[kind + tag], c[kind], strict=True)]
        n += 1
    out: dict = {"weights": str(weights_path_of(path)), "split": split, "inputs": inputs, "plans": n_plans,
                 "crops": n, "views": int(views)}
    for k, (tp, n_pred, n_gt) in counts.items():
        f = f1_scores(tp, n_pred, n_gt)
        out[k] = {"f1": round(f["f1"], 4), "precision": round(f["precision"], 4),
                  "recall": round(f["recall"], 4), "tp": tp, "predicted": n_pred, "ground_truth": n_gt}
    return out
