"""The network's outputs as rooms and doors of one crop (DETR's post-processing step)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class CropPrediction:
    """Rooms and doors predicted in one crop (boxes normalised ``(x0, y0, x1, y1)`` over the crop).

    Attributes:
        room_boxes: ``[K, 4]`` boxes whose existence probability passed the threshold.
        room_scores: ``[K]`` their probabilities.
        door_boxes: ``[D, 4]`` doors between two kept room boxes.
        door_rooms: ``[D, 2]`` indices into ``room_boxes`` of each door's two boxes.
        door_scores: ``[D]``.
        room_exact: optional ``bool [K]``: rooms measured whole
            (:func:`boxmap.mapping.refine.refine_prediction`), whose boxes the measurements fix;
            ``None``: none.
    """

    room_boxes: np.ndarray
    room_scores: np.ndarray
    door_boxes: np.ndarray
    door_rooms: np.ndarray
    door_scores: np.ndarray
    room_exact: np.ndarray | None = None


def outputs_to_predictions(out: dict, threshold: float = 0.5) -> list[CropPrediction]:
    """BoxMapNet outputs (a batch) -> one :class:`CropPrediction` per sample."""
    q = out["pred_logits"].sigmoid().detach().cpu().numpy()
    boxes = out["pred_boxes"].detach().cpu().numpy()
    dq = out["door_logits"].sigmoid().detach().cpu().numpy()
    dboxes = out["door_boxes"].detach().cpu().numpy()
    preds = []
    for b in range(q.shape[0]):
        keep = np.flatnonzero(q[b] >= threshold)
        index = {int(k): n for n, k in enumerate(keep)}
        ii, jj = np.triu_indices(q.shape[1], 1)
        ok = (dq[b, ii, jj] >= threshold) & np.isin(ii, keep) & np.isin(jj, keep)
        ii, jj = ii[ok], jj[ok]
        preds.append(
            CropPrediction(
                room_boxes=np.clip(boxes[b, keep], 0.0, 1.0).astype(np.float32),
                room_scores=q[b, keep].astype(np.float32),
                door_boxes=np.clip(dboxes[b, ii, jj], 0.0, 1.0).astype(np.float32).reshape(-1, 4),
                door_rooms=np.array(
                    [[index[int(i)], index[int(j)]] for i, j in zip(ii, jj, strict=True)], dtype=np.int64
                ).reshape(-1, 2),
                door_scores=dq[b, ii, jj].astype(np.float32),
            )
        )
    return preds
