"""Why a final map misses rooms: each ground-truth room and door of an episode put in one class.

Rooms (masks on the world grid), first class that applies:

* ``matched``: matched one-to-one at IoU >= 0.5 (:func:`boxmap.explore.metrics.matched_pairs`, the rule
  of ``room_recall``), its partner holding at least :data:`WHOLE` of it;
* ``matched, part missing``: matched, but its partner holds less than :data:`WHOLE` of it (typically the
  leg of an L-shaped room that the graph never got a box for): counted by ``room_recall``, paid for in
  SSIM and Hamming;
* ``merged``: one final-map room holds at least half of this room and half of another ground-truth room;
* ``split``: two or more final-map rooms each hold at least :data:`PART` of it, together at least half;
* ``truncated``: the best final-map room (IoU >= :data:`TOUCH`) holds less than half of it: its extent
  stops short, usually where the map was not measured;
* ``overgrown``: the best final-map room holds at least half of it but spills far beyond (IoU < 0.5);
* ``missed, measured``: no final-map room touches it (IoU < :data:`TOUCH`) although at least
  :data:`SEEN` of it was measured free: the graph dropped or never formed a room it saw;
* ``missed, unmeasured, doorway measured``: no room, under :data:`SEEN` measured, and one of its doors was
  measured free: the robot stood before the doorway and did not predict the room behind it;
* ``missed, unmeasured``: no room, under :data:`SEEN` measured, no doorway measured.

Final-map rooms that touch no ground-truth room are ``phantom``. Doors: a ground-truth door is ``found``
when a final-map door's centre lies within :data:`DOOR_NEAR_PX` of its centre, ``misplaced`` within
:data:`DOOR_FAR_PX`, else ``missing``; final-map doors near no ground-truth door are ``phantom doors``.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from boxmap.explore.metrics import iou_matrix, matched_pairs
from boxmap.world.grid import FREE

ROOM_CLASSES = ("matched", "matched, part missing", "merged", "split", "truncated", "overgrown",
                "missed, measured", "missed, unmeasured, doorway measured", "missed, unmeasured")
DOOR_CLASSES = ("found", "misplaced", "missing")
TOUCH = 0.1
"""Least IoU for a final-map room to count as touching a ground-truth room."""
PART = 0.2
"""Least share of a ground-truth room a final-map room must hold to count as one of its parts."""
SEEN = 0.05
"""Least measured-free share of a ground-truth room for it to count as measured."""
WHOLE = 0.9
"""Least share of a matched ground-truth room its final-map partner must hold to count as whole."""
DOOR_NEAR_PX = 5.0
DOOR_FAR_PX = 15.0


def _room_class(g: int, gt, pred, ious, inter, matched: dict[int, int], observed: np.ndarray,
                door_seen) -> str:
    area = max(int(gt[g].sum()), 1)
    share = inter[g] / area  # share of room g each final-map room holds
    if g in matched:
        return "matched" if share[matched[g]] >= WHOLE else "matched, part missing"
    others = np.delete(np.arange(len(gt)), g)
    for p in np.flatnonzero(share >= 0.5):
        if any(inter[o, p] >= 0.5 * max(int(gt[o].sum()), 1) for o in others):
            return "merged"
    parts = share[share >= PART]
    if len(parts) >= 2 and parts.sum() >= 0.5:
        return "split"
    if len(pred) and ious[g].max() >= TOUCH:
        return "truncated" if share[int(np.argmax(ious[g]))] < 0.5 else "overgrown"
    if observed[g] >= SEEN:
        return "missed, measured"
    return "missed, unmeasured, doorway measured" if door_seen[g] else "missed, unmeasured"


def room_classes(gt: list[np.ndarray], pred: list[np.ndarray], accumulated: np.ndarray,
                 door_seen: list[bool]) -> tuple[list[str], int]:
    """``(class of each ground-truth room, number of phantom final-map rooms)`` (module doc).

    ``accumulated``: the episode's measured occupancy map; ``door_seen[g]``: whether a door of room ``g``
    was measured free."""
    ious = iou_matrix(gt, pred)
    inter = np.array([[np.count_nonzero(a & b) for b in pred] for a in gt], dtype=np.float64)
    inter = inter.reshape(len(gt), len(pred))
    matched = {int(g): int(p) for g, p in matched_pairs(ious)}
    free = np.asarray(accumulated) == FREE
    observed = np.array([np.count_nonzero(m & free) / max(int(m.sum()), 1) for m in gt])
    classes = [_room_class(g, gt, pred, ious, inter, matched, observed, door_seen) for g in range(len(gt))]
    phantom = int(np.sum(ious.max(axis=0) < TOUCH)) if len(gt) and len(pred) else len(pred)
    return classes, phantom


def _centres(boxes) -> np.ndarray:
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    return np.stack([(b[:, 0] + b[:, 2]) / 2, (b[:, 1] + b[:, 3]) / 2], axis=1)


def door_classes(gt_doors, pred_doors) -> tuple[list[str], int]:
    """``(class of each ground-truth door, number of phantom final-map doors)``; boxes in pixels."""
    g, p = _centres(gt_doors), _centres(pred_doors)
    if len(g) == 0:
        return [], len(p)
    if len(p) == 0:
        return ["missing"] * len(g), 0
    d = np.linalg.norm(g[:, None, :] - p[None, :, :], axis=2)
    near = d.min(axis=1)
    classes = ["found" if x <= DOOR_NEAR_PX else "misplaced" if x <= DOOR_FAR_PX else "missing" for x in near]
    phantom = int(np.sum(d.min(axis=0) > DOOR_FAR_PX))
    return classes, phantom


def doors_seen(world, accumulated: np.ndarray) -> list[bool]:
    """Per ground-truth room, whether at least half the cells of one of its doors were measured free."""
    seen = [False] * int(world.room_id.max() + 1 if world.room_id.size and world.room_id.max() >= 0 else 0)
    free = np.asarray(accumulated) == FREE
    rows, cols = free.shape
    for box, (a, b) in zip(world.door_boxes, world.door_rooms, strict=True):
        u0, v0, u1, v1 = box
        r0, r1 = max(int(np.ceil(v0 - 0.5)), 0), min(int(np.ceil(v1 - 0.5)), rows)
        c0, c1 = max(int(np.ceil(u0 - 0.5)), 0), min(int(np.ceil(u1 - 0.5)), cols)
        if r1 > r0 and c1 > c0 and free[r0:r1, c0:c1].mean() >= 0.5:
            for k in (a, b):
                if 0 <= k < len(seen):
                    seen[k] = True
    return seen


def count(classes: list[str], names) -> dict[str, int]:
    c = Counter(classes)
    return {n: int(c.get(n, 0)) for n in names}
