"""Test-time augmentation: a crop predicted in its mirror images too, the boxes fused.

A floorplan is the same floorplan mirrored, and the net is not built to be equivariant to it (positional
encodings, learned queries), so its mirrored predictions err differently. :func:`tta_predictions` runs the
net on the crop and on ``views - 1`` of its mirror images and transposes (:data:`VIEWS`), maps every
predicted box back, and fuses the sets as weighted box fusion does: boxes of all views sorted by
probability, each joining the first cluster whose first box it overlaps at IoU >= :data:`ROOM_IOU`
(:data:`DOOR_IOU` for doors; one box per view and cluster), a
cluster's box the probability-weighted mean of its boxes and its probability their sum over ``views`` (a
room one view alone sees counts a quarter of its probability in four). Rooms and doors are fused apart;
the doors are then joined to the fused rooms as the net's own are
(:func:`boxmap.model.postprocess.pair_doors_with_rooms`).

Written here rather than taken from ``ensemble_boxes.weighted_boxes_fusion``: that one lets two boxes of
one model join a cluster, which would let one view vote twice for a room (the net's queries often place
two near-duplicates), and it would be a dependency for these sixty lines.
"""

from __future__ import annotations

import numpy as np
import torch

from boxmap.geometry.pixel_boxes import iou_np
from boxmap.model.postprocess import CropPrediction, door_candidates, pair_doors_with_rooms

VIEWS = (1, 2, 4, 8)
"""Views the fusion supports: the crop alone, with its left-right mirror, with all three mirrors, and
those four transposed too (the eight symmetries of the square)."""
_MIRRORS = ((False, False), (True, False), (False, True), (True, True))
_FLIPS = tuple((t, lr, ud) for t in (False, True) for lr, ud in _MIRRORS)
"""(transposed, left-right, up-down) of each view, in the order they are added: the four mirrors, then the
same four of the transposed crop (the transpose is applied before the flips)."""
CANDIDATE_SHARE = 0.25
"""A view's box enters the fusion at probability >= this share of the threshold."""
ROOM_IOU = 0.55
"""IoU with a cluster's first box at which a view's room box joins the cluster."""
DOOR_IOU = 0.3
"""The same for doors (6-pixel boxes: a one-pixel shift costs a third of their IoU)."""


def mirrored(x: torch.Tensor, views: int) -> torch.Tensor:
    """``[B, C, H, W]`` -> ``[views * B, C, H, W]``: view ``v`` of sample ``b`` at row ``v * B + b``."""
    out = []
    for t, lr, ud in _FLIPS[:views]:
        y = x.transpose(2, 3) if t else x
        dims = [d for d, f in ((3, lr), (2, ud)) if f]
        out.append(torch.flip(y, dims) if dims else y)
    return torch.cat(out, 0)


def unmirror_boxes(boxes: np.ndarray, view: int) -> np.ndarray:
    """Normalised ``(x0, y0, x1, y1)`` boxes ``[..., 4]`` of view ``view`` in the crop's own frame."""
    t, lr, ud = _FLIPS[view]
    b = np.array(boxes, dtype=np.float64, copy=True)
    if lr:
        b[..., [0, 2]] = 1.0 - b[..., [2, 0]]
    if ud:
        b[..., [1, 3]] = 1.0 - b[..., [3, 1]]
    return b[..., [1, 0, 3, 2]] if t else b


def fuse(boxes: list[np.ndarray], probs: list[np.ndarray], iou: float,
         floor: float) -> tuple[np.ndarray, np.ndarray]:
    """Weighted box fusion of one crop's views (``boxes[v] [N_v, 4]``, ``probs[v] [N_v]``); boxes under
    ``floor`` are left out. Returns ``(boxes [K, 4], probs [K])``, probability falling."""
    views = len(boxes)
    cand = [(float(p), v, b) for v in range(views) for b, p in zip(boxes[v], probs[v], strict=True)
            if p >= floor]
    cand.sort(key=lambda t: -t[0])
    heads: list[np.ndarray] = []
    members: list[list[tuple[float, int, np.ndarray]]] = []
    for p, v, b in cand:
        k = -1
        if heads:
            overlap = iou_np(b, np.array(heads))[0]
            for j in np.argsort(-overlap):
                if overlap[j] < iou:
                    break
                if all(m[1] != v for m in members[j]):
                    k = int(j)
                    break
        if k < 0:
            heads.append(b)
            members.append([(p, v, b)])
        else:
            members[k].append((p, v, b))
    if not members:
        return np.zeros((0, 4)), np.zeros(0)
    w = [np.array([m[0] for m in c]) for c in members]
    fused = np.array([(wi[:, None] * np.array([m[2] for m in c])).sum(0) / wi.sum()
                      for wi, c in zip(w, members, strict=True)])
    score = np.array([wi.sum() / views for wi in w])
    order = np.argsort(-score, kind="stable")
    return fused[order], score[order]


def tta_predictions(net, x: torch.Tensor, views: int, threshold: float = 0.5, room_iou: float = ROOM_IOU,
                    door_iou: float = DOOR_IOU) -> list[CropPrediction]:
    """One :class:`CropPrediction` per sample of ``x [B, 2, S, S]`` from ``views`` mirror images fused
    (see the module docstring)."""
    if views not in VIEWS:
        raise ValueError(f"test-time views must be one of {VIEWS}, got {views}")
    b = x.shape[0]
    out = net(mirrored(x, views))
    q = out["pred_logits"].sigmoid().detach().cpu().numpy()
    boxes = out["pred_boxes"].detach().cpu().numpy()
    dboxes_t, dlogits_t = door_candidates(out)
    dq = dlogits_t.sigmoid().detach().cpu().numpy()
    dboxes = dboxes_t.detach().cpu().numpy()
    floor = CANDIDATE_SHARE * threshold
    preds = []
    for s in range(b):
        rows = [v * b + s for v in range(views)]
        rooms, rp = fuse([np.clip(unmirror_boxes(boxes[r], v), 0, 1) for v, r in enumerate(rows)],
                         [q[r] for r in rows], room_iou, floor)
        keep = rp >= threshold
        rooms, rp = rooms[keep].astype(np.float32).reshape(-1, 4), rp[keep].astype(np.float32)
        doors, dp = fuse([np.clip(unmirror_boxes(dboxes[r], v), 0, 1) for v, r in enumerate(rows)],
                         [dq[r] for r in rows], door_iou, floor)
        dk = dp >= threshold
        doors, dp = doors[dk].astype(np.float32).reshape(-1, 4), dp[dk].astype(np.float32)
        pairs = pair_doors_with_rooms(doors, rooms)
        ok = pairs[:, 0] >= 0
        preds.append(CropPrediction(rooms, rp, doors[ok], pairs[ok], dp[ok]))
    return preds
