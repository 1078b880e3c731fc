"""A point robot on an occupancy grid: a cell pose, moves along 8-connected paths, step counting.

*Total steps* (the paper's "number of pixels traversed") is the number of cell-to-cell moves: a path of
``N`` cells adds ``N - 1`` steps, a diagonal move counting 1 just like an axis move. :attr:`Robot.distance_m`
accumulates the Euclidean length of the same moves: ``resolution`` per axis move, ``sqrt(2) * resolution``
per diagonal move.
"""

from __future__ import annotations

import math

import numpy as np

from boxmap.errors import PoseError
from boxmap.world.grid import DEFAULT_RESOLUTION, OCCUPIED


def check_cell(occupancy: np.ndarray, cell) -> tuple[int, int]:
    """Validate an integer ``(row, col)`` cell for a robot; return it as ints.

    Raises:
        ValueError: ``cell`` is not a pair of integers.
        PoseError: the cell is outside the map or OCCUPIED.
    """
    arr = np.asarray(cell)
    ok = arr.shape == (2,) and (
        np.issubdtype(arr.dtype, np.integer)
        or (np.issubdtype(arr.dtype, np.floating) and bool(np.all(np.isfinite(arr) & (np.mod(arr, 1) == 0))))
    )
    if not ok:
        raise ValueError(f"a cell is a pair of integers (row, col), got {cell!r}")
    r, c = int(arr[0]), int(arr[1])
    h, w = occupancy.shape
    if not (0 <= r < h and 0 <= c < w):
        raise PoseError(f"cell (row {r}, col {c}) lies outside the {h}x{w} map")
    if occupancy[r, c] == OCCUPIED:
        raise PoseError(f"cell (row {r}, col {c}) lies inside a wall (OCCUPIED)")
    return r, c


def _rc(cell) -> tuple[int, int]:
    return (int(cell[0]), int(cell[1]))


class Robot:
    """A robot standing on a non-OCCUPIED cell of ``occupancy``.

    Args:
        occupancy: ``uint8 [H, W]`` ground-truth occupancy codes (only OCCUPIED blocks).
        cell: start cell ``(row, col)``.
        resolution: metres per pixel, for :attr:`distance_m`.

    Attributes:
        steps: total cell-to-cell moves so far (see the module docstring).
        distance_m: Euclidean length of those moves in metres.
    """

    def __init__(self, occupancy, cell, resolution: float = DEFAULT_RESOLUTION):
        occ = np.asarray(occupancy)
        if occ.ndim != 2 or occ.size == 0:
            raise ValueError(f"occupancy must be a non-empty 2-D grid, got shape {occ.shape}")
        if not (resolution > 0 and math.isfinite(resolution)):
            raise ValueError(f"resolution must be a positive number of metres per pixel, got {resolution}")
        self.occupancy = occ
        self.resolution = float(resolution)
        self._cell = check_cell(occ, cell)
        self.steps = 0
        self.distance_m = 0.0

    @property
    def cell(self) -> tuple[int, int]:
        """Current ``(row, col)``."""
        return self._cell

    @property
    def uv(self) -> tuple[float, float]:
        """Current cell centre in continuous pixel coordinates ``(u, v) = (col + 0.5, row + 0.5)``."""
        return (self._cell[1] + 0.5, self._cell[0] + 0.5)

    def place(self, cell) -> None:
        """Put the robot on ``cell`` without moving (no steps counted)."""
        self._cell = check_cell(self.occupancy, cell)

    def follow(self, path) -> int:
        """Move along ``path`` (``int [N, 2]`` of ``(row, col)``, ``path[0]`` = current cell) to its end.

        The whole path is checked before the robot moves: every cell must be inside the map and not
        OCCUPIED (:class:`PoseError`), every move must go to one of the 8 neighbours (:class:`ValueError`),
        and a diagonal move may not squeeze between two OCCUPIED side cells, which would cross a 1-px
        diagonal wall (:class:`PoseError`). Returns the number of moves made (``N - 1``), added to
        :attr:`steps`.
        """
        p = np.asarray(path)
        if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 1:
            raise ValueError(f"a path is an int array [N >= 1, 2] of (row, col) cells, got shape {p.shape}")
        if not np.issubdtype(p.dtype, np.integer):
            if not (np.issubdtype(p.dtype, np.floating) and np.all(np.isfinite(p) & (np.mod(p, 1) == 0))):
                raise ValueError("path cells must be integers")
        p = p.astype(np.int64, copy=False)
        if (int(p[0, 0]), int(p[0, 1])) != self._cell:
            raise ValueError(f"path starts at {_rc(p[0])}, not at the robot's cell {self._cell}")
        occ = self.occupancy
        h, w = occ.shape
        rr, cc = p[:, 0], p[:, 1]
        outside = (rr < 0) | (rr >= h) | (cc < 0) | (cc >= w)
        if outside.any():
            k = int(np.argmax(outside))
            raise PoseError(f"path cell {k} (row {rr[k]}, col {cc[k]}) lies outside the {h}x{w} map")
        in_wall = occ[rr, cc] == OCCUPIED
        if in_wall.any():
            k = int(np.argmax(in_wall))
            raise PoseError(f"path cell {k} (row {rr[k]}, col {cc[k]}) lies inside a wall (OCCUPIED)")
        d = np.diff(p, axis=0)
        cheb = np.abs(d).max(axis=1) if len(d) else np.zeros(0, dtype=np.int64)
        bad = cheb != 1
        if bad.any():
            k = int(np.argmax(bad))
            raise ValueError(f"path move {k} from {_rc(p[k])} to {_rc(p[k + 1])} is not to an 8-neighbour")
        diag = (d[:, 0] != 0) & (d[:, 1] != 0)
        if diag.any():
            a, b = p[:-1][diag], p[1:][diag]
            squeeze = (occ[a[:, 0], b[:, 1]] == OCCUPIED) & (occ[b[:, 0], a[:, 1]] == OCCUPIED)
            if squeeze.any():
                k = int(np.flatnonzero(diag)[np.argmax(squeeze)])
                raise PoseError(f"path move {k} from {_rc(p[k])} to {_rc(p[k + 1])} crosses a diagonal wall")
        n_moves = len(d)
        n_diag = int(diag.sum())
        self.steps += n_moves
        self.distance_m += ((n_moves - n_diag) + math.sqrt(2.0) * n_diag) * self.resolution
        self._cell = (int(p[-1, 0]), int(p[-1, 1]))
        return n_moves
