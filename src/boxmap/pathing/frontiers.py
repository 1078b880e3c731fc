"""Frontiers and information gain for the frontier-exploration baseline (paper, "Baselines").

* A *frontier cell* is a ``FREE`` cell with at least one ``UNKNOWN`` 4-neighbour (cells outside the grid
  are not unknown).
* A *frontier* is a connected segment of frontier cells (8-connected by default). The paper's frontier
  pixel is the segment's centroid; as the centroid need not be a free cell, :attr:`Frontier.goal` is the
  frontier cell of the segment nearest to it, the cell a planner should drive to.
* The *information gain* ``I(p)`` of a pixel is the number of ``UNKNOWN`` pixels within the sensor range
  of it: the pixels ``q`` of the grid with ``||q - p||_2 <= radius_px`` (pixel centres, the pixel ``p``
  itself included, pixels outside the grid not counted).
  That is the ``"disk"`` gain; the ``"visible"`` gain (:mod:`boxmap.pathing.visibility`) counts only the
  unknown pixels a ray from ``p`` reaches before a known wall.
* The reward of a frontier is ``R(p_f) = lambda * I(p_f) - ||p_f - p_t||_2`` with ``p_t`` the robot cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from boxmap.pathing.astar import grid_cell, occupancy_codes
from boxmap.pathing.visibility import visible_gain
from boxmap.world.grid import FREE, UNKNOWN

DEFAULT_SENSOR_RADIUS_PX: float = 64.0
"""Sensor range in pixels: 9 m at 0.14 m/px (64.3, rounded to 64 as in the crops)."""
DEFAULT_MIN_FRONTIER: int = 5
"""The minimum frontier size (cells) of the strategies that use frontiers (``min_frontier``)."""
GAINS = ("disk", "visible")
"""The information gains :func:`frontier_rewards` knows: unknown pixels in the disk, or visible ones."""

__all__ = [
    "DEFAULT_MIN_FRONTIER",
    "DEFAULT_SENSOR_RADIUS_PX",
    "GAINS",
    "Frontier",
    "find_frontiers",
    "frontier_cells",
    "frontier_rewards",
    "information_gain",
]


@dataclass(frozen=True, eq=False)
class Frontier:
    """A connected segment of frontier cells.

    Attributes:
        cells: ``int64 [K, 2]`` frontier cells ``(row, col)`` in row-major order.
        centroid: mean ``(row, col)`` of the cells (floats; may fall off the segment).
        goal: the cell of the segment nearest to the centroid (ties: first in row-major order), a free
            cell that represents the frontier.
        size: ``K``.
    """

    cells: np.ndarray
    centroid: tuple[float, float]
    goal: tuple[int, int]
    size: int

    @classmethod
    def of_cells(cls, cells) -> Frontier:
        """The segment of ``cells`` (``[K, 2]``, K >= 1, row-major order), its centroid and goal."""
        cells = np.asarray(cells).astype(np.int64).reshape(-1, 2)
        centroid = cells.mean(axis=0)
        g = cells[int(np.argmin(((cells - centroid) ** 2).sum(axis=1)))]
        return cls(cells=cells, centroid=(float(centroid[0]), float(centroid[1])),
                   goal=(int(g[0]), int(g[1])), size=int(len(cells)))


def frontier_cells(occupancy) -> np.ndarray:
    """``bool [H, W]``: ``FREE`` cells with at least one ``UNKNOWN`` 4-neighbour."""
    occ = occupancy_codes(occupancy)
    unk = occ == UNKNOWN
    near = np.zeros_like(unk)
    near[1:, :] |= unk[:-1, :]
    near[:-1, :] |= unk[1:, :]
    near[:, 1:] |= unk[:, :-1]
    near[:, :-1] |= unk[:, 1:]
    return (occ == FREE) & near


def find_frontiers(occupancy, min_size: int = 3, connectivity: int = 8) -> list[Frontier]:
    """Connected segments of frontier cells with at least ``min_size`` cells.

    Segments come from :func:`cv2.connectedComponentsWithStats` (``connectivity`` 4 or 8) and are listed in
    its label order (the row-major order of each segment's first cell).
    """
    if connectivity not in (4, 8):
        raise ValueError(f"connectivity must be 4 or 8, got {connectivity!r}")
    if min_size < 1:
        raise ValueError(f"min_size must be >= 1, got {min_size!r}")
    fc = frontier_cells(occupancy)
    if not fc.any():
        return []
    n, labels, stats, _ = cv2.connectedComponentsWithStats(fc.astype(np.uint8), connectivity=connectivity)
    rows, cols = np.nonzero(fc)  # row-major
    lab = labels[rows, cols]
    order = np.argsort(lab, kind="stable")
    rows, cols, lab = rows[order], cols[order], lab[order]
    bounds = np.searchsorted(lab, np.arange(1, n + 1))
    out: list[Frontier] = []
    for k in range(1, n):
        size = int(stats[k, cv2.CC_STAT_AREA])
        if size < min_size:
            continue
        a, b = bounds[k - 1], bounds[k]
        out.append(Frontier.of_cells(np.stack([rows[a:b], cols[a:b]], axis=1)))
    return out


def _disk_half_widths(radius_px: float) -> tuple[np.ndarray, np.ndarray]:
    """Row offsets ``dy`` of the disk and the largest ``w`` with ``w**2 + dy**2 <= r**2`` for each."""
    k = int(math.floor(radius_px))
    dy = np.arange(-k, k + 1, dtype=np.int64)
    r2 = float(radius_px) * float(radius_px)
    rem = r2 - dy.astype(np.float64) ** 2
    w = np.floor(np.sqrt(np.maximum(rem, 0.0))).astype(np.int64)
    # exact integer correction of the floating-point square root
    w = np.where(w * w + dy * dy > r2, w - 1, w)
    w = np.where((w + 1) ** 2 + dy * dy <= r2, w + 1, w)
    return dy, w


def information_gain(occupancy, points_rc, radius_px: float = DEFAULT_SENSOR_RADIUS_PX) -> np.ndarray:
    """Number of ``UNKNOWN`` pixels within Euclidean distance ``radius_px`` of each point.

    Exact disk count (pixel centres, ``dy**2 + dx**2 <= radius_px**2``, pixels outside the grid not
    counted) from row-wise prefix sums of the unknown mask: ``O(len(points) * radius_px)`` work.

    Args:
        occupancy: ``uint8 [H, W]`` codes.
        points_rc: ``[K, 2]`` cells ``(row, col)`` inside the grid (else :class:`ValueError`).
        radius_px: sensor range in pixels (default 64 = 9 m at 0.14 m/px).

    Returns:
        ``int64 [K]``.
    """
    occ = occupancy_codes(occupancy)
    if not (radius_px >= 0 and np.isfinite(radius_px)):
        raise ValueError(f"radius_px must be a finite number >= 0, got {radius_px!r}")
    pts = np.asarray(points_rc)
    if pts.size == 0:
        return np.zeros(0, dtype=np.int64)
    pts = pts.reshape(-1, 2)
    pts = np.array([grid_cell(p, occ.shape, "point") for p in pts], dtype=np.int64)
    H, W = occ.shape
    prefix = np.zeros((H, W + 1), dtype=np.int64)
    np.cumsum(occ == UNKNOWN, axis=1, out=prefix[:, 1:])
    dy, w = _disk_half_widths(radius_px)
    rr = pts[:, 0:1] + dy[None, :]  # [K, D]
    valid = (rr >= 0) & (rr < H)
    rr = np.clip(rr, 0, H - 1)
    c0 = np.clip(pts[:, 1:2] - w[None, :], 0, W)
    c1 = np.clip(pts[:, 1:2] + w[None, :] + 1, 0, W)
    counts = prefix[rr, c1] - prefix[rr, c0]
    return np.where(valid, counts, 0).sum(axis=1).astype(np.int64)


def frontier_rewards(
    occupancy,
    frontiers: list[Frontier],
    robot_rc,
    *,
    lam: float,
    radius_px: float = DEFAULT_SENSOR_RADIUS_PX,
    gain: str = "disk",
) -> np.ndarray:
    """``R(p_f) = lam * I(p_f) - ||p_f - p_t||_2`` for each frontier, ``p_f`` its :attr:`~Frontier.goal`;
    ``I`` the ``"disk"`` (:func:`information_gain`) or ``"visible"`` (:func:`~boxmap.pathing.visibility.
    visible_gain`) gain."""
    if gain not in GAINS:
        raise ValueError(f"gain must be one of {', '.join(GAINS)}, got {gain!r}")
    occ = occupancy_codes(occupancy)
    if not frontiers:
        return np.zeros(0, dtype=np.float64)
    t = np.asarray(grid_cell(robot_rc, occ.shape, "robot"), dtype=np.float64)
    goals = np.array([f.goal for f in frontiers], dtype=np.int64)
    count = information_gain(occ, goals, radius_px) if gain == "disk" else visible_gain(occ, goals, radius_px)
    dist = np.hypot(goals[:, 0] - t[0], goals[:, 1] - t[1])
    return lam * count.astype(np.float64) - dist
