"""``python -m boxmap.evaluation.label_free``: which boxes the paper's label-free objective prefers.

On the validation crops of the training config, every room of each crop a label (so the boxes explain the
whole ground-truth TSDF), the unweighted paper terms (``l2``, ``wall``, ``door``, ``iou``, ``gate``) of:
the ground-truth rooms and doors; one box over each crop's free space; and any weights given. The total
is printed at the configured weights and at 1:1:1, one JSON line per set of boxes. When the box over the
free space costs less than the rooms, the objective's optimum is not the rooms.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence

import torch

from boxmap import cli
from boxmap.configs import compose
from boxmap.errors import BoxMapError
from boxmap.objectives.losses import PAPER_TERMS

__all__ = ["reference_outputs", "main"]


def reference_outputs(batch: dict, m: int) -> dict[str, dict[str, torch.Tensor]]:
    """Network-shaped outputs (``m`` queries, hard gates) of the ground-truth rooms and doors (doors on
    the pairs ``(0, k)``) and of one box over each crop's free space (``tsdf > 0``)."""
    b = batch["input"].shape[0]
    h, w = batch["tsdf"].shape[-2:]
    closed = -30.0
    rooms, rlog = torch.zeros(b, m, 4), torch.full((b, m), closed)
    dlog, dbox = torch.full((b, m, m), closed), torch.zeros(b, m, m, 4)
    one, olog = torch.zeros(b, m, 4), torch.full((b, m), closed)
    for i, t in enumerate(batch["targets"]):
        rb = t["room_boxes"][:m]
        rooms[i, : len(rb)], rlog[i, : len(rb)] = rb, -closed
        for k, d in enumerate(t["door_boxes"][: m - 1]):
            dlog[i, 0, k + 1] = dlog[i, k + 1, 0] = -closed
            dbox[i, 0, k + 1] = dbox[i, k + 1, 0] = d
        ys, xs = torch.nonzero(batch["tsdf"][i] > 0, as_tuple=True)
        if len(xs):
            one[i, 0] = torch.tensor([xs.min() / w, ys.min() / h, (xs.max() + 1) / w, (ys.max() + 1) / h])
            olog[i, 0] = -closed
    no_doors = {"door_logits": torch.full((b, m, m), closed), "door_boxes": torch.zeros(b, m, m, 4)}
    return {
        "ground-truth rooms and doors": {"pred_logits": rlog, "pred_boxes": rooms, "door_logits": dlog,
                                         "door_boxes": dbox},
        "one box over the free space": {"pred_logits": olog, "pred_boxes": one, **no_doors},
    }


def main(argv: Sequence[str] | None = None) -> int:
    import hydra

    from boxmap.model.weights import load_net
    from boxmap.training.module import BoxMapLitModule

    p = cli.parser("python -m boxmap.evaluation.label_free",
                   "The paper objective's terms of ground-truth boxes, one box over the free space and "
                   "given weights, on the validation crops (every room a label).")
    p.add_argument("weights", nargs="*", help="weights files or checkpoints to score beside them")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="overrides",
                   help="a training-config override, e.g. loss.weights.gate=1 (repeatable)")
    args = p.parse_args(argv)
    try:
        cfg = compose("config", ["loss=paper", "logger=none", "data.labels.min_observed=0",
                                 "data.labels.min_observed_door=0", *args.overrides])
    except Exception as e:  # noqa: BLE001 - Hydra raises several kinds for a bad override
        raise BoxMapError(f"conf/config.yaml: {cli.hydra_problem(e)}") from None
    dm = hydra.utils.instantiate(cfg.data)
    dm.setup("fit")
    crit = hydra.utils.instantiate(cfg.loss)
    crit.log_all = False
    nets = {w: load_net(w)[0].eval() for w in args.weights}
    m = int(cfg.model.net.num_queries)
    sums: dict[str, dict[str, float]] = {}
    n = 0
    with torch.no_grad():
        for batch in dm.val_dataloader():
            targets = BoxMapLitModule.targets_of(batch)
            outs = {**reference_outputs(batch, m), **{w: net(batch["input"]) for w, net in nets.items()}}
            for name, out in outs.items():
                terms = crit(out, targets)
                acc = sums.setdefault(name, dict.fromkeys(PAPER_TERMS, 0.0))
                for k in PAPER_TERMS:
                    acc[k] += float(terms[f"loss/{k}"])
            n += 1
    for name, acc in sums.items():
        mean = {k: v / n for k, v in acc.items()}
        row = {"boxes": name, **{k: round(v, 4) for k, v in mean.items()},
               "total": round(sum(crit.weights[k] * v for k, v in mean.items()), 4),
               "total_1_1_1": round(sum(mean.values()), 4)}
        print(json.dumps(row))
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
