"""A* and Dijkstra on occupancy grids (8-connected; the numba kernel is :mod:`boxmap.pathing.search`).

Frame convention (:mod:`boxmap.world.grid`): cells are ``(row, col)``; occupancy codes are
``UNKNOWN = 0``, ``FREE = 1``, ``OCCUPIED = 2`` (``uint8``).

Moves and costs
    A cell connects to its 8 neighbours. An axis move costs 1 and a diagonal move costs ``sqrt(2)``, both in
    pixels. With a ``cost_map`` the move between cells ``a`` and ``b`` costs
    ``length * (cost_map[a] + cost_map[b]) / 2`` (the same rule as :class:`skimage.graph.MCP_Geometric`).

No corner cutting
    A diagonal move from ``(r, c)`` to ``(r + dr, c + dc)`` is allowed only when both orthogonal neighbours
    ``(r + dr, c)`` and ``(r, c + dc)`` are traversable as well, so a path never squeezes between two
    diagonally touching obstacles nor clips the corner of a wall.

Heuristic
    The octile distance ``max(|dr|, |dc|) + (sqrt(2) - 1) * min(|dr|, |dc|)`` is the exact cost on an empty
    grid, hence admissible and consistent for move costs 1 and ``sqrt(2)``. With a ``cost_map`` it is scaled
    by the smallest finite cost of a traversable cell, which keeps it admissible and consistent.

What blocks (:func:`astar`, :func:`traversable_mask`)
    ``OCCUPIED`` always blocks. ``UNKNOWN`` blocks unless ``unknown_traversable``. Inflation by the robot
    radius blocks every cell within Euclidean distance ``inflation_px`` of an ``OCCUPIED`` cell (inflation is
    applied around ``OCCUPIED`` only, never around ``UNKNOWN``). A robot may stand inside an inflated zone
    and must be able to leave it, and a goal may lie inside one, so :func:`astar` *releases* the cells that
    are blocked by inflation only and lie within ``inflation_px`` of the start or of the goal (the start and
    goal cells themselves included). The start cell is always allowed unless it is ``OCCUPIED`` (the robot
    stands on it); the goal cell must be traversable apart from inflation.

Errors
    A start or goal outside the grid raises :class:`ValueError` naming the cell; an unreachable goal, or a
    start or goal on a blocked cell, gives ``None``.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from boxmap.pathing.search import DC, DR, SQRT2, STEP, astar_core, offsets, padded, search, unit_costs
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN

__all__ = [
    "Path",
    "astar",
    "astar_mask",
    "dijkstra_costs",
    "disk_kernel",
    "inflate",
    "octile_distance",
    "traversable_mask",
]


@dataclass(frozen=True, eq=False)
class Path:
    """A grid path.

    Attributes:
        cells: ``int64 [N, 2]`` cells ``(row, col)`` from the start to the goal, both included.
        cost: path cost in pixels (1 per axis move, ``sqrt(2)`` per diagonal move; weighted by the cost map
            when one was given).
    """

    cells: np.ndarray
    cost: float

    @property
    def steps(self) -> int:
        """Number of moves, ``N - 1``."""
        return int(self.cells.shape[0]) - 1

    @property
    def length(self) -> float:
        """Geometric length in pixels (1 per axis move, ``sqrt(2)`` per diagonal), whatever the cost map."""
        d = np.abs(np.diff(self.cells, axis=0))
        diag = int(np.count_nonzero((d[:, 0] == 1) & (d[:, 1] == 1)))
        return float(self.steps - diag + SQRT2 * diag)

    def __len__(self) -> int:
        return int(self.cells.shape[0])


# --------------------------------------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------------------------------------
def occupancy_codes(occupancy) -> np.ndarray:
    """``occupancy`` as a ``uint8 [H, W]`` grid of codes; :class:`ValueError` for another shape or code."""
    occ = np.asarray(occupancy)
    if occ.ndim != 2:
        raise ValueError(f"occupancy must be a 2-D grid, got shape {occ.shape}")
    if occ.dtype != np.uint8:
        if not np.issubdtype(occ.dtype, np.integer):
            raise ValueError(f"occupancy must hold integer codes, got dtype {occ.dtype}")
        if occ.size and (occ.min() < 0 or occ.max() > 255):
            raise ValueError("occupancy codes must be UNKNOWN=0, FREE=1 or OCCUPIED=2")
        occ = occ.astype(np.uint8)
    if occ.size and occ.max() > OCCUPIED:
        raise ValueError("occupancy codes must be UNKNOWN=0, FREE=1 or OCCUPIED=2")
    return occ


def _as_mask(mask) -> np.ndarray:
    m = np.asarray(mask)
    if m.ndim != 2:
        raise ValueError(f"mask must be a 2-D grid, got shape {m.shape}")
    if m.dtype != np.bool_:
        m = m.astype(bool)
    return np.ascontiguousarray(m)


def grid_cell(rc, shape, what: str) -> tuple[int, int]:
    """``rc`` as an integer ``(row, col)`` inside ``shape``; :class:`ValueError` naming ``what`` otherwise."""
    try:
        seq = tuple(rc)
    except TypeError:
        raise ValueError(f"{what} must be a (row, col) cell, got {rc!r}") from None
    if len(seq) != 2:
        raise ValueError(f"{what} must be a (row, col) cell, got {rc!r}")
    out = []
    for v in seq:
        try:
            out.append(operator.index(v))
        except TypeError:
            fv = float(v)
            if not fv.is_integer():
                raise ValueError(f"{what} must have integer coordinates, got {rc!r}") from None
            out.append(int(fv))
    r, c = out
    if not (0 <= r < shape[0] and 0 <= c < shape[1]):
        raise ValueError(f"{what} cell ({r}, {c}) lies outside the {shape[0]}x{shape[1]} grid")
    return r, c


def _check_cost_map(cost_map, shape) -> np.ndarray:
    cm = np.asarray(cost_map, dtype=np.float64)
    if cm.shape != tuple(shape):
        raise ValueError(f"cost_map has shape {cm.shape}, the grid has shape {tuple(shape)}")
    if np.isnan(cm).any():
        raise ValueError("cost_map must not contain NaN")
    if (cm <= 0).any():
        raise ValueError("cost_map values must be > 0 (np.inf blocks a cell)")
    return np.ascontiguousarray(cm)


def octile_distance(a_rc, b_rc) -> float:
    """Octile distance between two cells: the 8-connected path cost on an empty grid (costs 1, sqrt(2))."""
    dr = abs(int(a_rc[0]) - int(b_rc[0]))
    dc = abs(int(a_rc[1]) - int(b_rc[1]))
    return float(max(dr, dc) + (SQRT2 - 1.0) * min(dr, dc))


# --------------------------------------------------------------------------------------------------------
# masks
# --------------------------------------------------------------------------------------------------------
def disk_kernel(radius_px: float) -> np.ndarray:
    """``uint8`` disk: offsets ``(dy, dx)`` with ``dy**2 + dx**2 <= r**2`` (side ``2*floor(r)+1``)."""
    if not (radius_px >= 0 and np.isfinite(radius_px)):
        raise ValueError(f"radius must be a finite number >= 0, got {radius_px!r}")
    k = int(math.floor(radius_px))
    d = np.arange(-k, k + 1)
    return ((d[:, None] ** 2 + d[None, :] ** 2) <= radius_px * radius_px).astype(np.uint8)


def inflate(occupancy, inflation_px: float) -> np.ndarray:
    """Cells within Euclidean distance ``inflation_px`` of an ``OCCUPIED`` cell (occupied cells included).

    Computed with :func:`cv2.dilate` and the disk of :func:`disk_kernel`; outside the grid counts as not
    occupied. ``inflation_px = 0`` gives ``occupancy == OCCUPIED``.
    """
    occ = occupancy_codes(occupancy)
    occupied = (occ == OCCUPIED).astype(np.uint8)
    kernel = disk_kernel(inflation_px)
    if kernel.shape[0] == 1:
        return occupied.astype(bool)
    out = cv2.dilate(occupied, kernel, borderType=cv2.BORDER_CONSTANT, borderValue=0)
    return out.astype(bool)


def traversable_mask(
    occupancy,
    *,
    unknown_traversable: bool = False,
    inflation_px: float = 0,
    release_rc: Iterable[Sequence[int]] = (),
) -> np.ndarray:
    """Boolean mask of the cells a robot may enter.

    ``FREE`` cells (and ``UNKNOWN`` ones when ``unknown_traversable``) that are not within ``inflation_px``
    of an ``OCCUPIED`` cell. For every cell in ``release_rc``, the cells blocked *only* by inflation that lie
    within ``inflation_px`` of it are traversable again (how :func:`astar` lets a robot leave, or reach a
    goal inside, an inflated zone). ``OCCUPIED`` cells are never traversable.
    """
    occ = occupancy_codes(occupancy)
    mask = occ == FREE
    if unknown_traversable:
        mask |= occ == UNKNOWN
    if inflation_px < 0:
        raise ValueError(f"inflation_px must be >= 0, got {inflation_px!r}")
    if inflation_px > 0:
        inflated = inflate(occ, inflation_px)
        release = np.zeros(occ.shape, dtype=bool)
        kernel = disk_kernel(inflation_px).astype(bool)
        k = kernel.shape[0] // 2
        H, W = occ.shape
        for rc in release_rc:
            r, c = grid_cell(rc, occ.shape, "release")
            r0, r1 = max(r - k, 0), min(r + k + 1, H)
            c0, c1 = max(c - k, 0), min(c + k + 1, W)
            release[r0:r1, c0:c1] |= kernel[r0 - r + k : r1 - r + k, c0 - c + k : c1 - c + k]
        mask &= ~inflated | release
    return mask


# --------------------------------------------------------------------------------------------------------
# public searches
# --------------------------------------------------------------------------------------------------------
def _cost_setup(mask: np.ndarray, cost_map):
    """-> (mask with infinite-cost cells removed, checked cost map or None, heuristic scale)."""
    if cost_map is None:
        return mask, None, 1.0
    cm = _check_cost_map(cost_map, mask.shape)
    mask = mask & np.isfinite(cm)
    hscale = float(cm[mask].min()) if mask.any() else 1.0
    return mask, cm, hscale


def astar_mask(mask, start_rc, goal_rc, *, cost_map=None) -> Path | None:
    """A* on a boolean traversability mask (True = may enter).

    Args:
        mask: ``bool [H, W]``.
        start_rc, goal_rc: ``(row, col)`` cells; outside the grid raises :class:`ValueError`.
        cost_map: optional ``float [H, W]`` per-cell cost of a unit of travel (> 0; ``np.inf`` blocks).

    Returns:
        The optimal :class:`Path` (8-connected, no corner cutting), or ``None`` when the start or goal is not
        traversable or the goal cannot be reached.
    """
    m = _as_mask(mask)
    s = grid_cell(start_rc, m.shape, "start")
    t = grid_cell(goal_rc, m.shape, "goal")
    m, cm, hscale = _cost_setup(m, cost_map)
    if not (m[s] and m[t]):
        return None
    fm, Wp, cost = padded(m, cm)
    cells, c = astar_core(
        fm,
        Wp,
        (s[0] + 1) * Wp + s[1] + 1,
        (t[0] + 1) * Wp + t[1] + 1,
        cost,
        cm is not None,
        hscale,
        offsets(Wp),
        DR,
        DC,
        STEP,
    )
    if cells.shape[0] == 0:
        return None
    return Path(cells=cells, cost=float(c))


def dijkstra_costs(mask, start_rc, *, cost_map=None) -> np.ndarray:
    """Optimal path cost from ``start_rc`` to every cell of a boolean mask (``np.inf`` where unreachable).

    Same moves and costs as :func:`astar_mask`. A start that is not traversable gives all ``np.inf``.
    """
    m = _as_mask(mask)
    s = grid_cell(start_rc, m.shape, "start")
    m, cm, _ = _cost_setup(m, cost_map)
    if not m[s]:
        return np.full(m.shape, np.inf)
    fm, Wp, cost = padded(m, cm)
    start = (s[0] + 1) * Wp + s[1] + 1
    if cm is None:  # the bucket queue: same costs as the heap's, faster (python -m boxmap.bench pathing)
        g = unit_costs(fm, Wp, start, offsets(Wp), STEP)
    else:
        g, _, _ = search(fm, Wp, start, -1, cost, True, 0.0, offsets(Wp), DR, DC, STEP)
    return g.reshape(m.shape[0] + 2, Wp)[1:-1, 1:-1].copy()


def astar(
    occupancy,
    start_rc,
    goal_rc,
    *,
    unknown_traversable: bool = False,
    inflation_px: float = 0,
    cost_map=None,
) -> Path | None:
    """Shortest 8-connected path on an occupancy grid (see the module docstring for the rules).

    Args:
        occupancy: ``uint8 [H, W]`` codes ``UNKNOWN``/``FREE``/``OCCUPIED``.
        start_rc, goal_rc: ``(row, col)``; outside the grid raises :class:`ValueError` naming the cell.
        unknown_traversable: let the path cross ``UNKNOWN`` cells.
        inflation_px: robot radius in pixels; cells within it of an ``OCCUPIED`` cell are blocked, except
            those within it of the start or the goal.
        cost_map: optional per-cell cost of a unit of travel (> 0, ``np.inf`` blocks), as in
            :class:`skimage.graph.MCP_Geometric`.

    Returns:
        :class:`Path` or ``None`` (start/goal ``OCCUPIED``, goal not traversable, or unreachable).
    """
    occ = occupancy_codes(occupancy)
    s = grid_cell(start_rc, occ.shape, "start")
    t = grid_cell(goal_rc, occ.shape, "goal")
    if occ[s] == OCCUPIED or occ[t] == OCCUPIED:
        return None
    mask = traversable_mask(
        occ, unknown_traversable=unknown_traversable, inflation_px=inflation_px, release_rc=(s, t)
    )
    mask[s] = True  # the robot stands on its cell: always allowed unless OCCUPIED
    return astar_mask(mask, s, t, cost_map=cost_map)
