"""The loss of the dense door head (:class:`boxmap.model.door_map.DoorMapHead`), CenterNet's recipe.

Each target door whose centre lies in the crop marks its centre cell; the heat-map target is a Gaussian of
``sigma`` cells around every such cell (the maximum where two overlap), and the penalty-reduced focal loss
(Zhou et al., *Objects as Points*, 2019: ``alpha = 2``, ``beta = 4``) is summed over cells and divided by
the number of doors. The box predicted at each door's centre cell gets L1 (sum over coordinates) and
``1 - GIoU`` against the door, per door.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from boxmap.geometry.boxes import generalized_box_iou

__all__ = ["door_map_terms", "centre_cells"]


def centre_cells(door_boxes: Tensor, h: int, w: int) -> tuple[Tensor, Tensor]:
    """Rows ``[D]`` of ``door_boxes`` whose centre lies in the crop, and their flat cell index on an
    ``h x w`` grid (one door per cell: the first wins)."""
    c = (door_boxes[:, :2] + door_boxes[:, 2:]) / 2
    inside = ((c >= 0) & (c < 1)).all(dim=1)
    rows = torch.nonzero(inside).flatten()
    cell = (c[rows, 1] * h).long().clamp(0, h - 1) * w + (c[rows, 0] * w).long().clamp(0, w - 1)
    first = torch.as_tensor(np.sort(np.unique(cell.cpu().numpy(), return_index=True)[1]), dtype=torch.long)
    return rows[first], cell[first]


def door_map_terms(
    outputs: dict[str, Tensor], targets: list[dict[str, Tensor]], sigma: float = 0.6,
    alpha: float = 2.0, beta: float = 4.0,
) -> tuple[Tensor, Tensor, Tensor]:
    """``(heat, l1, giou)`` of the door map (module docstring); zeros without gradient when the outputs
    hold no ``door_map_raw``."""
    if "door_map_raw" not in outputs:
        z = outputs["pred_boxes"].sum() * 0
        return z, z, z
    raw, boxes = outputs["door_map_raw"], outputs["door_map_boxes"]
    b, h, w = raw.shape
    heat_t = torch.zeros_like(raw)
    ii = torch.arange(h, device=raw.device, dtype=raw.dtype).view(h, 1)
    jj = torch.arange(w, device=raw.device, dtype=raw.dtype).view(1, w)
    src, tgt = [], []
    for k, t in enumerate(targets):
        db = t["door_boxes"].to(boxes).reshape(-1, 4)
        rows, cell = centre_cells(db, h, w)
        for r, c in zip(rows.tolist(), cell.tolist(), strict=True):
            ci, cj = divmod(c, w)
            g = torch.exp(-((ii - ci) ** 2 + (jj - cj) ** 2) / (2 * sigma**2))
            heat_t[k] = torch.maximum(heat_t[k], g)
            heat_t[k, ci, cj] = 1.0
            src.append(boxes[k, c])
            tgt.append(db[r])
    p = torch.sigmoid(raw).clamp(1e-4, 1 - 1e-4)
    pos = heat_t >= 1.0
    n = max(int(pos.sum()), 1)
    pos_loss = -((1 - p) ** alpha) * torch.log(p) * pos
    neg_loss = -((1 - heat_t) ** beta) * (p**alpha) * torch.log(1 - p) * ~pos
    heat = (pos_loss.sum() + neg_loss.sum()) / n
    if not src:
        z = boxes.sum() * 0
        return heat, z, z
    s, t = torch.stack(src), torch.stack(tgt)
    l1 = (s - t).abs().sum() / len(src)
    giou = (1 - torch.diagonal(generalized_box_iou(s, t))).sum() / len(src)
    return heat, l1, giou
