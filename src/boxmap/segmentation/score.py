"""The room-segmentation score of a predicted label image against a ground truth (Bormann et al., ICRA 2016).

Both are ``int [H, W]`` label images of the same size (0 = no room), compared pixel by pixel. Rooms under
``min_area_m2`` (at ``resolution`` m/px) are left out on both sides. Then

* **recall**: the mean over ground-truth rooms of the largest share of the room one predicted room covers;
* **precision**: the mean over predicted rooms of the largest share of it one ground-truth room covers;
* **f1_iou50**: rooms matched one-to-one (Hungarian, on IoU, scipy's ``linear_sum_assignment``), a pair
  counting when its IoU exceeds 0.5; ``2 m / (gt_rooms + pred_rooms)`` for ``m`` matched pairs.

An empty side scores 0 (1 for both empty).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from boxmap.errors import BoxMapError


def drop_small(labels: np.ndarray, min_px: float) -> np.ndarray:
    """``labels`` with rooms of fewer than ``min_px`` pixels set to 0."""
    lab = np.asarray(labels).astype(np.int64)
    ids, counts = np.unique(lab, return_counts=True)
    small = ids[(ids > 0) & (counts < min_px)]
    return np.where(np.isin(lab, small), 0, lab)


def overlaps(gt: np.ndarray, pred: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(inter [G, P], gt_area [G], pred_area [P])`` in pixels over the rooms (labels > 0) of each side."""
    gi, g = np.unique(gt, return_inverse=True)
    pi, p = np.unique(pred, return_inverse=True)
    g, p = g.reshape(gt.shape), p.reshape(pred.shape)
    table = np.zeros((len(gi), len(pi)), np.int64)
    np.add.at(table, (g.ravel(), p.ravel()), 1)
    gk, pk = gi > 0, pi > 0
    return table[gk][:, pk], table[gk].sum(axis=1), table[:, pk].sum(axis=0)


def segmentation_score(gt: np.ndarray, pred: np.ndarray, resolution: float,
                       min_area_m2: float = 1.0) -> dict:
    """``{"precision", "recall", "f1_iou50", "gt_rooms", "pred_rooms"}`` (module docstring)."""
    gt, pred = np.asarray(gt), np.asarray(pred)
    if gt.shape != pred.shape or gt.ndim != 2:
        raise BoxMapError(f"label images differ in size: ground truth {gt.shape}, prediction {pred.shape}")
    if not (np.isfinite(resolution) and resolution > 0):
        raise BoxMapError(f"resolution must be a positive number of metres per pixel, got {resolution}")
    min_px = min_area_m2 / resolution**2
    inter, ga, pa = overlaps(drop_small(gt, min_px), drop_small(pred, min_px))
    n_g, n_p = len(ga), len(pa)
    if n_g == 0 or n_p == 0:
        both = float(n_g == n_p)
        return {"precision": both, "recall": both, "f1_iou50": both, "gt_rooms": n_g, "pred_rooms": n_p}
    recall = float((inter.max(axis=1) / ga).mean())
    precision = float((inter.max(axis=0) / pa).mean())
    iou = inter / (ga[:, None] + pa[None, :] - inter)
    r, c = linear_sum_assignment(-iou)
    matched = int((iou[r, c] > 0.5).sum())
    return {"precision": precision, "recall": recall, "f1_iou50": 2 * matched / (n_g + n_p),
            "gt_rooms": n_g, "pred_rooms": n_p}
