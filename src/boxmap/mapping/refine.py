"""Refine a crop prediction on what the robot has measured: doors from openings, rooms onto walls.

The network sees the map at a 16-pixel feature stride, so its box edges land a pixel or three off the
walls, and a door is only 6-7 px wide: it misses its ground truth at IoU 0.5 with a 2-px error (the
network's door F1 stayed near 0 while its room F1 rose). What has been measured pins both down, so
:func:`refine_prediction` does, in this order:

1. **door openings** (:func:`door_openings`): runs of measured free pixels through a straight 1-3 px wall,
   closed by wall at both ends, seen through to free space on both sides. On a fully measured generated
   plan these are exactly its doors, to the pixel, and nothing else (187 of 187 doors on 40 plans, none
   extra; tested);
2. **room edges** (:func:`snap_box`, shared with :class:`boxmap.mapping.topo.TopoGraph`): each edge moves by
   up to ``snap_px`` to where the cells just outside are wall and those just inside free along most of
   its length; an edge without such evidence stays where the network put it. A box with less than
   ``min_seen_free`` of it measured free goes (a room is one the robot has seen some of, as in the
   training labels: the network otherwise puts rooms in the unseen outside);
3. **rooms seen whole** (``whole_rooms``, :func:`closed_rooms`, :func:`merge_closed_rooms`): with the
   openings shut, a component of measured free space ringed by measured cells is a room whose boxes are
   known exactly (its maximal rectangles: one, or two for an L); each replaces the network box
   overlapping it most (or joins as a new room), network boxes inside it go and the others are trimmed
   out of it (rooms do not overlap);
4. **a door has a room on each side** (``behind_doors``, :func:`rooms_behind_openings`): a box across
   an opening is cut at the wall; an opening with a box on one side only leads into a room the network
   missed: the measured free space behind it becomes a placeholder room (score 0.5);
5. **doors** (:func:`snap_doors`): every opening with room boxes on its two sides is the door of that pair
   (score 1); a network door near an opening is that door; a network door with no opening near it is
   dropped (``keep_unmeasured=False``, the default: in the validation crops such doors were false 212
   times out of 212, and exploration took fewer steps without them), or kept where nothing near it has
   been measured (``keep_unmeasured=True``).

Measured maps are occupancy grids (:data:`~boxmap.world.grid.FREE`, ``OCCUPIED``, ``UNKNOWN``); crop
boxes are normalised ``(x0, y0, x1, y1)`` over the crop, pixel boxes continuous (pixel ``i`` covers
``[i, i + 1)``).
"""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np

from boxmap.geometry.pixel_boxes import observed_fraction
from boxmap.model.postprocess import CropPrediction
from boxmap.world.formats.common import decompose_region
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN

__all__ = [
    "measured_of_input",
    "shut_components",
    "rooms_behind_openings",
    "closed_rooms",
    "merge_closed_rooms",
    "trim_out",
    "snap_box",
    "snap_room_boxes",
    "door_openings",
    "snap_doors",
    "refine_prediction",
]


def measured_of_input(inputs: np.ndarray) -> np.ndarray:
    """The measured occupancy ``uint8 [S, S]`` of a pre-training input ``[2, S, S]`` (channels free +1,
    occupied -1, unknown 0): the scan (channel 1) where it measured, the accumulated map (channel 0)
    elsewhere."""
    inputs = np.asarray(inputs)
    if inputs.ndim != 3 or inputs.shape[0] != 2:
        raise ValueError(f"inputs must be [2, S, S], got {inputs.shape}")
    ch = np.where(inputs[1] != 0, inputs[1], inputs[0])
    return np.where(ch > 0.5, FREE, np.where(ch < -0.5, OCCUPIED, UNKNOWN)).astype(np.uint8)


def snap_box(
    box, grid: np.ndarray, snap_px: int = 4, min_share: float = 0.5, min_side: float = 2.0
) -> np.ndarray:
    """``box`` (pixels ``(x0, y0, x1, y1)``) with each edge moved by at most ``snap_px`` onto a wall of
    ``grid`` (occupancy codes).

    For the left edge at pixel boundary ``k`` the score is the share of the box's rows (its corners left
    out) whose cell ``k - 1`` is OCCUPIED and cell ``k`` FREE; the best boundary within ``snap_px`` wins
    when its score reaches ``min_share`` (the nearest among equals), else the edge stays. The other edges
    likewise. A box that would get thinner than ``min_side`` stays as it was.
    """
    g = np.asarray(grid)
    h, w = g.shape
    orig = np.asarray(box, dtype=np.float64)
    b = orig.copy()
    occ, free = g == OCCUPIED, g == FREE
    m = int(snap_px)

    def best(edge, lo, hi, axis, outward):
        lim = w if axis == 0 else h
        lo, hi = max(lo, 0), min(hi, h if axis == 0 else w)
        if hi - lo < 2:
            return None
        o, f = (occ[lo:hi, :], free[lo:hi, :]) if axis == 0 else (occ[:, lo:hi].T, free[:, lo:hi].T)
        top, score = None, min_share
        for k in range(int(round(edge)) - m, int(round(edge)) + m + 1):
            wall, inner = (k - 1, k) if outward < 0 else (k, k - 1)
            if not (0 <= wall < lim and 0 <= inner < lim):
                continue
            sc = np.count_nonzero(o[:, wall] & f[:, inner]) / (hi - lo)
            if sc > score or (sc == score and top is not None and abs(k - edge) < abs(top - edge)):
                top, score = k, sc
        return top

    for _ in range(2):  # a second pass sees the other edges where the first put them
        for idx, axis, outward in ((0, 0, -1), (2, 0, 1), (1, 1, -1), (3, 1, 1)):
            if axis == 0:  # a vertical edge: along the box's rows, its corners left out
                lo, hi = int(np.ceil(b[1] - 0.5)) + 1, int(np.ceil(b[3] - 0.5)) - 1
            else:
                lo, hi = int(np.ceil(b[0] - 0.5)) + 1, int(np.ceil(b[2] - 0.5)) - 1
            k = best(orig[idx], lo, hi, axis, outward)  # within snap_px of where the edge was
            if k is not None:
                b[idx] = k
    if b[2] - b[0] < min_side or b[3] - b[1] < min_side:
        return np.asarray(box, dtype=np.float64)
    return b


def snap_room_boxes(boxes: np.ndarray, measured: np.ndarray, **kw) -> np.ndarray:
    """Normalised crop boxes ``[K, 4]`` snapped onto the walls of the measured crop (:func:`snap_box`)."""
    s = measured.shape[0]
    px = np.asarray(boxes, dtype=np.float64).reshape(-1, 4) * s
    return (np.array([snap_box(b, measured, **kw) for b in px]).reshape(-1, 4) / s).astype(np.float32)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs ``[a, b)`` of True in a 1-D mask."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.diff(m.astype(np.int8))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))


def door_openings(
    measured: np.ndarray, door_side: tuple[int, int] = (3, 12), max_wall: int = 3
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every measured door opening of a map (any shape): ``(boxes float [N, 4]`` in pixels
    ``(x0, y0, x1, y1)``, ``axis int [N]`` 0 for a vertical wall (the door leads left-right), 1 for a
    horizontal one, ``walls int [N, 4]`` the pixels of the wall the opening goes through, ``(x0, y0, x1,
    y1)`` half-open: what shuts the door).

    An opening is a run of ``door_side`` px along a straight wall ``1..max_wall`` px thick where the wall
    pixels are measured free and the pixels on either side of the wall are not wall, with free measured
    on both sides (the laser saw through it), closed at both ends by wall (occupied across the whole
    thickness) with no wall beside the wall at one end at least (a wall between two rooms, not the end
    of a corridor). Unmeasured pixels beside the wall are allowed: a door seen at an angle shadows some.
    Its box is the square of the run's length centred on the wall (the convention of the generator and
    the readers). Thicker walls win over thinner readings of the same opening; openings closer than
    1.5 px are one.
    """
    occ, free = measured == OCCUPIED, measured == FREE
    cands = []
    for axis in (0, 1):  # 0: vertical walls (columns c..c+t, runs along the rows), 1: horizontal
        o, f = (occ, free) if axis == 0 else (occ.T, free.T)
        s, w = o.shape  # along the wall, across it
        for t in range(max_wall, 0, -1):
            n = w - t - 1  # wall starts c = 1 .. w - t - 1
            if n <= 0:
                continue
            wf = np.ones((s, n), bool)
            wo = np.ones((s, n), bool)
            for k in range(t):
                wf &= f[:, 1 + k : 1 + k + n]
                wo &= o[:, 1 + k : 1 + k + n]
            left, right = slice(0, n), slice(1 + t, 1 + t + n)
            clear = ~o[:, left] & ~o[:, right]  # no wall beside the wall: free or not yet seen
            seen = f[:, left] & f[:, right]
            wf &= clear
            for j in np.flatnonzero(wf.any(axis=0)):
                c = j + 1
                for a, b in _runs(wf[:, j]):
                    if not (door_side[0] <= b - a <= door_side[1]) or a == 0 or b >= s:
                        continue
                    if not (wo[a - 1, j] and wo[b, j]) or not (clear[a - 1, j] or clear[b, j]):
                        continue
                    if not (f[a:b, j].any() and f[a:b, c + t].any()) or not (
                        seen[a - 1, j] or seen[b, j] or seen[a:b, j].any()
                    ):
                        continue  # seen through: free measured on both sides
                    mid, half = c + t / 2, (b - a) / 2
                    if axis == 0:
                        cands.append(((mid - half, a, mid + half, b), axis, (c, a, c + t, b)))
                    else:
                        cands.append(((a, mid - half, b, mid + half), axis, (a, c, b, c + t)))
    kept: list[np.ndarray] = []
    axes: list[int] = []
    walls: list[tuple] = []
    for box, axis, wall in cands:  # thickest first, per axis
        box = np.asarray(box, dtype=np.float64)
        c = (box[:2] + box[2:]) / 2
        if all(np.abs(c - (k[:2] + k[2:]) / 2).max() >= 1.5 for k in kept):
            kept.append(box)
            axes.append(axis)
            walls.append(wall)
    return (
        np.asarray(kept, dtype=np.float64).reshape(-1, 4),
        np.asarray(axes, dtype=np.int64),
        np.asarray(walls, dtype=np.int64).reshape(-1, 4),
    )


def _door_sides(box: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """The two points ``(x, y)`` px just beyond an opening's door square, one in each room it joins
    (``axis`` of :func:`door_openings`: 0 a vertical wall, the rooms left and right)."""
    c = (box[:2] + box[2:]) / 2
    across = np.array([1.0, 0.0]) if axis == 0 else np.array([0.0, 1.0])
    off = (box[2] - box[0]) / 2 + 1.5
    return c - across * off, c + across * off


def _door_pair(boxes_px: np.ndarray, p: np.ndarray, q: np.ndarray, tol: float = 6.0) -> tuple[int, int]:
    """The two boxes a door between points ``p`` and ``q`` (``(x, y)`` px, just across it on either side)
    joins: for each point the nearest box within ``tol`` (L-infinity), preferring boxes that do not also
    reach the other point (a box bleeding through the doorway contains both); ``(-1, -1)`` when either
    side has none or both sides land on one box."""
    if len(boxes_px) == 0:
        return -1, -1

    def dist(pt):
        dx = np.maximum(np.maximum(boxes_px[:, 0] - pt[0], pt[0] - boxes_px[:, 2]), 0)
        dy = np.maximum(np.maximum(boxes_px[:, 1] - pt[1], pt[1] - boxes_px[:, 3]), 0)
        return np.maximum(dx, dy)

    dp, dq = dist(p), dist(q)
    # rank by own distance, then by how far the box stays from the other side (larger is better)
    i = min(range(len(boxes_px)), key=lambda k: (dp[k] > tol, dp[k] > 0, -min(dq[k], 1.0), dp[k]))
    j = min(range(len(boxes_px)), key=lambda k: (dq[k] > tol, dq[k] > 0, -min(dp[k], 1.0), dq[k]))
    if dp[i] > tol or dq[j] > tol or i == j:
        return -1, -1
    return i, j


def snap_doors(
    room_boxes: np.ndarray,
    door_boxes: np.ndarray,
    door_rooms: np.ndarray,
    door_scores: np.ndarray,
    measured: np.ndarray,
    max_door_shift: int = 6,
    door_side: tuple[int, int] = (3, 12),
    max_wall: int = 3,
    min_known: float = 0.9,
    keep_unmeasured: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The doors of a crop from its measured openings and the network's doors.

    Every measured opening (:func:`door_openings`) with a room box on either side (within 1.5 px of the
    points just across the wall, two different boxes) is a door of that pair, score 1 (it was measured).
    A network door within ``max_door_shift`` px of an opening is that door; one with no opening near it
    is dropped unless ``keep_unmeasured`` is on and less than ``min_known`` of its neighbourhood is
    measured (then it stays as predicted: nothing contradicts it yet). Returns ``(boxes [D, 4] normalised,
    rooms [D, 2] into room_boxes, scores [D])``.
    """
    s = measured.shape[0]
    rb = np.asarray(room_boxes, dtype=np.float64).reshape(-1, 4) * s
    db = np.asarray(door_boxes, dtype=np.float64).reshape(-1, 4) * s
    pairs = np.asarray(door_rooms, dtype=np.int64).reshape(-1, 2)
    scores = np.asarray(door_scores, dtype=np.float64).reshape(-1)
    known = measured != UNKNOWN
    opens, axes, _ = door_openings(measured, door_side, max_wall)
    out_b, out_r, out_s = [], [], []
    for box, axis in zip(opens, axes, strict=True):
        i, j = _door_pair(rb, *_door_sides(box, axis))
        if i < 0 or j < 0 or i == j:
            continue
        out_b.append(box)
        out_r.append(sorted((i, j)))
        out_s.append(1.0)
    centers = np.array([(b[:2] + b[2:]) / 2 for b in opens]).reshape(-1, 2)
    for d in range(len(db)):
        c = (db[d, :2] + db[d, 2:]) / 2
        if len(centers) and np.abs(centers - c).max(axis=1).min() <= max_door_shift:
            continue  # that opening is this door
        grown = db[d] + np.array([-1, -1, 1, 1]) * max_door_shift
        x0, y0, x1, y1 = (int(v) for v in np.clip(np.rint(grown), 0, s))
        measured_here = x1 > x0 and y1 > y0 and known[y0:y1, x0:x1].mean() >= min_known
        if measured_here or not keep_unmeasured:
            continue
        out_b.append(db[d])
        out_r.append(sorted(pairs[d].tolist()))
        out_s.append(float(scores[d]))
    boxes = np.clip(np.asarray(out_b, dtype=np.float64).reshape(-1, 4) / s, 0.0, 1.0).astype(np.float32)
    return boxes, np.asarray(out_r, dtype=np.int64).reshape(-1, 2), np.asarray(out_s, dtype=np.float32)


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
        iou = np.where(keep, iou, -1.0)
        if len(boxes) and iou.max() >= min_iou:
            best = int(np.argmax(iou))
            boxes[best], scores[best] = c, 1.0
            closed_rows[best] = True
            drop = keep & (inside >= min_inside)
            drop[best] = False
            keep &= ~drop
            keep[best] = True
            boxes = boxes.copy()
        else:
            keep &= ~(inside >= min_inside)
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


def shut_components(measured: np.ndarray, walls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """4-connected components of measured free space with the door openings shut (their ``walls``
    pixels): ``(labels int32 [H, W]`` (0: not free), ``stats`` of ``cv2.connectedComponentsWithStats``)."""
    free = np.asarray(measured) == FREE
    for x0, y0, x1, y1 in np.asarray(walls, dtype=np.int64).reshape(-1, 4):
        free[max(y0, 0) : y1, max(x0, 0) : x1] = False
    _, labels, stats, _ = cv2.connectedComponentsWithStats(free.astype(np.uint8), connectivity=4)
    return labels, stats


def rooms_behind_openings(
    rooms: np.ndarray,
    scores: np.ndarray,
    measured: np.ndarray,
    openings: tuple[np.ndarray, np.ndarray, np.ndarray],
    placeholder_score: float = 0.5,
    min_area: int = 20,
    min_side: float = 2.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Room boxes (normalised) completed by what the measured doors imply: a door has a room on each
    side.

    * One box on both sides of an opening (a box bleeding through a doorway) is cut at the wall: it
      keeps the side it has more of and the other side becomes a new box.
    * An opening with a room box on one side and none on the other leads to a room the network missed
      (typically one only seen through the door): a placeholder box, the bounding box of the measured
      free space behind the door (doors shut, :func:`shut_components`), joins with
      ``placeholder_score``, so the graph strategies go and look.

    Existing rows keep their index (new boxes are appended). Returns ``(rooms, scores)``.
    """
    s = measured.shape[0]
    rb = [np.asarray(b, dtype=np.float64) * s for b in np.asarray(rooms).reshape(-1, 4)]
    sc = [float(v) for v in np.asarray(scores).reshape(-1)]
    boxes, axes, walls = openings
    labels = None
    for box, axis, wall in zip(boxes, axes, walls, strict=True):
        p, q = _door_sides(box, axis)
        arr = np.array(rb).reshape(-1, 4)
        i, j = _door_pair(arr, p, q)
        if i >= 0:
            continue  # two rooms: snap_doors makes it their door
        inside = [k for k in range(len(rb)) if _inside(rb[k], p, 1.0) or _inside(rb[k], q, 1.0)]
        both = [k for k in inside if _inside(rb[k], p, 1.0) and _inside(rb[k], q, 1.0)]
        if both:  # a box across the doorway: cut it at the wall
            k = both[0]
            lo_part, hi_part = rb[k].copy(), rb[k].copy()
            lo_part[axis + 2] = wall[axis]  # up to the wall (axis 0: x, 1: y)
            hi_part[axis] = wall[axis + 2]  # from behind it
            parts = [t for t in (lo_part, hi_part) if min(t[2] - t[0], t[3] - t[1]) >= min_side]
            if len(parts) == 2:
                big = int(np.argmax([(t[2] - t[0]) * (t[3] - t[1]) for t in parts]))
                rb[k] = parts[big]
                rb.append(parts[1 - big])
                sc.append(sc[k])
            continue
        if len(inside) != 1:
            continue
        # one side has a room; behind the other lies measured free space nobody predicted
        far = q if _inside(rb[inside[0]], p, 1.0) else p
        if labels is None:
            labels, stats = shut_components(measured, walls)
        r, col = int(np.floor(far[1])), int(np.floor(far[0]))
        if not (0 <= r < s and 0 <= col < s) or labels[r, col] == 0:
            continue
        x, y, bw, bh, area = (int(v) for v in stats[labels[r, col]])
        if area < min_area or min(bw, bh) < min_side:
            continue
        rb.append(np.array([x, y, x + bw, y + bh], dtype=np.float64))
        sc.append(float(placeholder_score))
    out = np.array(rb, dtype=np.float64).reshape(-1, 4) / s
    return out.astype(np.float32), np.asarray(sc, dtype=np.float32)


def _inside(box_px: np.ndarray, pt: np.ndarray, tol: float) -> bool:
    return bool(box_px[0] - tol <= pt[0] <= box_px[2] + tol and box_px[1] - tol <= pt[1] <= box_px[3] + tol)


def _reindex_doors(index: np.ndarray, boxes: np.ndarray, pairs: np.ndarray, scores: np.ndarray):
    """The network's doors after the room rows moved (``index``: new row of each old one, -1 gone):
    those whose two rooms are still there, with the new rows."""
    if len(pairs) == 0:
        return boxes, pairs, scores
    pairs = index[pairs]
    ok = (pairs >= 0).all(axis=1)
    return boxes[ok], pairs[ok], scores[ok]


def refine_prediction(
    pred: CropPrediction,
    measured: np.ndarray,
    whole_rooms: bool = True,
    behind_doors: bool = True,
    min_seen_free: float = 0.05,
    mend: bool = True,
    **kw,
) -> CropPrediction:
    """``pred`` refined on the measured crop ``[S, S]`` (occupancy codes): steps 1-5 of the module
    docstring. Keywords go to :func:`snap_box` (``snap_px``, ``min_share``, ``min_side``) and
    :func:`snap_doors` (``max_door_shift``, ``door_side``, ``max_wall``, ``min_known``,
    ``keep_unmeasured``)."""
    measured = np.asarray(measured)
    if measured.ndim != 2 or measured.shape[0] != measured.shape[1]:
        raise ValueError(f"measured map must be a square [S, S] crop, got {measured.shape}")
    room_kw = {k: kw[k] for k in ("snap_px", "min_share", "min_side") if k in kw}
    door_kw = {
        k: kw[k]
        for k in ("max_door_shift", "door_side", "max_wall", "min_known", "keep_unmeasured")
        if k in kw
    }
    openings = door_openings(measured, door_kw.get("door_side", (3, 12)), door_kw.get("max_wall", 3))
    walls = openings[2]
    rooms = snap_room_boxes(pred.room_boxes, measured, **room_kw)
    room_scores = np.asarray(pred.room_scores, dtype=np.float32)
    net_doors = np.asarray(pred.door_boxes, dtype=np.float32).reshape(-1, 4)
    net_pairs = np.asarray(pred.door_rooms, dtype=np.int64).reshape(-1, 2)
    net_scores = np.asarray(pred.door_scores, dtype=np.float32).reshape(-1)
    if min_seen_free > 0 and len(rooms):  # a room is one the robot has seen some of (the labels' rule)
        seen = observed_fraction(rooms, measured == FREE) >= min_seen_free
        index = np.where(seen, np.cumsum(seen) - 1, -1)
        rooms, room_scores = rooms[seen], room_scores[seen]
        net_doors, net_pairs, net_scores = _reindex_doors(index, net_doors, net_pairs, net_scores)
    exact = np.zeros(len(rooms), bool)
    if whole_rooms:
        closed = closed_rooms(measured, walls, mend=mend) / measured.shape[0]
        rooms, room_scores, index, exact = merge_closed_rooms(rooms, room_scores, closed)
        net_doors, net_pairs, net_scores = _reindex_doors(index, net_doors, net_pairs, net_scores)
    if behind_doors:
        n = len(rooms)
        rooms, room_scores = rooms_behind_openings(rooms, room_scores, measured, openings)
        exact = np.concatenate([exact, np.zeros(len(rooms) - n, bool)])  # cut parts, placeholders
    doors, pairs, scores = snap_doors(rooms, net_doors, net_pairs, net_scores, measured, **door_kw)
    return replace(
        pred,
        room_boxes=rooms,
        room_scores=room_scores,
        room_exact=exact,
        door_boxes=doors,
        door_rooms=pairs,
        door_scores=scores,
    )
