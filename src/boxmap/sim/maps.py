"""The accumulated (global) occupancy map and coverage.

:class:`GlobalMap` holds only the measurements integrated into it (the paper's frontier baselines
integrate a scan only when a frontier is reached). Update rule: **the latest observation of a cell wins**.
Every known cell (FREE or OCCUPIED) of an integrated local map overwrites the global cell; UNKNOWN cells
leave it alone. Within one scan the local map already resolves conflicts with OCCUPIED winning (a beam
grazing a hit cell of another beam does not mark it FREE, see :mod:`boxmap.sim.laser`), so OCCUPIED is
never downgraded to FREE by the same scan; a later scan that sees through a cell (which on a static
ground-truth grid only happens with range noise) does overwrite it.
"""

from __future__ import annotations

import numpy as np

from boxmap.world.grid import FREE, UNKNOWN


class GlobalMap:
    """An occupancy map of shape ``(rows, cols)`` in the world frame, UNKNOWN until measured.

    Attributes:
        grid: ``uint8 [rows, cols]`` occupancy codes.
        n_updates: number of local maps integrated.
    """

    def __init__(self, shape: tuple[int, int]):
        rows, cols = (int(s) for s in shape)
        if rows <= 0 or cols <= 0:
            raise ValueError(f"map shape must be positive, got {tuple(shape)}")
        self.grid = np.zeros((rows, cols), dtype=np.uint8)
        self.n_updates = 0

    @property
    def shape(self) -> tuple[int, int]:
        return self.grid.shape

    @property
    def known_mask(self) -> np.ndarray:
        """``bool [rows, cols]``: cells measured FREE or OCCUPIED."""
        return self.grid != UNKNOWN

    @property
    def memory_bytes(self) -> int:
        """Bytes of the stored grid (one byte per cell)."""
        return int(self.grid.nbytes)

    def reset(self) -> None:
        self.grid.fill(UNKNOWN)
        self.n_updates = 0

    def integrate(self, local_world: np.ndarray) -> None:
        """Overwrite the cells ``local_world`` (world frame, same shape) knows; see the module docstring."""
        local = np.asarray(local_world)
        if local.shape != self.grid.shape:
            raise ValueError(f"local map shape {local.shape} differs from the global map's {self.grid.shape}")
        np.copyto(self.grid, local, where=local != UNKNOWN, casting="unsafe")
        self.n_updates += 1

    def integrate_crop(self, local: np.ndarray, center_rc) -> None:
        """Integrate a robot-centred crop at ``center_rc``.

        Crop cell ``(size//2, size//2)`` lands on world cell ``center_rc``; parts outside the map are dropped.
        """
        local = np.asarray(local)
        if local.ndim != 2 or local.shape[0] != local.shape[1]:
            raise ValueError(f"a crop must be square and 2-D, got shape {local.shape}")
        size = local.shape[0]
        h, w = self.grid.shape
        r0, c0 = int(center_rc[0]) - size // 2, int(center_rc[1]) - size // 2
        sr0, sr1 = max(r0, 0), min(r0 + size, h)
        sc0, sc1 = max(c0, 0), min(c0 + size, w)
        if sr0 < sr1 and sc0 < sc1:
            src = local[sr0 - r0 : sr1 - r0, sc0 - c0 : sc1 - c0]
            np.copyto(self.grid[sr0:sr1, sc0:sc1], src, where=src != UNKNOWN, casting="unsafe")
        self.n_updates += 1


def free_coverage(global_grid: np.ndarray, gt_occupancy: np.ndarray) -> float:
    """Share of the ground truth's FREE cells that ``global_grid`` knows as FREE, in ``[0, 1]``.

    A ground truth without free cells has coverage 1.0 (nothing to explore).
    """
    g, gt = np.asarray(global_grid), np.asarray(gt_occupancy)
    if g.shape != gt.shape:
        raise ValueError(f"map shape {g.shape} differs from the ground truth's {gt.shape}")
    gt_free = gt == FREE
    n = int(gt_free.sum())
    if n == 0:
        return 1.0
    return float(np.count_nonzero(gt_free & (g == FREE)) / n)
