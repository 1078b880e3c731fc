"""Ĝ^topo checked once against a whole accumulated map at the episode's end
(:meth:`boxmap.mapping.topo.TopoGraph.consolidated`): rooms the map shows whole, measured openings doors."""

from __future__ import annotations

import copy

import numpy as np

from boxmap.geometry.pixel_boxes import box_cells, box_center, intersection_np, iou_np
from boxmap.mapping.openings import boxes_joined_by_door, door_openings, points_across_door
from boxmap.mapping.topo_nodes import RoomBox
from boxmap.mapping.whole_rooms import closed_rooms, trim_out
from boxmap.world.grid import FREE


def consolidated(g, grid: np.ndarray, match_iou: float = 0.8, min_seen_free: float = 0.05,
                 max_boxes: int = 16, coverage: float = 0.97):
    """A copy of the graph ``g`` (a :class:`~boxmap.mapping.topo.TopoGraph`) checked once against a whole
    accumulated map ``grid``.

    Per crop, the refinement can only make a room exact when the crop shows it whole; here every room the
    map shows whole (:func:`~boxmap.mapping.whole_rooms.closed_rooms` on the whole map, doors shut at
    their measured openings; ``max_boxes`` and ``coverage`` as there) becomes exact: a stored box that
    matches one (IoU >= ``match_iou``) takes its box and keeps its id and doors, the others are added;
    non-exact boxes are then trimmed out of the exact ones (:func:`~boxmap.mapping.whole_rooms.trim_out`)
    or dropped when mostly inside one or when less than ``min_seen_free`` of what is left was seen free
    (the rule of the labels); every measured opening between two rooms of the graph becomes a door
    (:func:`~boxmap.mapping.openings.door_openings`, paired by
    :func:`~boxmap.mapping.openings.boxes_joined_by_door`) unless one joins them there already; then the
    same-room edges and the door check are decided again. Boxes in unmeasured space stay what the network
    said. Up to 16 boxes covering 97% of a room are accepted here (a crop takes 3, exactly): a slanted
    wall of a real plan is a staircase.
    """
    grid = np.asarray(grid)
    if grid.shape != tuple(g.shape):
        raise ValueError(f"map shape {grid.shape} is not the graph's {tuple(g.shape)}")
    g = copy.deepcopy(g)
    dboxes, axes, walls = door_openings(grid)
    closed = closed_rooms(grid, walls, max_boxes=max_boxes, coverage=coverage)
    exact_ids = _take_closed_rooms(g, closed, match_iou)
    _trim_out_of_exact(g, exact_ids, grid, min_seen_free)
    for k in [k for k, d in g.doors.items() if d.rooms[0] not in g.rooms or d.rooms[1] not in g.rooms]:
        del g.doors[k]
    _doors_at_openings(g, dboxes, axes)
    g.link_same_room(grid)
    g.check_doors(grid)
    return g


def _take_closed_rooms(g, closed: np.ndarray, match_iou: float) -> list[int]:
    """Each closed room replaces the stored box matching it best (IoU >= ``match_iou``), or is added, as an
    exact room; returns their ids."""
    exact_ids = []
    for c in closed:
        ids = [k for k in g.rooms if k not in exact_ids]
        if ids:
            iou = iou_np(c, np.array([g.rooms[k].box for k in ids]))[0]
            j = int(np.argmax(iou))
            if iou[j] >= match_iou:
                r = g.rooms[ids[j]]
                g.rooms[ids[j]] = RoomBox(c.copy(), r.score, r.updated, True)
                exact_ids.append(ids[j])
                continue
        exact_ids.append(g.add_room(c, 1.0, True))
    return exact_ids


def _trim_out_of_exact(g, exact_ids: list[int], grid: np.ndarray, min_seen_free: float) -> None:
    """The other boxes trimmed out of the exact rooms, or dropped when mostly inside one or barely seen."""
    exact = np.array([g.rooms[k].box for k in exact_ids]).reshape(-1, 4)
    for k in [k for k in g.rooms if k not in exact_ids]:
        r = g.rooms[k]
        if r.exact:
            # measured whole in a crop but not on the whole map (the map since grew past it): the
            # whole map's rooms win where they overlap
            inter = intersection_np(r.box, exact)[0] if len(exact) else np.zeros(0)
            if not len(inter) or inter.max() <= 0:
                continue
        t = trim_out(r.box, exact, g.min_side_px) if len(exact) else r.box
        cells = grid[box_cells(t, grid.shape)] if t is not None else np.zeros(0)
        if t is None or cells.size == 0 or (cells == FREE).mean() < min_seen_free:
            del g.rooms[k]  # mostly a room seen whole, or nothing of it seen (the labels' rule)
        else:
            r.box = np.asarray(t, dtype=np.float64)


def _doors_at_openings(g, dboxes: np.ndarray, axes: np.ndarray) -> None:
    """Every measured opening between two rooms of ``g`` is their door: it moves the doors of that pair
    near it onto the opening, or is added."""
    ids = sorted(g.rooms)
    boxes = np.array([g.rooms[k].box for k in ids]).reshape(-1, 4)
    for box, axis in zip(dboxes, axes, strict=True):
        i, j = boxes_joined_by_door(boxes, *points_across_door(box, int(axis)))
        if i < 0:
            continue
        pair = (min(ids[i], ids[j]), max(ids[i], ids[j]))
        near = [d for d in g.doors.values() if d.rooms == pair and
                np.abs(box_center(d.box) - box_center(box)).max() <= max(box[2] - box[0], 3.0)]
        if near:
            for d in near:
                d.box = np.asarray(box, dtype=np.float64).copy()
        else:
            g.add_door(box, pair)
