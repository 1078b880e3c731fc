"""Which rooms of Ĝ^topo the graph strategies have visited, and what they tried for the others.

A room (a group of boxes joined without door, :attr:`boxmap.mapping.nav.NavGraph.groups`) is *visited* when
each of its boxes is: a box is visited when a measurement was taken with the robot inside it, when it is
exact (measured whole, ``exact_visited``), or, once another box of its room is, when ``seen_share`` of it
is known free on the accumulated map (one look along an L-shaped room may show the other arm, or not).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from boxmap.geometry.pixel_boxes import box_cells, cells_in_boxes, iou_np
from boxmap.world.grid import FREE


def boxes_visited(boxes: list[np.ndarray], inside: list[bool], grid: np.ndarray | None,
                  seen_share: float) -> list[bool]:
    """Per box of one room: measured from inside it (``inside``), or (the room entered) seen for
    ``seen_share``."""
    if not any(inside) or grid is None or seen_share >= 1:
        return list(inside)
    out = []
    for b, v in zip(boxes, inside, strict=True):
        if not v:
            cells = grid[box_cells(b, grid.shape)]
            v = cells.size > 0 and float((cells == FREE).mean()) >= seen_share
        out.append(bool(v))
    return out


@dataclass
class RoomsLeft:
    """Per room of Ĝ^nav (index into ``nav.groups``): what is left of it to visit."""

    left: list[list[int]]
    """Its box ids not visited yet."""
    boxes: list[list[np.ndarray]]
    """Those boxes (world pixels)."""
    visited: list[bool]
    """No box left."""


def rooms_left(topo, nav, poses, grid: np.ndarray, seen_share: float, exact_visited: bool) -> RoomsLeft:
    """What is left of each room of ``nav`` (see the module docstring) after the measurements at ``poses``."""
    ids = [k for grp in nav.groups for k in grp]
    inside = dict(zip(ids, cells_in_boxes(poses, [topo.rooms[k].box for k in ids]).any(axis=1).tolist(),
                      strict=True))  # every box against every pose at once
    box_seen = {}
    for grp in nav.groups:
        flags = boxes_visited([topo.rooms[k].box for k in grp], [inside[k] for k in grp], grid, seen_share)
        if exact_visited:  # measured whole: a measurement inside shows nothing new
            flags = [f or topo.rooms[k].exact for f, k in zip(flags, grp, strict=True)]
        box_seen.update(zip(grp, flags, strict=True))
    left = [[k for k in grp if not box_seen[k]] for grp in nav.groups]
    boxes = [[topo.rooms[k].box for k in ks] for ks in left]
    return RoomsLeft(left, boxes, [not ks for ks in left])


@dataclass
class VisitLog:
    """One episode's record of the rooms given up and the door / frontier goals issued (boxes matched by
    IoU, as the graph's boxes move from one prediction to the next)."""

    abandoned: list[np.ndarray] = field(default_factory=list)
    """Boxes of rooms whose options are all spent."""
    tries: list[tuple[np.ndarray, str]] = field(default_factory=list)
    """``(box, kind)`` per goal issued: a room (its first box) for ``"frontier"``, a door for ``"door"``."""

    def is_abandoned(self, boxes) -> bool:
        if not self.abandoned:
            return False
        ab = np.array(self.abandoned)
        return any((iou_np(b, ab)[0] >= 0.5).any() for b in boxes)

    def n_tries(self, boxes, kind: str) -> int:
        """How many ``kind`` goals were issued for this room ("frontier") or door ("door")."""
        prev = [b for b, k in self.tries if k == kind]
        if not prev:
            return 0
        prev = np.array(prev)
        return int(max((iou_np(b, prev)[0] >= 0.4).sum() for b in boxes))
