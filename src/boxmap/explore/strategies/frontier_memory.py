"""Open frontiers the robot has seen and left, kept until something explains them (``frontier_memory``).

In ``paper`` and ``compact`` modes the frontiers a graph strategy looks at are those of M̂_topo ⊕ M_laser:
the rendered graph with the current scan over it. A frontier the scan showed (a corridor running on out of
range, a doorway the network drew no room behind) is forgotten as soon as the robot measures elsewhere, so in
a building larger than one scan the robot stops with whole wings unseen. :class:`FrontierMemory` keeps each
open frontier's cells (a few cells per frontier: the size of the graph's own records, not of the map) until
the robot has measured within ``revisit_px`` of it, or a later scan shows its goal cell with no unknown
beside it. The remembered frontiers join the open frontiers of the tour and the finishing rule, through the
same filter (:func:`.graph_frontiers.open_frontiers`: a room measured whole or a known room box hides
them, a room still to visit hides them while it is).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from boxmap.geometry.pixel_boxes import cells_in_boxes, cells_near_points
from boxmap.pathing import Frontier, find_frontiers, frontier_cells
from boxmap.world.grid import UNKNOWN


@dataclass
class FrontierMemory:
    """The remembered open frontiers (:class:`~boxmap.pathing.frontiers.Frontier` objects)."""

    frontiers: list = field(default_factory=list)
    remembered: list = field(default_factory=list)
    """Those of :attr:`frontiers` that are not this decision's own (seen earlier, not explained yet)."""

    def update(self, open_now, local: np.ndarray, view: np.ndarray, past, revisit_px: float,
               near_px: float = 2.0, seen_share: float = 0.5) -> None:
        """Forget what is explained, then remember ``open_now`` (this decision's open frontiers).

        A remembered frontier is explained when a measurement was taken within ``revisit_px`` of one of its
        cells, when the scan ``local`` knows ``seen_share`` of its cells and ``view`` (M̂_topo ⊕ M_laser)
        shows no unknown beside them, or when a frontier of ``open_now`` passes within ``near_px`` of its
        goal (that one stands for it)."""
        if not self.frontiers:
            self.remembered, self.frontiers = [], list(open_now)
            return
        measured = cells_near_points(view.shape, past, revisit_px)
        edge = frontier_cells(view)
        now = np.concatenate([f.cells for f in open_now]).astype(np.float64) if open_now else np.zeros((0, 2))
        keep = []
        for f in self.frontiers:
            g = np.asarray(f.goal, dtype=np.float64)
            r, c = f.cells[:, 0], f.cells[:, 1]
            if measured[r, c].any():
                continue
            if np.mean((local[r, c] != UNKNOWN) & ~edge[r, c]) >= seen_share:
                continue
            if len(now) and np.abs(now - g).max(axis=1).min() <= near_px:
                continue
            keep.append(f)
        self.remembered = keep
        self.frontiers = keep + list(open_now)

    def nbytes(self) -> int:
        """Bytes to keep them: two ``uint16`` per cell."""
        return int(sum(4 * f.size for f in self.frontiers))


def scan_range_frontiers(local: np.ndarray, pose_rc, range_px: float, min_size: int,
                         margin: float = 3.0, frontiers: list | None = None) -> list:
    """The frontiers of the scan's own map ``local`` where its beams ran out of range, cut to their cells
    within ``margin`` of ``range_px`` from the pose (at least ``min_size`` of them): the free space goes on
    there, whatever a box says. The rest of such a segment is the side of a beam's shadow, often nearer,
    where a box may well explain it. ``frontiers``: those of ``local``, when already found."""
    p = np.asarray(pose_rc, dtype=np.float64)
    out = []
    for f in find_frontiers(local, min_size=min_size) if frontiers is None else frontiers:
        far = np.hypot(*(f.cells.astype(np.float64) - p).T) >= range_px - margin
        if far.sum() >= min_size:
            out.append(f if far.all() else Frontier.of_cells(f.cells[far]))
    return out


def hypothesis_frontiers(frontiers: list, boxes, poses) -> list:
    """Those of the scan's ``frontiers`` whose goal lies in one of the room ``boxes`` (world pixels) that no
    measurement of ``poses`` was taken in: only the network's hypothesis of a room there explains them (the
    rendered graph draws it as free space). Remembered, they stay hidden while that room is still to visit
    and come back as open frontiers if a later prediction drops the room."""
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    if not len(b) or not frontiers:
        return []
    b = b[~cells_in_boxes(poses, b).any(axis=1)]  # the boxes no measurement was taken in
    goals = cells_in_boxes([f.goal for f in frontiers], b).any(axis=0)
    return [f for f, g in zip(frontiers, goals, strict=True) if g]
