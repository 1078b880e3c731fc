"""Door openings of a measured map and the doors they make: runs of measured free pixels through a wall
(:func:`door_openings`), the rooms on their two sides, and a crop's doors from them (:func:`snap_doors`)."""

from __future__ import annotations

import cv2
import numba as nb
import numpy as np

from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN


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
    thickness), one end at least a door's jamb (:func:`_jamb`: no wall right beside it and measured free
    beside it for :data:`JAMB_REACH_PX`, a wall between two rooms, not the end of a corridor nor its
    cross-section). Unmeasured pixels beside the wall are allowed: a door seen at an angle shadows some.
    Its box is the square of the run's length centred on the wall (the convention of the generator and
    the readers). Thicker walls win over thinner readings of the same opening; openings closer than
    1.5 px are one.
    """
    occ, free = measured == OCCUPIED, measured == FREE
    cands = []
    for axis in (0, 1):  # 0: vertical walls (columns c..c+t, runs along the rows), 1: horizontal
        o, f = (occ, free) if axis == 0 else (occ.T, free.T)
        for t in range(max_wall, 0, -1):
            cands.extend(_openings_through_walls(o, f, t, axis, door_side))
    return _one_per_opening(cands)


JAMB_REACH_PX = 8
"""How far a door's jamb has measured free space beside it, on one side at least (:func:`_jamb`): more
than a door's width, less than a room's depth."""


@nb.njit(cache=True)
def _jamb(o, f, e, j, c, t):  # pragma: no cover - compiled
    """Whether row ``e``, the end of an opening through wall columns ``c .. c + t - 1`` (``j = c - 1`` and
    ``c + t`` beside them), is the jamb of a door: no wall right beside it, and measured free for
    :data:`JAMB_REACH_PX` pixels from it on one side (a room). A corridor's cross-section ends on the
    corridor's walls, which run across it on both sides: wall beside it, unmeasured where the laser swept
    them at a grazing angle, at most a door's width of free where they hold a door."""
    w = o.shape[1]
    r = c + t
    if o[e, j] or o[e, r]:
        return False
    left = right = True
    for k in range(JAMB_REACH_PX):
        left = left and j - k >= 0 and f[e, j - k]
        right = right and r + k < w and f[e, r + k]
    return left or right


@nb.njit(cache=True)
def _wall_runs(o, f, t, side_lo, side_hi):  # pragma: no cover - compiled
    """``(j, a, b) int64 [R, 3]`` of :func:`_openings_through_walls`: per wall start ``c = j + 1`` (columns
    ``c .. c + t - 1``) and run ``[a, b)`` of rows measured free across the wall with no wall beside it,
    those that pass every test of :func:`door_openings`; ordered by column, then row (compiled: one pass
    instead of a numpy mask per thickness and a Python loop per run)."""
    s, w = o.shape
    n = w - t - 1
    out = np.empty((max(n, 0) * ((s + 1) // 2 + 1), 3), np.int64)
    m = 0
    for j in range(n):
        c, r = j + 1, j + 1 + t  # first wall column, the column right of the wall
        a = -1
        for i in range(s + 1):
            ok = i < s and not o[i, j] and not o[i, r]
            if ok:
                for k in range(t):
                    if not f[i, c + k]:
                        ok = False
                        break
            if ok:
                if a < 0:
                    a = i
                continue
            if a < 0:
                continue
            b, a0 = i, a
            a = -1
            if not (side_lo <= b - a0 <= side_hi) or a0 == 0 or b >= s:
                continue
            closed = True
            for k in range(t):
                if not (o[a0 - 1, c + k] and o[b, c + k]):
                    closed = False
                    break
            if not closed:
                continue
            if not (_jamb(o, f, a0 - 1, j, c, t) or _jamb(o, f, b, j, c, t)):
                continue  # neither end a wall going on between two rooms: a corridor's end or cross-section
            left = right = through = False
            for i2 in range(a0, b):
                left = left or f[i2, j]
                right = right or f[i2, r]
                through = through or (f[i2, j] and f[i2, r])
            through = through or (f[a0 - 1, j] and f[a0 - 1, r]) or (f[b, j] and f[b, r])
            if left and right and through:
                out[m, 0], out[m, 1], out[m, 2] = j, a0, b
                m += 1
    return out[:m]


def _openings_through_walls(o: np.ndarray, f: np.ndarray, t: int, axis: int, door_side) -> list[tuple]:
    """The openings of :func:`door_openings` through vertical walls ``t`` px thick of the (possibly
    transposed) occupied / free masks ``o``, ``f``: ``(box, axis, wall)`` in the map's own frame."""
    out = []
    for j, a, b in _wall_runs(np.ascontiguousarray(o), np.ascontiguousarray(f), int(t), int(door_side[0]),
                              int(door_side[1])).tolist():
        c = j + 1
        mid, half = c + t / 2, (b - a) / 2
        if axis == 0:
            out.append(((mid - half, a, mid + half, b), axis, (c, a, c + t, b)))
        else:
            out.append(((a, mid - half, b, mid + half), axis, (a, c, b, c + t)))
    return out


def _one_per_opening(cands: list[tuple]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The candidates ``(box, axis, wall)`` (thickest first, per axis) without those whose centre is
    within 1.5 px of one kept before, as the arrays of :func:`door_openings`."""
    kept: list[np.ndarray] = []
    axes: list[int] = []
    walls: list[tuple] = []
    for box, axis, wall in cands:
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


def points_across_door(box: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """The two points ``(x, y)`` px just beyond an opening's door square, one in each room it joins
    (``axis`` of :func:`door_openings`: 0 a vertical wall, the rooms left and right)."""
    c = (box[:2] + box[2:]) / 2
    across = np.array([1.0, 0.0]) if axis == 0 else np.array([0.0, 1.0])
    off = (box[2] - box[0]) / 2 + 1.5
    return c - across * off, c + across * off


def boxes_joined_by_door(
    boxes_px: np.ndarray, p: np.ndarray, q: np.ndarray, tol: float = 6.0
) -> tuple[int, int]:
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


def shut_components(measured: np.ndarray, walls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """4-connected components of measured free space with the door openings shut (their ``walls``
    pixels): ``(labels int32 [H, W]`` (0: not free), ``stats`` of ``cv2.connectedComponentsWithStats``)."""
    free = np.asarray(measured) == FREE
    for x0, y0, x1, y1 in np.asarray(walls, dtype=np.int64).reshape(-1, 4):
        free[max(y0, 0) : y1, max(x0, 0) : x1] = False
    _, labels, stats, _ = cv2.connectedComponentsWithStats(free.astype(np.uint8), connectivity=4)
    return labels, stats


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
    openings: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The doors of a crop from its measured openings and the network's doors.

    Every measured opening (:func:`door_openings`) with a room box on either side (within 1.5 px of the
    points just across the wall, two different boxes) is a door of that pair, score 1 (it was measured).
    A network door within ``max_door_shift`` px of an opening is that door; one with no opening near it
    is dropped unless ``keep_unmeasured`` is on and less than ``min_known`` of its neighbourhood is
    measured (then it stays as predicted: nothing contradicts it yet). Returns ``(boxes [D, 4] normalised,
    rooms [D, 2] into room_boxes, scores [D])``. ``openings``: :func:`door_openings` of ``measured`` with
    these ``door_side`` and ``max_wall``, when already found.
    """
    s = measured.shape[0]
    rb = np.asarray(room_boxes, dtype=np.float64).reshape(-1, 4) * s
    db = np.asarray(door_boxes, dtype=np.float64).reshape(-1, 4) * s
    pairs = np.asarray(door_rooms, dtype=np.int64).reshape(-1, 2)
    scores = np.asarray(door_scores, dtype=np.float64).reshape(-1)
    known = measured != UNKNOWN
    opens, axes, _ = door_openings(measured, door_side, max_wall) if openings is None else openings
    out_b, out_r, out_s = [], [], []
    for box, axis in zip(opens, axes, strict=True):
        i, j = boxes_joined_by_door(rb, *points_across_door(box, axis))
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
