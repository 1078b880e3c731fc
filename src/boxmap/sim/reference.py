"""Plain-Python reference laser: one Python loop per ray, no numba. For tests and as the benchmark baseline.

It implements the ray semantics of :mod:`boxmap.sim.laser` independently of the numba kernel: instead of
the incremental DDA (``tMax += tDelta``), each ray lists every column-line and row-line crossing in closed
form (``t = (k - u0) / dx``), merges the two sorted lists, and walks the cells event by event. Two
crossings within :data:`~boxmap.sim.laser.CORNER_EPS` are one corner crossing that touches both side
neighbours. Noise-free only.
"""

from __future__ import annotations

import math

import numpy as np

from boxmap.sim.laser import CORNER_EPS, Scan, as_occupancy, check_pose
from boxmap.world.grid import DEFAULT_RESOLUTION, FREE, OCCUPIED, UNKNOWN


def _crossings(p0: float, d: float, limit: float) -> list[float]:
    """Ray parameters of the grid-line crossings of one coordinate, ascending, up to ``limit``."""
    out: list[float] = []
    if d > 0:
        k = math.floor(p0) + 1
        while True:
            t = (k - p0) / d
            if t > limit:
                break
            out.append(t)
            k += 1
    elif d < 0:
        k = math.floor(p0)
        while True:
            t = (k - p0) / d
            if t > limit:
                break
            out.append(t)
            k -= 1
    return out


def _ray(occ, u0, v0, dx, dy, rmax, world):
    """``(t, hit, (row, col))`` of one ray, marking ``world`` (or not, when None)."""
    h, w = occ.shape

    def inside(r, c):
        return 0 <= r < h and 0 <= c < w

    def blocks(r, c):
        return (not inside(r, c)) or occ[r, c] == OCCUPIED

    def mark(r, c, code):
        if world is not None and inside(r, c) and world[r, c] < code:
            world[r, c] = code

    i, j = math.floor(v0), math.floor(u0)
    sx = 1 if dx > 0 else (-1 if dx < 0 else 0)
    sy = 1 if dy > 0 else (-1 if dy < 0 else 0)
    xs = _crossings(u0, dx, rmax + 2.0)
    ys = _crossings(v0, dy, rmax + 2.0)
    a = b = 0
    while True:
        tx = xs[a] if a < len(xs) else math.inf
        ty = ys[b] if b < len(ys) else math.inf
        if math.isinf(tx) and math.isinf(ty):
            return rmax, False, (i, j)
        if abs(tx - ty) <= CORNER_EPS:
            t = min(tx, ty)
            if t > rmax:
                return rmax, False, (i, j)
            side_x, side_y = (i, j + sx), (i + sy, j)
            bx, by = blocks(*side_x), blocks(*side_y)
            if bx or by:
                if bx:
                    mark(*side_x, OCCUPIED)
                if by:
                    mark(*side_y, OCCUPIED)
                return t, True, side_x if bx else side_y
            i, j = i + sy, j + sx
            a, b = a + 1, b + 1
        elif tx < ty:
            t = tx
            j += sx
            a += 1
        else:
            t = ty
            i += sy
            b += 1
        if t > rmax:
            return rmax, False, (i, j)
        if blocks(i, j):
            mark(i, j, OCCUPIED)
            return t, True, (i, j)
        mark(i, j, FREE)


def reference_scan(
    occupancy,
    pose,
    beams: int = 360,
    max_range: float = 9.0,
    resolution: float = DEFAULT_RESOLUTION,
    fov: float = 2.0 * math.pi,
    return_map: bool = False,
):
    """Noise-free scan from continuous pixel pose ``(u, v)``, one Python loop per ray.

    Returns the :class:`~boxmap.sim.laser.Scan`, or ``(scan, world_local_map)`` with ``return_map``.
    """
    occ = as_occupancy(occupancy)
    u0, v0 = check_pose(occ, pose)
    rmax = max_range / resolution
    world = np.full(occ.shape, UNKNOWN, dtype=np.uint8) if return_map else None
    if world is not None:
        world[math.floor(v0), math.floor(u0)] = FREE
    ranges = np.empty(beams, dtype=np.float32)
    hits = np.empty(beams, dtype=bool)
    cells = np.empty((beams, 2), dtype=np.int32)
    angles = np.empty(beams, dtype=np.float32)
    for k in range(beams):
        theta = k * fov / beams
        angles[k] = theta
        t, hit, cell = _ray(occ, u0, v0, math.cos(theta), math.sin(theta), rmax, world)
        ranges[k] = min(t * resolution, max_range)
        hits[k] = hit
        cells[k] = cell
    scan = Scan(ranges, hits, angles, (u0, v0), cells, resolution)
    return (scan, world) if return_map else scan
