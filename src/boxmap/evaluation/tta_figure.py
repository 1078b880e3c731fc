"""``python -m boxmap.evaluation.tta_figure``: what predicting a crop in its mirror images changes, as a
figure: per held-out crop the input, the ground-truth rooms, the rooms of the crop alone, the rooms of each
view mapped back, and the fused rooms (:mod:`boxmap.model.tta`). The rows are the first crops on which
the fused rooms match a different number of ground-truth room boxes than the crop alone (IoU >= 0.5), so the
figure shows where fusion gains and where it loses.

    python -m boxmap.evaluation.tta_figure --out docs/tta_views_val.png
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

import numpy as np
import torch
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from boxmap import cli
from boxmap.evaluation.held_out import INPUTS, held_out_crops
from boxmap.explore.plots import pyplot
from boxmap.model.tta import VIEWS, mirrored, unmirror_boxes
from boxmap.model.weights import Predictor
from boxmap.objectives.metrics import prediction_counts
from boxmap.world.grid import DEFAULT_RESOLUTION

COLUMNS = ("input: the model's graph (grey) with this scan",
           "ground-truth rooms", "the crop alone", "every view's rooms, mapped back", "fused")


def _matched(pred, target) -> int:
    return int(prediction_counts([pred], [target])["room"][0])


def pick_crops(views: int = 8, n_rows: int = 4, n_crops: int = 64, split: str = "val",
               inputs: str = "exploration", weights=None, threshold: float = 0.5) -> list[dict]:
    """The first ``n_rows`` crops of the ``n_crops`` held-out ones whose fused and single-view rooms match
    different numbers of ground-truth rooms; per crop its input, ground truth, both predictions, every
    view's kept rooms in the crop's frame, and both counts."""
    one = Predictor.load(weights, threshold=threshold)
    many = Predictor.load(weights, threshold=threshold, views=views)
    rows = []
    for s in held_out_crops(split, 16, n_crops, inputs=inputs, weights=weights, views=views):
        target = {k: torch.as_tensor(np.asarray(s[k], np.float32)) for k in ("room_boxes", "door_boxes")}
        alone, fused = one.predict(s["input"])[0], many.predict(s["input"])[0]
        a, f = _matched(alone, target), _matched(fused, target)
        if a == f:
            continue
        with torch.inference_mode():
            out = one.net(mirrored(torch.as_tensor(s["input"])[None], views))
        q, b = out["pred_logits"].sigmoid().numpy(), out["pred_boxes"].numpy()
        each = [unmirror_boxes(b[v][q[v] >= threshold], v) for v in range(views)]
        rows.append({"input": s["input"], "gt": np.asarray(s["room_boxes"]), "alone": alone.room_boxes,
                     "fused": fused.room_boxes, "each": each, "matched": (a, f),
                     "gt_n": len(s["room_boxes"])})
        if len(rows) == n_rows:
            break
    return rows


def _boxes(ax, boxes, size: int, colour: str, lw: float = 1.6, alpha: float = 1.0) -> None:
    for x0, y0, x1, y1 in np.asarray(boxes).reshape(-1, 4) * size:
        ax.add_patch(Rectangle((x0 - 0.5, y0 - 0.5), x1 - x0, y1 - y0, fill=False, ec=colour, lw=lw,
                               alpha=alpha))


def tta_figure(rows: list[dict], path, views: int, title: str) -> str:
    """The figure of :func:`pick_crops`' rows (module docstring) at ``path``."""
    plt = pyplot()
    fig, axes = plt.subplots(max(len(rows), 1), len(COLUMNS),
                             figsize=(3.0 * len(COLUMNS), 3.1 * len(rows) + 1.2), squeeze=False)
    for r, row in enumerate(rows):
        x = row["input"]
        size = x.shape[-1]
        base = np.where(x[1] != 0, x[1], 0.5 * x[0])  # the scan over the graph, the graph greyed
        a, f = row["matched"]
        for c, ax in enumerate(axes[r]):
            ax.imshow(base, cmap="gray", vmin=-1, vmax=1)
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(COLUMNS[c] if c != 4 else f"fused ({views} views)", fontsize=9)
        _boxes(axes[r, 1], row["gt"], size, "tab:green")
        _boxes(axes[r, 2], row["alone"], size, "tab:red")
        for each in row["each"]:
            _boxes(axes[r, 3], each, size, "tab:orange", lw=1.0, alpha=0.55)
        _boxes(axes[r, 4], row["fused"], size, "tab:blue")
        axes[r, 2].set_xlabel(f"{a} of {row['gt_n']} room boxes matched", fontsize=8)
        axes[r, 4].set_xlabel(f"{f} of {row['gt_n']} room boxes matched", fontsize=8)
        axes[r, 0].set_ylabel(f"crop {r + 1}", fontsize=9)
        metres = 5.0
        px = metres / DEFAULT_RESOLUTION
        axes[r, 0].plot([6, 6 + px], [size - 6, size - 6], color="tab:red", lw=2)
        axes[r, 0].text(6, size - 9, f"{metres:g} m", color="tab:red", fontsize=7)
    handles = [Line2D([], [], color=c, lw=2, label=lab) for c, lab in (
        ("tab:green", "ground-truth room"), ("tab:red", "predicted room, the crop alone"),
        ("tab:orange", "one view's room (mapped back)"), ("tab:blue", "fused room"))]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=9, frameon=False)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def main(argv: Sequence[str] | None = None) -> int:
    p = cli.parser("python -m boxmap.evaluation.tta_figure",
                   "Figure of held-out crops predicted alone and in their mirror images, fused.")
    p.add_argument("weights", nargs="?", help="weights or checkpoint (default: the shipped model)")
    p.add_argument("--views", type=int, default=8, choices=[v for v in VIEWS if v > 1])
    p.add_argument("--inputs", default="exploration", choices=INPUTS, help="channel 0 of the crops")
    p.add_argument("--rows", type=int, default=4, help="crops (rows) in the figure")
    p.add_argument("--split", default="val", choices=["val", "test"])
    p.add_argument("--out", required=True, help="output PNG")
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    rows = pick_crops(args.views, args.rows, split=args.split, inputs=args.inputs, weights=args.weights)
    title = (f"One crop alone against its {args.views} mirror images fused ({args.split} crops, "
             f"{args.inputs} inputs; crops where the two match different numbers of rooms)")
    print(f"wrote {tta_figure(rows, args.out, args.views, title)}")
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
