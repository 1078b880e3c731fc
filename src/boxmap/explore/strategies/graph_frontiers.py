"""Frontiers the graph does not explain, for the graph strategies: looked at on the way (``tour_frontiers``)
and when no room is left to visit (``finish_frontiers``), so that a room the network has not predicted is
found by looking (the next prediction puts it in the graph)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from boxmap.explore.episode import Decision, EpisodeState
from boxmap.explore.strategies.frontier import choose_frontier, reachable_cell
from boxmap.geometry.pixel_boxes import box_cells, cells_in_boxes
from boxmap.pathing import find_frontiers, frontier_rewards
from boxmap.world.grid import UNKNOWN


def known_share_of(box, grid: np.ndarray) -> float:
    """Share of the cells of ``box`` (world pixels) not UNKNOWN on ``grid``."""
    return float((grid[box_cells(box, grid.shape)] != UNKNOWN).mean())


def _out_of_range(f, far, range_px: float | None) -> bool:
    """The laser ran out of range at frontier ``f``: within 3 px of ``range_px`` from every pose of ``far``
    (a :class:`scipy.spatial.cKDTree` of the poses, or None when there are none)."""
    if range_px is None or far is None:
        return False
    d, _ = far.query(f.cells.astype(np.float64), k=1)
    return bool((d >= range_px - 3.0).any())


def _measured_in(f, b: np.ndarray, far: np.ndarray, range_px: float | None) -> bool:
    """Whether a pose of ``far [P, 2]`` lies in one of the boxes ``b [K, 4]`` and the laser reached all of
    frontier ``f`` from it: the box is spanned from anywhere inside, or ``f`` lies within range of that
    pose."""
    if not len(far) or not len(b):
        return False
    pose_in = cells_in_boxes(far, b)  # [K, P]
    if range_px is None:
        return bool(pose_in.any())
    spanned = np.hypot(b[:, 2] - b[:, 0], b[:, 3] - b[:, 1]) <= range_px
    if (pose_in & spanned[:, None]).any():
        return True
    return _reached_from(f, far[pose_in.any(axis=0)], range_px)  # only poses inside a box reach it from there


def _reached_from(f, poses: np.ndarray, range_px: float) -> bool:
    """Whether one pose of ``poses [P, 2]`` has every cell of frontier ``f`` within ``range_px - 3``."""
    d = np.hypot(*(f.cells[:, None, :].astype(np.float64) - poses[None]).transpose(2, 0, 1)).max(axis=0)
    return bool((d <= range_px - 3.0).any())


def _on_fringe(f, lived: np.ndarray, far: np.ndarray, range_px: float | None, fringe_px: float) -> bool:
    """Whether frontier ``f``'s goal lies within ``fringe_px`` of a box of ``lived [N, 4]`` (the boxes a pose
    of ``far [P, 2]`` lies in), and every cell of ``f`` lies within ``range_px - 3`` of one pose inside such
    a box: the laser saw it from inside the room, and the graph's box leaves it out (a curved or slanted
    wall)."""
    if range_px is None or not len(lived):
        return False
    grown = lived + np.array([-fringe_px, -fringe_px, fringe_px, fringe_px])
    near = lived[cells_in_boxes([f.goal], grown)[:, 0]]
    return bool(len(near)) and _reached_from(f, far[cells_in_boxes(far, near).any(axis=0)], range_px)


def open_frontiers(topo, grid: np.ndarray, *, min_size: int, edge_px: float, known_share: float,
                   unvisited=(), poses=(), range_px: float | None = None, extra=(), found=None,
                   fringe_px: float = 0.0, facing=()) -> list:
    """Frontiers of at least ``min_size`` cells that the graph ``topo`` does not explain: not inside an exact
    room, not deeper than ``edge_px`` inside a room box known for ``known_share`` (a shadow in a room
    already seen; new rooms lie beyond the rooms' walls, and a doorway not yet seen through is a frontier on
    a room's edge), and not within ``edge_px`` of a box in ``unvisited`` (visiting that room will show it).
    A frontier where the laser ran out of range (within 3 px of ``range_px`` from every pose of ``poses``)
    is open space, whatever the boxes say, unless a room measured whole holds it. ``extra``: frontiers seen
    earlier (:mod:`.frontier_memory`), hidden by a room still to visit, and by a room box measured from
    inside (a pose of ``poses`` in it) and spanned by the laser from anywhere inside (its diagonal within
    ``range_px``; a corridor is not) unless the laser ran out of range at it (on ``grid`` a box far from
    the scan is known because it is drawn, not because it was seen, and the ring drawn around a box can make
    it look measured whole). ``found``: ``find_frontiers(grid, min_size=min_size)`` when already made.
    ``fringe_px`` > 0: what is left is also hidden on a measured room's fringe (:func:`_on_fringe`).
    ``facing``: frontiers that a wall the graph draws and the scan did not see closes on ``grid``
    (:meth:`.views.DecisionViews.facing_frontiers`): they face out of their box (a doorway seen at a
    grazing angle, not a shadow in the room), a known box does not hide them; the other rules hold."""
    frontiers = find_frontiers(grid, min_size=min_size) if found is None else found
    m = edge_px
    rooms = list(topo.rooms.values())
    boxes = np.array([r.box for r in rooms], dtype=np.float64).reshape(-1, 4)
    exact = np.array([bool(r.exact) for r in rooms], dtype=bool)
    inner = boxes + np.array([m, m, -m, -m])
    pending = np.array([np.asarray(b, dtype=np.float64) for b in unvisited]).reshape(-1, 4) \
        + np.array([-m, -m, m, m])
    far = np.array(poses, dtype=np.float64).reshape(-1, 2)
    tree = cKDTree(far) if len(far) and range_px is not None else None  # nearest pose of a frontier cell
    known: dict[int, float] = {}  # the known share of a box, measured only for boxes holding a frontier

    def share(k: int) -> float:
        if k not in known:
            known[k] = known_share_of(rooms[k].box, grid)
        return known[k]

    def kept(fs, seen_now: bool, faces: bool = False) -> list:
        goals = [f.goal for f in fs]  # every frontier against every box at once: [boxes, frontiers]
        pend, in_box, deep = (cells_in_boxes(goals, b) for b in (pending, boxes, inner))
        return [f for i, f in enumerate(fs)
                if not pend[:, i].any() and not hidden(f, seen_now, in_box[:, i], deep[:, i] & ~exact, faces)]

    def hidden(f, seen_now: bool, in_box: np.ndarray, deep: np.ndarray, faces: bool = False) -> bool:
        if not seen_now:
            return _measured_in(f, boxes[in_box], far, range_px) and not _out_of_range(f, tree, range_px)
        if (exact & in_box).any():
            return True
        if _out_of_range(f, tree, range_px):
            return False
        if faces:
            return False
        return any(share(int(k)) >= known_share for k in np.nonzero(deep)[0])

    out = kept(frontiers, True) + kept(extra, False) + (kept(list(facing), True, True) if facing else [])
    if fringe_px <= 0:
        return out
    lived = boxes[cells_in_boxes(far, boxes).any(axis=1)]  # boxes a measurement was taken in
    return [f for f in out if not _on_fringe(f, lived, far, range_px, fringe_px)]


def unseen_where_standing(frontiers, boxes, pose, scan: np.ndarray, known_share: float) -> list:
    """Those of the scan's own ``frontiers`` whose goal lies in a room box (``boxes [K, 4]``, world pixels)
    that the robot stands in (``pose``, a world cell) and that the scan ``scan`` knows less than
    ``known_share`` of: on M̂_topo ⊕ M_laser such a box draws free space over what the scan taken inside it
    did not see (a wall the network's box runs past, a doorway at a grazing angle), and no frontier shows."""
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    if not len(b) or not frontiers:
        return []
    b = b[cells_in_boxes([pose], b)[:, 0]]
    b = b[[known_share_of(x, scan) < known_share for x in b]]
    if not len(b):
        return []
    goals = cells_in_boxes([f.goal for f in frontiers], b).any(axis=0)
    return [f for f, g in zip(frontiers, goals, strict=True) if g]


def nearest_frontier(frontiers, costs: np.ndarray, past: np.ndarray, revisit_px: float) -> tuple | None:
    """``(cell, path length)`` of the nearest reachable one of ``frontiers`` (``costs``: path lengths from
    the robot) not within ``revisit_px`` of a past measurement ``past [P, 2]``, or None."""
    best = None
    for f in frontiers:
        cell = reachable_cell(f.cells, f.goal, costs)
        if cell is None:
            continue
        if len(past) and np.hypot(*(past - np.array(cell)).T).min() <= revisit_px:
            continue
        c = float(costs[cell])
        if best is None or c < best[1]:
            best = (cell, c)
    return best


def finishing_frontier(state: EpisodeState, frontiers, stop: Decision, lam: float,
                       revisit_px: float, gain_map: np.ndarray | None = None,
                       costs: np.ndarray | None = None, near_px: int = 0) -> Decision:
    """With no room left to visit: the best of the open ``frontiers`` by C3's reward and rules
    (:func:`.frontier.choose_frontier`), or ``stop`` when none is left (or reachable). The information
    gain is counted on ``gain_map`` (None: the accumulated map); ``costs``: the path lengths to reach
    them by (None: on the accumulated map); ``near_px``: how near a frontier A*'s map must reach
    (:func:`.frontier.reachable_cell`: the frontiers of M̂_topo ⊕ M_laser may lie where that map is
    unknown, a doorway into unknown space the rendered graph shows)."""
    if not frontiers:
        return stop
    grid = state.map.grid if gain_map is None else gain_map
    rewards = frontier_rewards(grid, frontiers, state.robot.cell, lam=lam, radius_px=64.0)
    d = choose_frontier(state, frontiers, rewards, revisit_px, info=dict(stop.info or {}), costs=costs,
                        near_px=near_px)
    if d.goal is None:
        return stop
    d.info.update(goal_kind="frontier (graph exhausted)")
    return d
