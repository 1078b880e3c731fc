"""Goal selection of the graph strategies: which unvisited room next, and the cell to measure it from.

The next room (:func:`first_room`) is the nearest one on Ĝ^nav (C1) or the first of the best tour over all
of them (C2). Its goal cell (:func:`goal_cell`) is, in order: the reachable cell inside its unvisited
boxes nearest to its Ĝ^nav position (where two of them cross first, ``junction_goals``: one measurement
inside both); a cell in the last reachable door on the Ĝ^nav path to it that leads to a room not visited
yet (the measurement there shows what lies behind it); the reachable frontier cell within
``frontier_near_px`` of its boxes nearest to the position; with ``reach_near_px``, the reachable cell
within that distance of its boxes nearest to the position (A* cannot reach the room yet: the robot goes
as near as A*'s map lets it and measures there). Cells within ``revisit_px`` of a past measurement never
count, a door is approached once, the two last fallbacks ``max_frontier_tries`` times per room.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from boxmap.explore.strategies.room_visits import VisitLog
from boxmap.explore.strategies.tours import BIG, best_tour
from boxmap.geometry.pixel_boxes import box_cells, cells_near_points
from boxmap.pathing import frontier_cells


def room_reach_costs(cand, boxes_of, costs: np.ndarray) -> dict[int, float]:
    """Per candidate room: the path length on the accumulated map to its nearest reachable cell (inf)."""
    out = {}
    for g in cand:
        best = np.inf
        for b in boxes_of[g]:  # the boxes' own cells only: the cost of a room does not grow with the map
            part = costs[box_cells(b, costs.shape)]
            if part.size:
                best = min(best, float(part.min()))
        out[g] = best
    return out


def first_room(cand, targets, nav, uv, planner: str, max_exact: int, reach_cost=None) -> int:
    """The next room: nav distances (``planner="greedy"``, C1) or the first room of the best tour
    (``"rh"``, C2). A room that Ĝ^nav does not connect (a door the network missed) costs its path length on
    the accumulated map when it can be reached there, else ``BIG`` plus its straight-line distance (tried
    last)."""
    reach_cost = reach_cost or {}

    def cost(g):
        box, d = targets[g]
        if np.isfinite(d):
            return d
        if np.isfinite(reach_cost.get(g, np.inf)):
            return reach_cost[g]
        p = nav.pos[("box", box)]
        return BIG + float(np.hypot(p[0] - uv[0], p[1] - uv[1]))

    if planner == "greedy" or len(cand) == 1:
        return min(cand, key=lambda g: (cost(g), g))
    boxes = [targets[g][0] for g in cand]
    d = np.zeros((len(cand) + 1, len(cand) + 1))
    d[0, 1:] = [cost(g) for g in cand]
    d[1:, 0] = d[0, 1:]
    d[1:, 1:] = nav.distance_matrix(boxes)
    order, _ = best_tour(d, max_exact)
    return cand[order[0] - 1]


class Goal(NamedTuple):
    """A goal cell and its kind (``"room"``, ``"door"``, ``"frontier"``); ``cell`` None with kind
    ``"measured"`` (only spent options) or ``"unreachable"``. ``door``: the door box of a ``"door"`` goal."""

    cell: tuple[int, int] | None
    kind: str
    door: np.ndarray | None = None


class CellSearch:
    """The reachable cell of a mask nearest to a target, among those not near a past measurement.

    :attr:`spent` records that a mask had reachable cells, but only near past measurements."""

    def __init__(self, costs: np.ndarray, past: np.ndarray, revisit_px: float, target_uv):
        h, w = costs.shape
        self.shape = (h, w)
        self.reach = np.isfinite(costs)
        self.fresh = ~cells_near_points((h, w), past, revisit_px)
        self.tr, self.tc = float(target_uv[1]) - 0.5, float(target_uv[0]) - 0.5
        self.spent = False

    def nearest(self, mask: np.ndarray, count_spent: bool = True):
        ok = mask & self.reach
        if not ok.any():
            return None
        if not (ok & self.fresh).any():
            self.spent = self.spent or count_spent
            return None
        rr_, cc_ = np.nonzero(ok & self.fresh)
        k = int(np.argmin((rr_ - self.tr) ** 2 + (cc_ - self.tc) ** 2))
        return (int(rr_[k]), int(cc_[k]))

    def boxes_mask(self, boxes, grow: float = 0.0) -> np.ndarray:
        """Cells of the union of ``boxes``, each grown by ``grow`` px on every side."""
        m = np.zeros(self.shape, bool)
        for b in boxes:
            m[box_cells((b[0] - grow, b[1] - grow, b[2] + grow, b[3] + grow), self.shape)] = True
        return m


def _junction_mask(boxes, shape) -> np.ndarray:
    """Cells where two of ``boxes`` cross (an L or T room: a measurement there is inside both)."""
    both = np.zeros(shape, bool)
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            a, b = boxes[i], boxes[j]
            inter = (max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3]))
            if inter[2] > inter[0] and inter[3] > inter[1]:
                both[box_cells(inter, shape)] = True
    return both


def _room_cell(search: CellSearch, boxes, junction_goals: bool):
    cell = None
    if junction_goals and len(boxes) >= 2:  # a junction only seen from near past poses spends nothing
        cell = search.nearest(_junction_mask(boxes, search.shape), count_spent=False)
    if cell is None:
        cell = search.nearest(search.boxes_mask(boxes))
    return cell


def _door_cell(search: CellSearch, nav, box: int, topo, log: VisitLog, visited_groups: set[int]):
    """``(cell, door box)`` in the last door on the Ĝ^nav path to ``box`` worth a look, else
    ``(None, None)``."""
    for node in reversed(nav.path_from_robot(("box", box))):
        if not (isinstance(node, tuple) and node[0] == "door"):
            continue
        door = topo.doors[node[1]]
        if all(nav.group_of[r] in visited_groups for r in door.rooms):
            continue  # both sides already visited: nothing new behind it
        if log.n_tries([door.box], "door"):
            search.spent = True
            continue
        cell = search.nearest(search.boxes_mask([door.box], grow=1))
        if cell is not None:
            return cell, door.box
    return None, None


def goal_cell(nav, topo, log: VisitLog, box: int, boxes, costs: np.ndarray, past: np.ndarray,
              grid: np.ndarray | None, visited_groups: set[int], *, revisit_px: float, junction_goals: bool,
              max_frontier_tries: int, frontier_near_px: float | None,
              reach_near_px: float | None = None) -> Goal:
    """Where to measure next for the unvisited ``boxes`` of a room whose Ĝ^nav position is that of ``box``
    (the module docstring). ``costs``: path lengths on the accumulated map from the robot; ``past``: the
    measurement cells ``[P, 2]``; ``grid``: the map whose frontier cells the fallback takes (None: no
    frontier fallback); ``visited_groups``: the rooms visited."""
    search = CellSearch(costs, past, revisit_px, nav.pos[("box", box)])
    cell = _room_cell(search, boxes, junction_goals)
    if cell is not None:
        return Goal(cell, "room")
    cell, door = _door_cell(search, nav, box, topo, log, visited_groups)
    if cell is not None:
        return Goal(cell, "door", door)
    if grid is None:
        return Goal(None, "measured" if search.spent else "unreachable")
    if log.n_tries(boxes, "frontier") >= max_frontier_tries:
        return Goal(None, "measured")
    fr = frontier_cells(grid)
    if frontier_near_px is not None:  # a frontier far from the room does not show it
        fr &= search.boxes_mask(boxes, grow=float(frontier_near_px))
    cell = search.nearest(fr)
    if cell is not None:
        return Goal(cell, "frontier")
    if reach_near_px is not None:  # as near as A*'s map reaches: the scan there shows the way on
        cell = search.nearest(search.boxes_mask(boxes, grow=float(reach_near_px)))
        if cell is not None:
            return Goal(cell, "nearest reachable")
    return Goal(None, "measured" if search.spent else "unreachable")
