"""Walls between the rooms of a rendered graph (:attr:`boxmap.mapping.topo.TopoGraph.room_walls`).

The rendering of Ĝ^topo draws every room box free and a ring of walls around their union, so where the
boxes of two different rooms touch or overlap (the network's edges are a pixel or two off, and a room's
wall is two or three pixels thick) the map shows no wall between the rooms, and the TSDF of the final map
loses the wall. :func:`room_walls` finds the cells where two rooms meet: each box is painted with its
room's label, the larger boxes first, so that a smaller box owns its overlap with a larger one (a box
that spans two rooms is the one more likely wrong), and a cell whose left or upper neighbour carries
another room's label is wall.
"""

from __future__ import annotations

import numpy as np

from boxmap.geometry.pixel_boxes import box_cells


def room_labels(graph, shape) -> np.ndarray:
    """``int32 [H, W]``: 1 + the index of the room (:meth:`~boxmap.mapping.topo.TopoGraph.room_groups`)
    whose box holds each cell, 0 outside every box; larger boxes painted first."""
    group = {k: n + 1 for n, grp in enumerate(graph.room_groups()) for k in grp}
    lab = np.zeros(shape, dtype=np.int32)
    area = {k: float((r.box[2] - r.box[0]) * (r.box[3] - r.box[1])) for k, r in graph.rooms.items()}
    for k in sorted(graph.rooms, key=lambda k: (-area[k], k)):
        lab[box_cells(graph.rooms[k].box, shape)] = group[k]
    return lab


def room_walls(graph, shape) -> np.ndarray:
    """``bool [H, W]``: the cells where the boxes of two different rooms of ``graph`` meet (one pixel)."""
    lab = room_labels(graph, tuple(shape))
    wall = np.zeros(lab.shape, dtype=bool)
    for a, b, w in ((lab[:, :-1], lab[:, 1:], wall[:, 1:]), (lab[:-1, :], lab[1:, :], wall[1:, :])):
        w |= (a > 0) & (b > 0) & (a != b)
    return wall
