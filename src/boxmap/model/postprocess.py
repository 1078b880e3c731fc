"""The network's outputs as rooms and doors of one crop (DETR's post-processing step)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from torch import Tensor

from boxmap.geometry.boxes import upper_pairs

PAIR_TOL = 0.03
"""Largest gap (normalised, L-infinity; ~4 px of 128) between a door-map box and a room box for the
door to join that room (:func:`pair_doors_with_rooms`)."""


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


def door_candidates(out: dict) -> tuple[Tensor, Tensor]:
    """The doors a BoxMapNet output proposes: ``(boxes [B, P, 4], logits [B, P])``. The door map's
    peaks when the net has one (``door_map_*``, :mod:`boxmap.model.door_map`), else the pairs ``i < j``
    of the pairwise head (masked logits). Every metric, picture and prediction reads doors through this."""
    if "door_map_logits" in out:
        return out["door_map_boxes"], out["door_map_logits"]
    return upper_pairs(out["door_boxes"]), upper_pairs(out["door_logits"])


def pair_doors_with_rooms(
    door_boxes: np.ndarray, room_boxes: np.ndarray, tol: float = PAIR_TOL
) -> np.ndarray:
    """For each door box ``[D, 4]``, the two room boxes ``[K, 4]`` it joins: the two with the smallest
    L-infinity gap to the door box, both within ``tol``; ``[-1, -1]`` where fewer than two are that close
    (a door into space no predicted room covers). Returns ``int64 [D, 2]``, the two indices ascending."""
    db = np.asarray(door_boxes, np.float64).reshape(-1, 4)
    rb = np.asarray(room_boxes, np.float64).reshape(-1, 4)
    out = np.full((len(db), 2), -1, np.int64)
    if len(db) == 0 or len(rb) < 2:
        return out
    gx = np.maximum(0, np.maximum(rb[None, :, 0] - db[:, None, 2], db[:, None, 0] - rb[None, :, 2]))
    gy = np.maximum(0, np.maximum(rb[None, :, 1] - db[:, None, 3], db[:, None, 1] - rb[None, :, 3]))
    gap = np.maximum(gx, gy)
    order = np.argsort(gap, axis=1, kind="stable")[:, :2]
    ok = np.take_along_axis(gap, order, axis=1).max(axis=1) <= tol
    out[ok] = np.sort(order[ok], axis=1)
    return out


def outputs_to_predictions(out: dict, threshold: float = 0.5) -> list[CropPrediction]:
    """BoxMapNet outputs (a batch) -> one :class:`CropPrediction` per sample. With the door map the
    doors are its peaks above ``threshold``, each joined to the two kept rooms it touches
    (:func:`pair_doors_with_rooms`; doors touching fewer are dropped); else the pairs of kept rooms whose
    door probability passes ``threshold``."""
    direct = "door_map_logits" in out
    q = out["pred_logits"].sigmoid().detach().cpu().numpy()
    boxes = out["pred_boxes"].detach().cpu().numpy()
    dq = out["door_map_logits" if direct else "door_logits"].sigmoid().detach().cpu().numpy()
    dboxes = out["door_map_boxes" if direct else "door_boxes"].detach().cpu().numpy()
    doors_of = _door_map_doors if direct else _pair_doors
    preds = []
    for b in range(q.shape[0]):
        keep = np.flatnonzero(q[b] >= threshold)
        rooms = np.clip(boxes[b, keep], 0.0, 1.0).astype(np.float32).reshape(-1, 4)
        doors = doors_of(dq[b], dboxes[b], keep, rooms, threshold)  # (boxes, rooms, scores)
        preds.append(CropPrediction(rooms, q[b, keep].astype(np.float32), *doors))
    return preds


def _pair_doors(dq, dboxes, keep, rooms, threshold):
    """Doors of the pairwise head (``dq [M, M]``, ``dboxes [M, M, 4]``) between kept rooms."""
    index = {int(k): n for n, k in enumerate(keep)}
    ii, jj = np.triu_indices(dq.shape[0], 1)
    ok = (dq[ii, jj] >= threshold) & np.isin(ii, keep) & np.isin(jj, keep)
    ii, jj = ii[ok], jj[ok]
    pairs = np.array([[index[int(i)], index[int(j)]] for i, j in zip(ii, jj, strict=True)], dtype=np.int64)
    return (np.clip(dboxes[ii, jj], 0.0, 1.0).astype(np.float32).reshape(-1, 4), pairs.reshape(-1, 2),
            dq[ii, jj].astype(np.float32))


def _door_map_doors(dq, dboxes, keep, rooms, threshold):
    """Door-map peaks (``dq [P]``, ``dboxes [P, 4]``) that join two of the kept ``rooms``."""
    dk = np.flatnonzero(dq >= threshold)
    doors = np.clip(dboxes[dk], 0.0, 1.0).astype(np.float32).reshape(-1, 4)
    pairs = pair_doors_with_rooms(doors, rooms)
    ok = pairs[:, 0] >= 0
    return doors[ok], pairs[ok], dq[dk][ok].astype(np.float32)
