"""The shipped network tiled over a whole map: one world-frame graph Ĝ^topo from robot-sized crops.

1. **The network's grid** (:func:`network_grid`): the map resampled to the simulator's resolution
   (0.14 m/px): a cell is FREE when at least half of it is free and no wall falls in it, OCCUPIED when any
   wall does. For a ``complete`` map every non-free pixel within ``wall_ring_m`` of free space is wall
   (maps drawn in greys, such as the ipa ones, hold walls a ROS threshold would call unknown), and the rest
   is unknown (the outside, never measured by a robot).
2. **Tiles** (:func:`tile_centres`): a centre every ``stride_px`` cells in both axes, moved to the nearest
   free cell of its ``stride_px`` square (squares without free space are skipped), visited row by row.
3. **The graph** (:func:`network_graph`): at each centre the network sees the 128 × 128 crop of the grid in
   both input channels (the map before the measurement and the measurement are the same complete map) and
   :func:`boxmap.mapping.step.graph_step` refines its prediction on the crop and merges it into Ĝ^topo with
   exploration's own settings (``conf/mapping/``, ``conf/refine/``); at the end the graph is checked once
   against the whole map (:meth:`boxmap.mapping.topo.TopoGraph.consolidated`), as exploration's final map.
"""

from __future__ import annotations

import sys

import cv2
import numpy as np
from tqdm import tqdm

from boxmap.mapping.inputs import network_input
from boxmap.mapping.step import graph_step
from boxmap.mapping.topo import TopoGraph
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN


def network_grid(free: np.ndarray, resolution: float, net_resolution: float, complete: bool = True,
                 wall_ring_m: float = 0.3, occupied: np.ndarray | None = None) -> np.ndarray:
    """``uint8 [h, w]`` occupancy codes at ``net_resolution`` of a map whose ``free`` pixels (``bool [H, W]``
    at ``resolution`` m/px) are known; ``occupied`` marks its walls when the map is not ``complete``
    (module docstring, step 1). ``h = ceil(H * resolution / net_resolution)``, likewise ``w``."""
    free = np.asarray(free, dtype=bool)
    h, w = free.shape
    out_h = max(1, int(np.ceil(h * resolution / net_resolution - 1e-9)))
    out_w = max(1, int(np.ceil(w * resolution / net_resolution - 1e-9)))
    if complete:
        k = max(1, int(round(wall_ring_m / resolution)))
        near = cv2.dilate(free.astype(np.uint8), np.ones((2 * k + 1, 2 * k + 1), np.uint8)).astype(bool)
        wall = near & ~free
    else:
        wall = np.zeros_like(free) if occupied is None else np.asarray(occupied, dtype=bool)
    # pad to whole cells of the coarse grid, then average: area shares of free and wall per cell
    ph, pw = int(round(out_h * net_resolution / resolution)), int(round(out_w * net_resolution / resolution))
    pad = ((0, max(ph - h, 0)), (0, max(pw - w, 0)))
    fr = np.pad(free, pad)[:ph, :pw].astype(np.float32)
    wl = np.pad(wall, pad)[:ph, :pw].astype(np.float32)
    free_share = cv2.resize(fr, (out_w, out_h), interpolation=cv2.INTER_AREA)
    wall_share = cv2.resize(wl, (out_w, out_h), interpolation=cv2.INTER_AREA)
    grid = np.full((out_h, out_w), UNKNOWN, np.uint8)
    grid[free_share >= 0.5] = FREE
    grid[wall_share > 0] = OCCUPIED
    return grid


def tile_centres(grid: np.ndarray, stride_px: int) -> list[tuple[int, int]]:
    """Crop centres ``(row, col)`` over ``grid`` (module docstring, step 2)."""
    if stride_px < 1:
        raise ValueError(f"stride_px must be >= 1, got {stride_px}")
    h, w = grid.shape
    half = stride_px // 2
    out = []
    for r in range(half, h + half, stride_px):
        for c in range(half, w + half, stride_px):
            r0, c0 = max(r - half, 0), max(c - half, 0)
            square = grid[r0 : min(r - half + stride_px, h), c0 : min(c - half + stride_px, w)]
            ii, jj = np.nonzero(square == FREE)
            if len(ii) == 0:
                continue
            k = int(np.argmin((ii + r0 - r) ** 2 + (jj + c0 - c) ** 2))
            out.append((int(ii[k] + r0), int(jj[k] + c0)))
    return out


def network_graph(grid: np.ndarray, predictor, stride_px: int = 32, topo_kwargs: dict | None = None,
                  refine_kwargs: dict | None = None, consolidate: bool = True,
                  progress: bool = True) -> TopoGraph:
    """Ĝ^topo of a whole ``grid`` (module docstring, step 3). ``predictor``: ``predict(inputs, pose_rc) ->
    CropPrediction`` (:mod:`boxmap.mapping.predictors`)."""
    topo = TopoGraph(tuple(grid.shape), **(topo_kwargs or {}))
    for rc in tqdm(tile_centres(grid, stride_px), desc="segment", unit="tile", disable=not progress,
                   file=sys.stderr, dynamic_ncols=True):
        inputs = network_input(grid, grid, rc, topo.crop_size)
        graph_step(topo, predictor, inputs, rc, grid, True, refine_kwargs, check_map=grid)
    return topo.consolidated(grid) if consolidate else topo
