"""Evaluation helpers for BoxMapNet outputs: room-box and door F1 at an IoU threshold, TSDF MAE.

Outputs and targets follow :mod:`boxmap.objectives.losses` (network dict; list of target dicts).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch
from scipy.optimize import linear_sum_assignment
from torch import Tensor

from boxmap.geometry.boxes import box_iou
from boxmap.geometry.tsdf import render_boxmap
from boxmap.model.postprocess import door_candidates

__all__ = [
    "match_count",
    "f1_scores",
    "room_counts",
    "door_counts",
    "prediction_counts",
    "room_f1",
    "door_f1",
    "tsdf_mae",
    "predicted_tsdf",
]


def match_count(pred: Tensor, gt: Tensor, iou_threshold: float = 0.5) -> int:
    """Largest number of one-to-one pairs ``pred [N, 4]`` / ``gt [R, 4]`` with IoU >= ``iou_threshold``
    (Hungarian on the thresholded IoU, ties broken towards higher IoU)."""
    if pred.shape[0] == 0 or gt.shape[0] == 0:
        return 0
    iou = box_iou(pred.detach().double().cpu(), gt.detach().double().cpu()).numpy()
    ok = iou >= iou_threshold
    rows, cols = linear_sum_assignment(-(ok + 1e-3 * iou))
    return int(ok[rows, cols].sum())


def f1_scores(tp: int, n_pred: int, n_gt: int) -> dict[str, float]:
    """Precision, recall, F1 (1.0 when there is nothing to find and nothing found) and the counts."""
    fp, fn = n_pred - tp, n_gt - tp
    precision = tp / n_pred if n_pred else float(n_gt == 0)
    recall = tp / n_gt if n_gt else float(n_pred == 0)
    f1 = 2 * tp / (2 * tp + fp + fn) if (tp + fp + fn) else 1.0
    return {"precision": precision, "recall": recall, "f1": f1, "tp": tp, "fp": fp, "fn": fn}


def _counts(preds: list[Tensor], targets: list[dict[str, Tensor]], key: str, iou_threshold: float):
    """``(tp, n_pred, n_gt)`` summed over a batch of predicted boxes against ``targets[b][key]``."""
    tp = n_pred = n_gt = 0
    for pred, t in zip(preds, targets, strict=True):
        tp += match_count(pred, t[key], iou_threshold)
        n_pred += int(pred.shape[0])
        n_gt += int(t[key].shape[0])
    return tp, n_pred, n_gt


@torch.no_grad()
def room_counts(outputs, targets, iou_threshold: float = 0.5, exist_threshold: float = 0.5):
    """``(tp, n_pred, n_gt)`` of room boxes: predictions with ``sigmoid(pred_logits) >= exist_threshold``
    against ``room_boxes``, matched one-to-one at IoU >= ``iou_threshold``, summed over the batch."""
    keep = outputs["pred_logits"].sigmoid() >= exist_threshold
    preds = [outputs["pred_boxes"][b][keep[b]] for b in range(len(targets))]
    return _counts(preds, targets, "room_boxes", iou_threshold)


@torch.no_grad()
def door_counts(outputs, targets, iou_threshold: float = 0.5, exist_threshold: float = 0.5):
    """``(tp, n_pred, n_gt)`` of doors: the proposed doors (:func:`~boxmap.model.postprocess.door_candidates`:
    the door map's peaks, or the pairs ``i < j`` masked by the adjacency) with probability
    ``>= exist_threshold`` against ``door_boxes``, matched one-to-one at IoU >= ``iou_threshold``."""
    boxes, logits = door_candidates(outputs)
    probs = logits.sigmoid()
    preds = [boxes[b][probs[b] >= exist_threshold] for b in range(len(targets))]
    return _counts(preds, targets, "door_boxes", iou_threshold)


def prediction_counts(preds, targets: list[dict[str, Tensor]], iou_threshold: float = 0.5) -> dict:
    """``{"room": (tp, n_pred, n_gt), "door": (...)}`` of :class:`boxmap.model.postprocess.CropPrediction` s
    (e.g. refined ones, :mod:`boxmap.mapping.refine`) against the targets, matched as :func:`room_counts`
    does."""
    out = {}
    for kind in ("room", "door"):
        key = f"{kind}_boxes"
        boxes = [torch.as_tensor(np.asarray(getattr(p, key), dtype=np.float32).reshape(-1, 4)) for p in preds]
        out[kind] = _counts(boxes, targets, key, iou_threshold)
    return out


def room_f1(
    outputs: Mapping[str, Tensor],
    targets: list[dict[str, Tensor]],
    iou_threshold: float = 0.5,
    exist_threshold: float = 0.5,
) -> dict[str, float]:
    """Room-box F1 over a batch (:func:`room_counts`)."""
    return f1_scores(*room_counts(outputs, targets, iou_threshold, exist_threshold))


def door_f1(
    outputs: Mapping[str, Tensor],
    targets: list[dict[str, Tensor]],
    iou_threshold: float = 0.5,
    exist_threshold: float = 0.5,
) -> dict[str, float]:
    """Door F1 over a batch (:func:`door_counts`)."""
    return f1_scores(*door_counts(outputs, targets, iou_threshold, exist_threshold))


@torch.no_grad()
def predicted_tsdf(
    outputs: Mapping[str, Tensor],
    height: int,
    width: int,
    gamma_px: float,
    hard: bool = True,
    exist_threshold: float = 0.5,
    include_doors: bool = True,
) -> Tensor:
    """The TSDF ``[B, H, W]`` of the predicted rooms (and doors): eq. (4) with gates thresholded to 0/1
    (``hard``) or the probabilities themselves."""
    q = outputs["pred_logits"].sigmoid()
    db, dl = door_candidates(outputs)
    dp = dl.sigmoid()
    if hard:
        q, dp = (q >= exist_threshold).to(q.dtype), (dp >= exist_threshold).to(dp.dtype)
    if not include_doors:
        db, dp = None, None
    return render_boxmap(outputs["pred_boxes"], q, height, width, gamma_px, db, dp)


def tsdf_mae(pred: Tensor | np.ndarray, gt: Tensor | np.ndarray) -> float:
    """Mean absolute error between two TSDFs (same units, any shape)."""
    pred, gt = torch.as_tensor(pred), torch.as_tensor(gt)
    return float((pred.double() - gt.double()).abs().mean())
