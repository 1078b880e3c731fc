"""Rooms the robot has seen whole: components of measured free space ringed by measured cells, decomposed
into maximal rectangles (:func:`closed_rooms`), and network boxes merged with or trimmed out of them."""

from __future__ import annotations

import cv2
import numpy as np

from boxmap.geometry.rectangles import decompose_region
from boxmap.mapping.openings import door_openings, shut_components
from boxmap.world.grid import OCCUPIED, UNKNOWN


def mend_walls(measured: np.ndarray) -> np.ndarray:
    """``measured`` with every UNKNOWN pixel that has at least two OCCUPIED 4-neighbours made OCCUPIED (one
    pass, so an unseen doorway of 3 px or more stays open: its inner pixels touch at most one wall pixel).
    A laser grazing a 2-px wall measures one of its rows and dots the other; those dots are wall."""
    g = np.asarray(measured)
    occ = np.pad(g == OCCUPIED, 1).astype(np.uint8)
    n = occ[:-2, 1:-1] + occ[2:, 1:-1] + occ[1:-1, :-2] + occ[1:-1, 2:]
    out = g.copy()
    out[(g == UNKNOWN) & (n >= 2)] = OCCUPIED
    return out


def closed_rooms(
    measured: np.ndarray,
    walls: np.ndarray | None = None,
    min_ring: float = 0.95,
    min_area: int = 20,
    max_boxes: int = 3,
    mend: bool = True,
    coverage: float = 1.0,
) -> np.ndarray:
    """Rooms the robot has seen whole: their boxes ``float [N, 4]`` in pixels.

    With every door opening shut (its wall pixels, ``walls`` of :func:`door_openings`), each 4-connected
    component of measured free space is the seen part of a room. The room is seen whole when every pixel
    around the component is measured (``min_ring`` of them: walls and shut doors, no unknown it could go on
    into) and none of it touches the map's border; its boxes are then the maximal rectangles covering it
    exactly (:func:`~boxmap.world.formats.common.decompose_region`, at most ``max_boxes``: one for a
    rectangle, two for an L or T), the plans' own convention for rooms (:mod:`boxmap.world.generate`);
    with ``coverage < 1`` a room whose ``max_boxes`` rectangles cover that share of it is taken too (a
    slanted wall is a staircase of boxes, and its corners stay uncovered). With ``mend`` the ring is
    judged on :func:`mend_walls` of the map: a wall seen at a grazing angle has single unknown pixels.
    """
    g = np.asarray(measured)
    h, w = g.shape
    if walls is None:
        walls = door_openings(g)[2]
    labels, stats = shut_components(g, walls)
    n = len(stats)
    known = mend_walls(g) != UNKNOWN if mend else g != UNKNOWN
    kernel = np.ones((3, 3), np.uint8)
    out = []
    for k in range(1, n):
        x, y, bw, bh, area = (int(v) for v in stats[k])
        if area < min_area or x == 0 or y == 0 or x + bw >= w or y + bh >= h:
            continue
        sl = np.s_[y - 1 : y + bh + 1, x - 1 : x + bw + 1]
        comp = labels[sl] == k
        ring = cv2.dilate(comp.astype(np.uint8), kernel).astype(bool) & ~comp
        if known[sl][ring].mean() < min_ring:
            continue
        if area == bw * bh:
            out.append((x, y, x + bw, y + bh))
            continue
        boxes = decompose_region(comp, max_boxes=max_boxes, coverage=coverage, min_side=1)
        cover = np.zeros_like(comp)
        for r0, c0, r1, c1 in boxes:
            cover[r0:r1, c0:c1] = True
        if len(boxes) <= max_boxes and (cover & comp).sum() >= coverage * comp.sum():  # maximal rectangles
            out.extend((x - 1 + c0, y - 1 + r0, x - 1 + c1, y - 1 + r1) for r0, c0, r1, c1 in boxes)
    return np.asarray(out, dtype=np.float64).reshape(-1, 4)


def trim_out(
    box: np.ndarray, others: np.ndarray, min_side: float, min_keep: float = 0.5
) -> np.ndarray | None:
    """``box`` cut back, one overlapping box of ``others`` after the other, to the side of it that keeps
    the most area (rooms do not overlap); ``None`` when no cut leaves sides of ``min_side`` or when less
    than ``min_keep`` of its area is left (it was mostly that other room). Any units."""
    b = np.asarray(box, dtype=np.float64).copy()
    area0 = max((b[2] - b[0]) * (b[3] - b[1]), 1e-12)
    for c in np.asarray(others, dtype=np.float64).reshape(-1, 4):
        if min(b[2], c[2]) - max(b[0], c[0]) <= 0 or min(b[3], c[3]) - max(b[1], c[1]) <= 0:
            continue
        cuts = [
            np.array([b[0], b[1], min(b[2], c[0]), b[3]]),
            np.array([max(b[0], c[2]), b[1], b[2], b[3]]),
            np.array([b[0], b[1], b[2], min(b[3], c[1])]),
            np.array([b[0], max(b[1], c[3]), b[2], b[3]]),
        ]
        cuts = [t for t in cuts if t[2] - t[0] >= min_side and t[3] - t[1] >= min_side]
        if not cuts:
            return None
        b = max(cuts, key=lambda t: (t[2] - t[0]) * (t[3] - t[1]))
    return b if (b[2] - b[0]) * (b[3] - b[1]) >= min_keep * area0 else None


def merge_closed_rooms(
    boxes: np.ndarray,
    scores: np.ndarray,
    closed: np.ndarray,
    min_iou: float = 0.2,
    min_inside: float = 0.7,
    min_side: float = 2 / 128,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Normalised room boxes and scores with every closed room (:func:`closed_rooms`, normalised) in: it
    replaces the network box that overlaps it most (IoU >= ``min_iou``), or joins as a new room; other
    network boxes lying mostly inside it (``min_inside`` of their area) go (a split of a room the map
    shows whole); the rest are trimmed so that they do not reach into a closed room (rooms do not
    overlap), or go when no trim leaves sides of ``min_side``. Closed rooms score 1. Returns ``(boxes,
    scores, index, exact)``: ``index [K]`` the new row of each input box (-1 for those gone), ``exact``
    which rows are closed rooms."""
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    scores = np.asarray(scores, dtype=np.float64).reshape(-1)
    keep = np.ones(len(boxes), bool)
    closed_rows = np.zeros(len(boxes), bool)  # rows a closed room replaced
    new_b, new_s = [], []
    for c in np.asarray(closed, dtype=np.float64).reshape(-1, 4):
        ix = np.clip(np.minimum(boxes[:, 2], c[2]) - np.maximum(boxes[:, 0], c[0]), 0, None)
        iy = np.clip(np.minimum(boxes[:, 3], c[3]) - np.maximum(boxes[:, 1], c[1]), 0, None)
        inter = ix * iy
        area = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
        iou = inter / np.maximum(area + (c[2] - c[0]) * (c[3] - c[1]) - inter, 1e-12)
        inside = inter / np.maximum(area, 1e-12)
        iou = np.where(keep & ~closed_rows, iou, -1.0)  # a row another closed room took is that room's
        if len(boxes) and iou.max() >= min_iou:
            best = int(np.argmax(iou))
            boxes[best], scores[best] = c, 1.0
            closed_rows[best] = True
            drop = keep & ~closed_rows & (inside >= min_inside)
            drop[best] = False
            keep &= ~drop
            keep[best] = True
            boxes = boxes.copy()
        else:
            keep &= ~(~closed_rows & (inside >= min_inside))
            new_b.append(c)
            new_s.append(1.0)
    # rooms do not overlap: a network box reaching into a room seen whole (through its doorway, say)
    # is trimmed back to its side; gone if no trim leaves a box
    all_closed = np.concatenate([boxes[closed_rows & keep], np.asarray(new_b).reshape(-1, 4)])
    for k in np.flatnonzero(keep & ~closed_rows):
        t = trim_out(boxes[k], all_closed, min_side)
        if t is None:
            keep[k] = False
        else:
            boxes[k] = t
    out_b = np.concatenate([boxes[keep], np.asarray(new_b).reshape(-1, 4)])
    out_s = np.concatenate([scores[keep], np.asarray(new_s)])
    exact = np.concatenate([closed_rows[keep], np.ones(len(new_b), bool)])
    index = np.where(keep, np.cumsum(keep) - 1, -1)
    return out_b.astype(np.float32), out_s.astype(np.float32), index.astype(np.int64), exact

