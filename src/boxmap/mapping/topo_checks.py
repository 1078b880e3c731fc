"""Ĝ^topo's boxes checked against a measured map: walls that cut a box (:func:`split_box`), boxes the map
contradicts (:func:`contradicted`) and the door check (:func:`door_passable`, step 6 of
:mod:`boxmap.mapping.topo`)."""

from __future__ import annotations

import cv2
import numpy as np

from boxmap.geometry.pixel_boxes import box_cells, box_center
from boxmap.world.grid import OCCUPIED, UNKNOWN


def split_box(box, check_map: np.ndarray, split_share: float, min_side_px: float,
              depth: int = 2) -> list[np.ndarray]:
    """``box`` cut along observed walls that cross it, recursively up to ``depth`` cuts.

    A wall is a run of columns (rows) strictly inside the box, at least 2 px from its edges, in each of
    which at least ``split_share`` of the box's rows (columns) are OCCUPIED; the cut leaves the wall
    out of both parts, and parts thinner than ``min_side_px`` go.
    """
    b = np.asarray(box, dtype=np.float64)
    if depth <= 0 or not 0 < split_share <= 1:
        return [b]
    g = np.asarray(check_map)
    rs, cs = box_cells(b, g.shape)
    occ = g[rs, cs] == OCCUPIED
    if occ.size == 0:
        return [b]
    best = _crossing_wall(occ, split_share)
    if best is None:
        return [b]
    _, axis, lo, hi = best
    off = (cs.start if axis == 0 else rs.start)
    a, c = b.copy(), b.copy()
    if axis == 0:
        a[2], c[0] = off + lo, off + hi + 1
    else:
        a[3], c[1] = off + lo, off + hi + 1
    out = []
    for q in (a, c):
        if q[2] - q[0] >= min_side_px and q[3] - q[1] >= min_side_px:
            out.extend(split_box(q, check_map, split_share, min_side_px, depth - 1))
    return out or [b]


def _crossing_wall(occ: np.ndarray, split_share: float) -> tuple | None:
    """The strongest wall of :func:`split_box` in the OCCUPIED mask ``occ`` of a box: ``(share, axis, lo,
    hi)``, the wall's first and last column (axis 0) or row (axis 1) inside the box, or None."""
    best = None
    for axis in (0, 1):  # 0: a vertical wall (columns), 1: a horizontal wall (rows)
        share = occ.mean(axis=0) if axis == 0 else occ.mean(axis=1)
        n = len(share)
        wall = np.flatnonzero(share >= split_share)
        wall = wall[(wall >= 2) & (wall <= n - 3)]
        if len(wall) == 0:
            continue
        k = int(wall[np.argmax(share[wall])])
        lo, hi = k, k
        while lo - 1 >= 2 and share[lo - 1] >= split_share:
            lo -= 1
        while hi + 1 <= n - 3 and share[hi + 1] >= split_share:
            hi += 1
        if best is None or share[k] > best[0]:
            best = (share[k], axis, lo, hi)
    return best


def contradicted(box, check_map: np.ndarray, min_known_share: float, max_occupied_share: float) -> bool:
    """Whether the known cells of ``box`` on ``check_map`` are mostly OCCUPIED: more than
    ``max_occupied_share`` of them, with at least ``min_known_share`` of the box known."""
    cells = np.asarray(check_map)[box_cells(box, check_map.shape)]
    if cells.size == 0:
        return False
    known = cells != UNKNOWN
    n = int(known.sum())
    if n < min_known_share * cells.size:
        return False
    return float((cells == OCCUPIED).sum()) > max_occupied_share * n


def crossing_axis(a: np.ndarray, b: np.ndarray) -> int:
    """0 when room boxes ``a`` and ``b`` lie left/right of each other (a door between them is crossed
    along u), 1 for up/down."""
    gap_u = max(a[0] - b[2], b[0] - a[2])
    gap_v = max(a[1] - b[3], b[1] - a[3])
    if gap_u > -1.0 and gap_u >= gap_v:
        return 0
    if gap_v > -1.0:
        return 1
    ca, cb = box_center(a), box_center(b)
    return 0 if abs(ca[0] - cb[0]) >= abs(ca[1] - cb[1]) else 1


def door_passable(door_box, axis: int, check_map: np.ndarray, ext_px: int) -> bool:
    """Whether the two sides of ``door_box`` (crossed along ``axis``) are 4-connected through cells of
    ``check_map`` that are not OCCUPIED, inside the door box extended by ``ext_px`` along ``axis``."""
    b = np.asarray(door_box, dtype=np.float64).copy()
    if axis == 0:
        b[0] -= ext_px
        b[2] += ext_px
    else:
        b[1] -= ext_px
        b[3] += ext_px
    rs, cs = box_cells(b, check_map.shape)
    region = np.asarray(check_map)[rs, cs]
    if region.size == 0 or min(region.shape) < 1:
        return True
    passable = (region != OCCUPIED).astype(np.uint8)
    if axis == 1:
        passable = passable.T  # cross along columns from now on
    if passable.shape[1] < 2:
        return bool(passable.any())
    n, lab = cv2.connectedComponents(passable, connectivity=4)
    left = set(np.unique(lab[:, 0][passable[:, 0] > 0]).tolist())
    right = set(np.unique(lab[:, -1][passable[:, -1] > 0]).tolist())
    return bool(left & right)
