"""Room box edges snapped onto measured walls: each edge moves by a few pixels to where the map shows wall
outside and free space inside (crop refinement and the update of Ĝ^topo share it)."""

from __future__ import annotations

import numba as nb
import numpy as np

from boxmap.world.grid import FREE, OCCUPIED

NO_EDGE = -(2**31)
"""What :func:`_best_boundary` returns when no boundary reaches ``min_share``."""


@nb.njit(cache=True)
def _best_boundary(g, edge, lo, hi, axis, outward, m, min_share, min_seen):  # pragma: no cover
    """The boundary of :func:`snap_box`'s edge search (compiled; the rows ``lo:hi`` of a vertical edge,
    ``axis`` 0, or the columns of a horizontal one), or :data:`NO_EDGE`; ``min_seen`` < 0: None. ``g``: the
    occupancy codes, read only along the edge (no whole-grid masks per box)."""
    lim = g.shape[1] if axis == 0 else g.shape[0]
    top, have, score = NO_EDGE, False, min_share
    e = int(round(edge))
    for k in range(e - m, e + m + 1):
        wall, inner = (k - 1, k) if outward < 0 else (k, k - 1)
        if not (0 <= wall < lim and 0 <= inner < lim):
            continue
        hits, seen = 0, 0
        for i in range(lo, hi):
            if axis == 0:
                c_w, c_i = g[i, wall], g[i, inner]
            else:
                c_w, c_i = g[wall, i], g[inner, i]
            o_w, f_w, f_i = c_w == OCCUPIED, c_w == FREE, c_i == FREE
            if f_i:
                if o_w:
                    hits += 1
                if o_w or f_w:
                    seen += 1
        if min_seen < 0:
            sc = hits / (hi - lo)
        elif hits == 0 or hits < min_seen * (hi - lo):
            sc = 0.0
        else:  # the share among the cells seen beyond free ones, once min_seen of the edge is wall
            sc = hits / seen
        if sc > score or (sc == score and have and abs(k - edge) < abs(top - edge)):
            top, have, score = k, True, sc
    return top


def snap_box(
    box, grid: np.ndarray, snap_px: int = 4, min_share: float = 0.5, min_side: float = 2.0,
    min_seen: float | None = 0.1,
) -> np.ndarray:
    """``box`` (pixels ``(x0, y0, x1, y1)``) with each edge moved by at most ``snap_px`` onto a wall of
    ``grid`` (occupancy codes).

    For the left edge at pixel boundary ``k`` the score is the share of the box's rows (its corners left
    out) whose cell ``k - 1`` is OCCUPIED and cell ``k`` FREE; the best boundary within ``snap_px`` wins
    when its score reaches ``min_share`` (the nearest among equals), else the edge stays. The other edges
    likewise. A box that would get thinner than ``min_side`` stays as it was.

    With ``min_seen`` the score counts only the rows whose cell ``k - 1`` was measured (OCCUPIED or FREE)
    beside a FREE cell ``k``, once at least ``min_seen`` of all rows show the wall: a wall the laser swept
    at a grazing angle is a dotted line, a few cells hit and the rest unknown, and it still bounds the room.
    """
    g = np.asarray(grid)
    h, w = g.shape
    orig = np.asarray(box, dtype=np.float64)
    b = orig.copy()
    m = int(snap_px)

    def best(edge, lo, hi, axis, outward):
        lo, hi = max(lo, 0), min(hi, h if axis == 0 else w)
        if hi - lo < 2:
            return None
        k = _best_boundary(g, float(edge), lo, hi, axis, outward, m, float(min_share),
                           -1.0 if min_seen is None else float(min_seen))
        return None if k == NO_EDGE else k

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
