"""Doors from a raster: openings between two rooms through door pixels (:func:`find_openings`) and the
square door box that straddles the wall between the rooms' boxes (:func:`door_box`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from boxmap.world.floorplan import MAX_WALL, Box, Room, shared_wall

DOOR_DEPTH = 0.9
"""Metres: the deepest a door box reaches across its wall (:func:`door_box`). A door up to this wide keeps
the square box of the plans' convention (the generated homes' doors are 0.84 m); a wider opening's box is
this deep."""


@dataclass(frozen=True)
class Opening:
    """An opening between rooms ``a`` and ``b`` found in a raster.

    Attributes:
        rooms: ``(a, b)`` with ``a < b``.
        center: ``(x, y)`` in metres.
        width: extent along the wall, metres.
        axis: ``"x"`` when the rooms lie left/right of a vertical wall, ``"y"`` when above/below.
    """
    rooms: tuple[int, int]
    center: tuple[float, float]
    width: float
    axis: str


def find_openings(
    labels: np.ndarray,
    door_mask: np.ndarray,
    resolution: float,
    origin: tuple[float, float] = (0.0, 0.0),
    max_gap: float = MAX_WALL,
    min_width: float = 0.0,
) -> list[Opening]:
    """Openings between two rooms through the pixels of ``door_mask``.

    A door pixel joins rooms ``a`` and ``b`` across x when the nearest room pixel to its left (within
    ``max_gap`` metres) belongs to one and the nearest to its right to the other; likewise across y. When
    both apply, the axis with the thinner wall wins. Pixels are grouped by room pair, then into
    8-connected pieces; each piece is an opening whose width is its extent along the wall.
    """
    labels = np.asarray(labels)
    door = np.asarray(door_mask, dtype=bool) & (labels < 0)
    kmax = max(1, int(math.ceil(max_gap / resolution)) + 1)
    best_pair, best_axis = _door_pixel_pairs(labels, door, kmax)
    out: list[Opening] = []
    assigned = best_axis > 0
    if not assigned.any():
        return out
    pairs = {tuple(p) for p in best_pair[assigned].tolist()}
    for a, b in sorted(pairs):
        m = assigned & (best_pair[..., 0] == a) & (best_pair[..., 1] == b)
        out.extend(_pieces(m, best_axis, (int(a), int(b)), resolution, origin, min_width))
    return out


def _nearest_room(labels: np.ndarray, door: np.ndarray, kmax: int, dr: int, dc: int):
    """For each door pixel, the label and distance (pixels) of the first room pixel within ``kmax`` steps
    in direction ``(dr, dc)``; ``-1`` and ``inf`` where none."""
    h, w = labels.shape
    padded = np.pad(labels, kmax, constant_values=-1)
    lab = np.full((h, w), -1, dtype=np.int64)
    dist = np.full((h, w), np.inf)
    for k in range(1, kmax + 1):
        sh = padded[kmax + dr * k : kmax + dr * k + h, kmax + dc * k : kmax + dc * k + w]
        new = door & (lab < 0) & (sh >= 0)
        lab[new] = sh[new]
        dist[new] = k
    return lab, dist


def _door_pixel_pairs(labels: np.ndarray, door: np.ndarray, kmax: int):
    """Each door pixel's room pair ``int [H, W, 2]`` (smaller first) and wall axis ``int8 [H, W]``
    (``1`` = x, ``2`` = y, ``0`` = joins no two rooms), the thinner wall winning."""
    h, w = labels.shape
    best_pair = np.full((h, w, 2), -1, dtype=np.int64)
    best_axis = np.zeros((h, w), dtype=np.int8)
    best_gap = np.full((h, w), np.inf)
    for axis_code, (d0, d1) in ((1, ((0, -1), (0, 1))), (2, ((-1, 0), (1, 0)))):
        la, da = _nearest_room(labels, door, kmax, *d0)
        lb, db = _nearest_room(labels, door, kmax, *d1)
        ok = door & (la >= 0) & (lb >= 0) & (la != lb)
        gap = np.where(ok, da + db, np.inf)
        better = ok & (gap < best_gap)
        best_gap[better] = gap[better]
        best_axis[better] = axis_code
        best_pair[better, 0] = np.minimum(la, lb)[better]
        best_pair[better, 1] = np.maximum(la, lb)[better]
    return best_pair, best_axis


def _pieces(m, best_axis, rooms, resolution, origin, min_width) -> list[Opening]:
    """One opening per 8-connected piece of the door pixels ``m`` of one room pair."""
    out = []
    n, comp = cv2.connectedComponents(m.astype(np.uint8), connectivity=8)
    for k in range(1, n):
        rr, cc = np.nonzero(comp == k)
        axes = best_axis[rr, cc]
        axis = "x" if (axes == 1).sum() >= (axes == 2).sum() else "y"
        extent = (rr.max() - rr.min() + 1) if axis == "x" else (cc.max() - cc.min() + 1)
        width = float(extent) * resolution
        if width < min_width:
            continue
        cx = origin[0] + (float(cc.mean()) + 0.5) * resolution
        cy = origin[1] + (float(rr.mean()) + 0.5) * resolution
        out.append(Opening(rooms, (cx, cy), width, axis))
    return out


def door_box(
    room_a: Room,
    room_b: Room,
    center: tuple[float, float],
    width: float,
    axis: str | None = None,
    max_offset: float = 1.5,
    min_side: float = 0.3,
    max_wall: float = MAX_WALL,
    max_depth: float | None = DOOR_DEPTH,
) -> Box | None:
    """A door box for an opening at ``center`` (square up to ``max_depth``), snapped to straddle the wall
    shared by the rooms.

    Among the pairs of facing boxes (one of each room, :func:`shared_wall`, wall orientation ``axis`` when
    given) the door goes to the pair whose snapped door lies nearest ``center``: centred across the wall
    (half in each room), along it at ``center`` clamped so that the door lies within the overlap of the
    two facing edges. Its side is ``width``, reduced to fit that overlap and so that it does not reach
    past the far side of either facing box, and at least the wall's thickness (so that it spans the gap)
    and ``min_side``. ``None`` when no pair of boxes admits a door within ``max_offset`` metres of
    ``center``. Across the wall the box is at most ``max_depth`` deep (and at least the wall and 0.1 m
    each side; None: square): an opening wider than a door, two rooms meeting without a wall, gets a box
    as wide as the opening, not a square that reaches metres into both rooms and over the walls that meet
    the opening.
    """
    best, best_d = None, math.inf
    for a in room_a.boxes:
        for b in room_b.boxes:
            wall = shared_wall(a, b, max_wall)
            if wall is None:
                continue
            ax, w0, w1, s0, s1 = wall
            if axis is not None and ax != axis:
                continue
            if ax == "x":
                low, high = (a, b) if a.x1 <= b.x0 + 1e-9 else (b, a)
                far_lo, far_hi, c_across, c_along = low.x0, high.x1, center[0], center[1]
            else:
                low, high = (a, b) if a.y1 <= b.y0 + 1e-9 else (b, a)
                far_lo, far_hi, c_across, c_along = low.y0, high.y1, center[1], center[0]
            mid = (w0 + w1) / 2
            side = min(width, s1 - s0, 2 * (mid - far_lo), 2 * (far_hi - mid))
            if side < max(min_side, (w1 - w0) + 1e-3):
                continue
            along = min(max(c_along, s0 + side / 2), s1 - side / 2)
            d = math.hypot(mid - c_across, along - c_along)
            if d < best_d:
                depth = side if max_depth is None else min(side, max(max_depth, (w1 - w0) + 0.2))
                lo, hi = mid - depth / 2, mid + depth / 2
                al, ah = along - side / 2, along + side / 2
                best_d = d
                best = Box(lo, al, hi, ah) if ax == "x" else Box(al, lo, ah, hi)
    return best if best_d <= max_offset else None

