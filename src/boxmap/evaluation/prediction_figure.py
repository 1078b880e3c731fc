"""``python -m boxmap.predict show``: what the network sees and predicts on held-out crops, as a figure
that reads on its own (titled columns, colour bars with units, a legend for the boxes)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from boxmap.evaluation.held_out import held_out_crops
from boxmap.explore.plots import pyplot
from boxmap.model.postprocess import door_candidates
from boxmap.model.weights import Predictor
from boxmap.objectives.metrics import predicted_tsdf
from boxmap.world.grid import DEFAULT_RESOLUTION

COLUMNS = (
    "channel 0: map before this scan",
    "channel 1: this scan",
    "ground-truth TSDF",
    "predicted TSDF (rooms, doors)",
    "boxes over the input",
)
CHANNEL0 = {"pretrain": COLUMNS[0], "exploration": "channel 0: the model's graph before this scan"}
ROOM_COLOURS = ("tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:cyan", "tab:olive", "tab:brown",
                "tab:pink", "tab:gray", "gold")


def crop_predictions(path=None, split: str = "val", n_crops: int = 4, n_plans: int = 16,
                     threshold: float = 0.5, inputs: str = "pretrain",
                     folder: str | None = None, generator: str = "home") -> tuple[list[dict], float]:
    """The first ``n_crops`` held-out crops (of ``folder``'s ``split`` part when given) with the network's
    outputs: per crop its ``input``, ``tsdf``, ground-truth ``room_boxes``, predicted ``pred_tsdf``,
    ``pred_rooms`` and ``pred_doors``; and γ."""
    predictor = Predictor.load(path, threshold=threshold)
    rows = []
    crops = held_out_crops(split, n_plans, max(n_crops, 1), inputs=inputs, weights=path, folder=folder,
                           generator=generator)
    for k, s in enumerate(crops):
        if k >= n_crops:
            break
        with torch.inference_mode():
            out = predictor.net(torch.as_tensor(s["input"])[None])
        h, w = s["tsdf"].shape
        keep = (out["pred_logits"].sigmoid() >= threshold)[0].numpy()
        dboxes, dlogits = door_candidates(out)
        dkeep = (dlogits.sigmoid() >= threshold)[0].numpy()
        rows.append({
            "input": s["input"], "tsdf": s["tsdf"], "room_boxes": np.asarray(s["room_boxes"]),
            "plan_id": int(s["plan_id"]),
            "pred_tsdf": predicted_tsdf(out, h, w, predictor.gamma_px)[0].numpy(),
            "pred_rooms": out["pred_boxes"][0].numpy()[keep],
            "pred_doors": dboxes[0].numpy()[dkeep],
        })
    return rows, predictor.gamma_px


def _boxes(ax, boxes, side_m: float, colour, width: float, style: str = "-") -> None:
    for k, (x0, y0, x1, y1) in enumerate(np.asarray(boxes).reshape(-1, 4) * side_m):
        c = colour if colour is not None else ROOM_COLOURS[k % len(ROOM_COLOURS)]
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec=c, lw=width, ls=style))


def _row(axes, row: dict, signed) -> list:
    size = row["input"].shape[-1] * DEFAULT_RESOLUTION
    images = [signed(axes[0], row["input"][0]), signed(axes[1], row["input"][1]),
              signed(axes[2], row["tsdf"]), signed(axes[3], row["pred_tsdf"])]
    signed(axes[4], np.clip(0.5 * row["input"][0] + row["input"][1], -1, 1) * 0.6)
    _boxes(axes[4], row["room_boxes"], size, "0.45", 1.0, "--")
    _boxes(axes[4], row["pred_rooms"], size, None, 1.8)
    _boxes(axes[4], row["pred_doors"], size, "black", 1.8)
    return images


def prediction_figure(rows: list[dict], gamma_px: float, out: str | Path, title: str = "",
                      inputs: str = "pretrain") -> Path:
    """Write the figure: one row per crop, the :data:`COLUMNS` as columns (channel 0 named by ``inputs``)."""
    plt = pyplot()
    size = (3.0 * len(COLUMNS) + 1.5, 2.9 * len(rows) + 1.2)
    fig, axes = plt.subplots(len(rows), len(COLUMNS), figsize=size, squeeze=False, layout="constrained")

    side = rows[0]["input"].shape[-1] * DEFAULT_RESOLUTION if rows else 1.0

    def signed(ax, x):
        return ax.imshow(x, cmap="RdBu", vmin=-1, vmax=1, interpolation="nearest", extent=(0, side, side, 0))

    for r, row in enumerate(rows):
        images = _row(axes[r], row, signed)
        axes[r][0].set_ylabel(f"plan {row['plan_id']}, crop {r}\ny (m, robot at the centre)")
    for c, name in enumerate((CHANNEL0[inputs], *COLUMNS[1:])):
        axes[0][c].set_title(name, fontsize=10)
        axes[-1][c].set_xlabel("x (m)", fontsize=8)
    for ax in axes.flat:
        ax.set_xticks([0, side / 2, side])
        ax.set_yticks([0, side / 2, side])
        ax.tick_params(labelsize=7)
    fig.colorbar(images[0], ax=axes[:, 1], shrink=0.5, label="input: free +1, wall -1, unknown 0")
    fig.colorbar(images[2], ax=axes[:, 3], shrink=0.5, label=f"TSDF / gamma (gamma = {gamma_px:g} px)")
    legend = [Line2D([], [], color="tab:blue", lw=1.8, label="predicted room (one colour each)"),
              Line2D([], [], color="black", lw=1.8, label="predicted door"),
              Line2D([], [], color="0.45", lw=1.0, ls="--", label="ground-truth room")]
    fig.legend(handles=legend, loc="outside lower right", ncol=3, fontsize=8, frameon=False)
    if title:
        fig.suptitle(title, fontsize=11)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
