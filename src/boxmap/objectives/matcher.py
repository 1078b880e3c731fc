"""DETR-style Hungarian matching of predicted room boxes to ground truth, and door targets through it.

Targets are a list (one per sample) of dicts; this module reads (all normalised like the network's boxes):

* ``room_boxes`` ``float [R, 4]``: every room box ``(x0, y0, x1, y1)``;
* ``room_ids`` ``long [R]``: the room each box belongs to (the boxes of a multi-box room share an id);
* ``door_boxes`` ``float [D, 4]``;
* ``door_rooms`` ``long [D, 2]``: the two rooms of each door, as ``room_ids`` values;
* optional ``door_box_pairs`` ``long [D, 2]``: the two room *boxes* (rows of ``room_boxes``) each door
  joins; derived with :func:`assign_doors_to_box_pairs` when absent (needed for multi-box rooms).
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.optimize import linear_sum_assignment
from torch import Tensor, nn

from boxmap.geometry.boxes import generalized_box_iou, room_adjacency

__all__ = ["HungarianMatcher", "assign_doors_to_box_pairs", "door_pair_targets"]


def assign_doors_to_box_pairs(
    room_boxes: Tensor, room_ids: Tensor, door_boxes: Tensor, door_rooms: Tensor, tol: float = 0.05
) -> Tensor:
    """For each door, the pair of room boxes ``[D, 2]`` (``i < j``, rows of ``room_boxes``) it joins.

    Among the boxes of the door's two rooms, the pair whose shared edge segment (:func:`room_adjacency`
    with ``tol``, no minimum overlap) lies closest (L-infinity) to the door centre wins; pairs that are not
    adjacent only win when no pair is. ``-1`` when one of the rooms has no box (e.g. outside the crop).
    """
    d = door_boxes.shape[0]
    out = torch.full((d, 2), -1, dtype=torch.long)
    if d == 0 or room_boxes.shape[0] < 2:
        return out
    rb = room_boxes.detach().to(torch.float64).cpu()
    ids = room_ids.cpu()
    adj = room_adjacency(rb, tol=tol, min_overlap=0.0)
    seg = adj.segment  # [R, R, 4]
    c = ((door_boxes[:, :2] + door_boxes[:, 2:]) / 2).detach().to(torch.float64).cpu()  # [D, 2]
    for k in range(d):
        a, b = int(door_rooms[k, 0]), int(door_rooms[k, 1])
        pa = torch.nonzero(ids == a).flatten()
        pb = torch.nonzero(ids == b).flatten()
        if len(pa) == 0 or len(pb) == 0:
            continue
        s = seg[pa][:, pb]  # [|pa|, |pb|, 4]
        dx = (s[..., 0] - c[k, 0]).clamp(min=0) + (c[k, 0] - s[..., 2]).clamp(min=0)
        dy = (s[..., 1] - c[k, 1]).clamp(min=0) + (c[k, 1] - s[..., 3]).clamp(min=0)
        dist = torch.maximum(dx, dy) + 1e6 * (~adj.adjacent[pa][:, pb]).to(torch.float64)
        flat = int(torch.argmin(dist))
        i, j = int(pa[flat // len(pb)]), int(pb[flat % len(pb)])
        out[k] = torch.tensor(sorted((i, j)))
    return out


class HungarianMatcher(nn.Module):
    """One-to-one assignment of the ``M`` predicted room boxes to the ``R <= M`` target boxes.

    Cost (DETR): ``cost_class * (-q) + cost_bbox * L1(boxes) + cost_giou * (-GIoU)``, with ``q`` the
    predicted existence probability; solved per sample by ``scipy.optimize.linear_sum_assignment``.

    ``forward(outputs, targets)`` reads ``outputs["pred_logits"] [B, M]``, ``outputs["pred_boxes"] [B, M, 4]``
    and ``targets[b]["room_boxes"] [R_b, 4]``; returns ``B`` pairs ``(pred_idx long [K], tgt_idx long [K])``,
    ``K = min(M, R_b)``, sorted by ``pred_idx``.
    """

    def __init__(self, cost_class: float = 1.0, cost_bbox: float = 5.0, cost_giou: float = 2.0):
        super().__init__()
        self.cost_class, self.cost_bbox, self.cost_giou = cost_class, cost_bbox, cost_giou

    @torch.no_grad()
    def forward(
        self, outputs: dict[str, Tensor], targets: list[dict[str, Tensor]]
    ) -> list[tuple[Tensor, Tensor]]:
        prob = outputs["pred_logits"].sigmoid()
        boxes = outputs["pred_boxes"]
        result = []
        for b, t in enumerate(targets):
            tb = t["room_boxes"].to(boxes)
            if tb.shape[0] == 0:
                empty = torch.zeros(0, dtype=torch.long)
                result.append((empty, empty.clone()))
                continue
            c = (
                -self.cost_class * prob[b][:, None]
                + self.cost_bbox * torch.cdist(boxes[b], tb, p=1)
                - self.cost_giou * generalized_box_iou(boxes[b], tb)
            )
            rows, cols = linear_sum_assignment(c.float().cpu().numpy())
            order = np.argsort(rows)
            result.append(
                (
                    torch.as_tensor(rows[order], dtype=torch.long),
                    torch.as_tensor(cols[order], dtype=torch.long),
                )
            )
        return result


def door_pair_targets(
    indices: list[tuple[Tensor, Tensor]], targets: list[dict[str, Tensor]]
) -> list[tuple[Tensor, Tensor]]:
    """Door targets of predicted room pairs, through the room matching.

    A predicted pair ``(i, j)`` is a door target when rooms boxes ``i`` and ``j`` are matched to target
    boxes ``p`` and ``q`` and a target door joins ``p`` and ``q`` (``door_box_pairs``, else
    :func:`assign_doors_to_box_pairs`). When several doors join the same box pair only the first counts
    (a pair predicts one door).

    Returns per sample ``(pairs long [K, 2]`` with ``i < j``, ``door_idx long [K])`` into ``door_boxes``.
    """
    out = []
    for (src, tgt), t in zip(indices, targets, strict=True):
        pairs = t.get("door_box_pairs")
        if pairs is None:
            pairs = assign_doors_to_box_pairs(
                t["room_boxes"], t["room_ids"], t["door_boxes"], t["door_rooms"]
            )
        pairs = pairs.cpu()
        query_of = {int(q): int(p) for p, q in zip(src.tolist(), tgt.tolist(), strict=True)}
        got_pairs, got_doors, seen = [], [], set()
        for k, (p, q) in enumerate(pairs.tolist()):
            if p < 0 or p not in query_of or q not in query_of:
                continue
            i, j = sorted((query_of[p], query_of[q]))
            if (i, j) in seen:
                continue
            seen.add((i, j))
            got_pairs.append((i, j))
            got_doors.append(k)
        out.append(
            (
                torch.tensor(got_pairs, dtype=torch.long).reshape(-1, 2),
                torch.tensor(got_doors, dtype=torch.long),
            )
        )
    return out
