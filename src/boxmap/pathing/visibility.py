"""Information gain by line of sight: the unknown cells a scan from a point could reach.

``visible_gain(occupancy, points, radius_px)`` counts, for each point ``p``, the ``UNKNOWN`` cells whose
centre lies within ``radius_px`` of ``p``'s (the disk of :func:`~boxmap.pathing.frontiers.information_gain`)
and that a ray from the centre of ``p``'s cell enters before it meets an ``OCCUPIED`` cell. The rays are
the laser's (:mod:`boxmap.sim.laser`, exact grid traversal, the grid's boundary a wall, no
slipping through a diagonal wall at a cell corner), fanned densely enough that every cell within the
radius lies on some ray's path (angular step at most ``1 / radius_px``: a cell at distance ``d`` spans an
angle of more than ``1 / d``), each ray walking one pixel past the radius (a cell whose centre is within
it is entered within that). ``UNKNOWN`` cells are transparent, as the robot does not know them to be
walls; ``FREE`` cells too. A point on an ``OCCUPIED`` cell sees nothing (gain 0).

Compared with the disk count of :func:`boxmap.pathing.frontiers.information_gain`, cells behind known
walls (the next room seen through a wall, the outside) no longer count.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from boxmap.pathing.astar import grid_cell, occupancy_codes
from boxmap.sim.laser import Laser
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN

__all__ = ["fan_beams", "visible_gain", "visible_mask"]


def fan_beams(radius_px: float) -> int:
    """Beams of the fan: ``ceil(2 pi radius_px)`` (angular step ``<= 1 / radius_px``), at least 8."""
    return max(8, int(math.ceil(2.0 * math.pi * float(radius_px))))


@lru_cache(maxsize=8)
def _laser(radius_px: float) -> Laser:
    # resolution 1: the range in "metres" is the range in pixels
    return Laser(beams=fan_beams(radius_px), max_range=float(radius_px) + 1.0, resolution=1.0)


@lru_cache(maxsize=8)
def _disk(radius_px: float, size: int) -> np.ndarray:
    """``bool [size, size]``: cells whose centre is within ``radius_px`` of the centre cell's."""
    d = np.arange(size) - size // 2
    return d[:, None] ** 2 + d[None, :] ** 2 <= float(radius_px) ** 2


def _check_radius(radius_px: float) -> None:
    if not (radius_px > 0 and np.isfinite(radius_px)):
        raise ValueError(f"radius_px must be a finite number > 0, got {radius_px!r}")


def _window(occ: np.ndarray, rc, radius_px: float):
    """``(bool map of the cells seen from rc within the radius, the grid window it covers, that window's
    slices in it)``."""
    size = 2 * int(math.ceil(radius_px)) + 5
    half = size // 2
    i, j = rc
    _, local = _laser(float(radius_px)).scan_map(occ, (j + 0.5, i + 0.5), size=size)
    local = (local == FREE) & _disk(float(radius_px), size)
    r0, c0 = max(i - half, 0), max(j - half, 0)
    r1, c1 = min(i - half + size, occ.shape[0]), min(j - half + size, occ.shape[1])
    win = (slice(r0, r1), slice(c0, c1))
    loc = (slice(r0 - i + half, r1 - i + half), slice(c0 - j + half, c1 - j + half))
    return local, win, loc


def visible_mask(occupancy, point_rc, radius_px: float) -> np.ndarray:
    """``bool [H, W]``: the cells within ``radius_px`` a ray from ``point_rc`` enters before a wall (the
    point's own cell included; none from an ``OCCUPIED`` cell)."""
    occ = np.ascontiguousarray(occupancy_codes(occupancy))
    _check_radius(radius_px)
    rc = grid_cell(point_rc, occ.shape, "point")
    out = np.zeros(occ.shape, bool)
    if occ[rc] == OCCUPIED:
        return out
    local, win, loc = _window(occ, rc, radius_px)
    out[win] = local[loc]
    return out


def visible_gain(occupancy, points_rc, radius_px: float) -> np.ndarray:
    """``int64 [K]``: the ``UNKNOWN`` cells visible from each point within ``radius_px`` (module docstring).

    Args:
        occupancy: ``uint8 [H, W]`` codes.
        points_rc: ``[K, 2]`` cells ``(row, col)`` inside the grid (else :class:`ValueError`).
        radius_px: sensor range in pixels (> 0).
    """
    occ = np.ascontiguousarray(occupancy_codes(occupancy))
    _check_radius(radius_px)
    pts = np.asarray(points_rc)
    if pts.size == 0:
        return np.zeros(0, dtype=np.int64)
    unknown = occ == UNKNOWN
    out = np.zeros(len(pts.reshape(-1, 2)), dtype=np.int64)
    for n, p in enumerate(pts.reshape(-1, 2)):
        rc = grid_cell(p, occ.shape, "point")
        if occ[rc] == OCCUPIED:
            continue
        local, win, loc = _window(occ, rc, radius_px)
        out[n] = np.count_nonzero(local[loc] & unknown[win])
    return out
