"""An occupancy map as a simulator world (:class:`~boxmap.world.raster.Raster`), and what a robot can reach.

:func:`map_world` goes map -> resampled map -> raster:

1. :func:`~.occupancy.resample` to the simulator's resolution (wall if any wall falls in a cell, labels by
   majority);
2. occupancy: the map's FREE cells are free, everything else OCCUPIED (a wall to the laser and the planner,
   as the outside of a floorplan is); the map's UNKNOWN cells are kept in :attr:`Raster.unknown`;
3. rooms (labelled maps): each label's free cells form a room region; regions under ``min_room_area`` are
   left out; each region becomes its maximal rectangles (:func:`~boxmap.geometry.rectangles.decompose_region`,
   as the floorplan readers do), and ``room_id`` marks the cells of those boxes (the Raster contract: the
   room whose box holds the cell);
4. doors (:func:`map_doors`): where two rooms meet through a gap, i.e. cells of two rooms that touch, or free
   unlabelled cells touching two rooms (a doorway between two labelled regions), grouped into openings by
   :func:`~.openings.find_openings`; each opening becomes the square door box straddling the wall between
   a box of each room (:func:`~.openings.door_box`), or, where no two boxes face each other within
   :data:`~boxmap.world.floorplan.MAX_WALL`, a square of the opening's width centred on it.

Unlabelled maps give a raster with no rooms and no doors. :func:`reachable_free` tells which free cells a
robot starting at a cell can ever see: the free cells 4-connected to it (the planner moves 8-connected
without cutting corners, which connects the same cells).
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from scipy.ndimage import find_objects

from boxmap.geometry.rectangles import boxes_iou, decompose_region
from boxmap.world.floorplan import MAX_WALL, Box, Floorplan, Room
from boxmap.world.formats.occupancy import OccupancyMap, resample
from boxmap.world.formats.openings import door_box, find_openings
from boxmap.world.grid import DEFAULT_RESOLUTION, FREE, OCCUPIED, UNKNOWN, GridSpec
from boxmap.world.raster import Raster, rasterize

_SHIFTS = ((0, 1), (1, 0), (0, -1), (-1, 0))


def map_world(
    m: OccupancyMap,
    resolution: float = DEFAULT_RESOLUTION,
    *,
    min_room_area: float = 0.5,
    max_boxes: int = 12,
    coverage: float = 0.98,
    min_box: float = 0.3,
    min_door: float = 0.3,
) -> Raster:
    """The simulator world of map ``m`` at ``resolution`` m/px (module docstring).

    Args:
        m: the map (any resolution; resampled when it differs from ``resolution``).
        min_room_area: labelled regions smaller than this (m², after resampling) are no room.
        max_boxes, coverage, min_box: :func:`decompose_region` parameters (``min_box`` in metres).
        min_door: openings narrower than this (metres) are no door.

    ``meta`` holds ``name``, ``path``, ``source`` (``"occupancy-map"``), ``map_resolution``,
    ``room_labels`` (the map label of each room index), ``room_iou`` (box-union IoU of each room's region),
    ``dropped_labels``, ``fallback_doors`` (doors not snapped between facing boxes) and ``unplaced_openings``.
    """
    r = m if math.isclose(m.resolution, resolution, rel_tol=1e-9) else resample(m, resolution)
    res = r.resolution
    spec = GridSpec(r.shape, res, r.origin)
    free = r.grid == FREE
    occ = np.where(free, FREE, OCCUPIED).astype(np.uint8)
    meta = {"name": m.name, "path": m.path, "source": "occupancy-map", "map_resolution": m.resolution}
    lab, boxes, box_room, rooms, labels, ious, dropped = _map_rooms(
        r, free, spec, min_room_area, {"max_boxes": max_boxes, "coverage": coverage}, min_box
    )
    door_px, door_rooms, info = map_doors(lab, free, rooms, spec, min_door)
    room_id = np.full(r.shape, -1, dtype=np.int16)
    for (u0, v0, u1, v1), k in zip(boxes, box_room, strict=True):
        room_id[v0:v1, u0:u1] = k
    meta.update({"room_labels": labels, "room_iou": ious, "dropped_labels": dropped, **info})
    return Raster(
        spec=spec,
        occupancy=occ,
        room_id=room_id,
        room_boxes=np.array(boxes, dtype=np.float64).reshape(-1, 4),
        room_box_room=np.array(box_room, dtype=np.int64),
        door_boxes=np.array(door_px, dtype=np.float64).reshape(-1, 4),
        door_rooms=np.array(door_rooms, dtype=np.int64).reshape(-1, 2),
        unknown=r.grid == UNKNOWN,
        meta=meta,
    )


def _map_rooms(r: OccupancyMap, free: np.ndarray, spec: GridSpec, min_room_area: float, decompose: dict,
               min_box: float):
    """Room regions (``lab``: room index, -1 elsewhere), pixel boxes ``(u0, v0, u1, v1)`` and their rooms,
    :class:`Room` s in metres, the map label, box-union IoU of each room, and the labels left out."""
    lab = np.full(r.shape, -1, dtype=np.int64)
    boxes, box_room, rooms, labels, ious, dropped = [], [], [], [], [], []
    if r.rooms is None:
        return lab, boxes, box_room, rooms, labels, ious, dropped
    res = spec.resolution
    min_side = max(1, int(round(min_box / res)))
    labels_free = np.where(free, r.rooms, 0)
    slices = find_objects(labels_free)
    for value in np.setdiff1d(np.unique(labels_free), [0]).tolist():
        rs, cs = slices[value - 1]
        region = labels_free[rs, cs] == value
        pboxes = decompose_region(region, min_side=min_side, **decompose)
        if region.sum() * res**2 < min_room_area or not pboxes:
            dropped.append(int(value))
            continue
        ious.append(round(boxes_iou(region, pboxes), 6))
        pboxes = [(r0 + rs.start, c0 + cs.start, r1 + rs.start, c1 + cs.start) for r0, c0, r1, c1 in pboxes]
        k = len(rooms)
        lab[rs, cs][region] = k
        boxes += [(c0, r0, c1, r1) for r0, c0, r1, c1 in pboxes]
        box_room += [k] * len(pboxes)
        world = spec.pixel_to_world(np.array(pboxes, dtype=np.float64)[:, [1, 0, 3, 2]].reshape(-1, 2, 2))
        rooms.append(Room(tuple(Box(*lo, *hi) for lo, hi in world)))
        labels.append(int(value))
    return lab, boxes, box_room, rooms, labels, ious, dropped


def _shifted(a: np.ndarray, dr: int, dc: int, fill) -> np.ndarray:
    """``a`` moved so that ``out[r, c] = a[r + dr, c + dc]`` (``fill`` beyond the border)."""
    out = np.full_like(a, fill)
    h, w = a.shape
    out[max(-dr, 0) : h - max(dr, 0), max(-dc, 0) : w - max(dc, 0)] = a[
        max(dr, 0) : h - max(-dr, 0), max(dc, 0) : w - max(-dc, 0)
    ]
    return out


def gap_cells(lab: np.ndarray, free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(door_mask, lab_without_contacts)``: where two rooms meet, for :func:`find_openings`.

    The door cells are the room cells 4-adjacent to a cell of another room (taken out of their rooms in
    the returned labels, so that an opening lies between the two) and the 4-connected pieces of free
    unlabelled cells that touch two rooms or more.
    """
    touch = np.zeros(lab.shape, dtype=bool)
    for dr, dc in _SHIFTS:
        nb = _shifted(lab, dr, dc, -1)
        touch |= (lab >= 0) & (nb >= 0) & (nb != lab)
    n, comp = cv2.connectedComponents((free & (lab < 0)).astype(np.uint8), connectivity=4)
    pairs = []
    for dr, dc in _SHIFTS:
        nb = _shifted(lab, dr, dc, -1)
        m = (comp > 0) & (nb >= 0)
        pairs.append(np.stack([comp[m], nb[m]], axis=1))
    pairs = np.unique(np.concatenate(pairs), axis=0)
    rooms_per_piece = np.bincount(pairs[:, 0], minlength=n) if len(pairs) else np.zeros(n, np.int64)
    bridging = rooms_per_piece >= 2
    bridging[0] = False
    lab2 = lab.copy()
    lab2[touch] = -1
    return touch | bridging[comp], lab2


def _openings(lab: np.ndarray, door_mask: np.ndarray, spec: GridSpec, min_door: float) -> list:
    """:func:`find_openings` piece by piece: each 8-connected piece of door cells in a crop reaching
    ``MAX_WALL`` beyond it (the farthest the scan for rooms goes), so the same openings in time linear in the
    map rather than in map x room pairs; sorted by room pair and centre."""
    res = spec.resolution
    pad = int(math.ceil(MAX_WALL / res)) + 2
    n, comp, stats, _ = cv2.connectedComponentsWithStats(door_mask.astype(np.uint8), connectivity=8)
    h, w = lab.shape
    out = []
    for k in range(1, n):
        x, y, bw, bh = (int(v) for v in stats[k, :4])
        r0, c0, r1, c1 = max(y - pad, 0), max(x - pad, 0), min(y + bh + pad, h), min(x + bw + pad, w)
        origin = tuple(spec.pixel_to_world([c0, r0]).tolist())
        out += find_openings(lab[r0:r1, c0:c1], comp[r0:r1, c0:c1] == k, res, origin, max_gap=MAX_WALL,
                             min_width=min_door)
    return sorted(out, key=lambda o: (o.rooms, o.center))


def map_doors(lab: np.ndarray, free: np.ndarray, rooms: list[Room], spec: GridSpec,
              min_door: float = 0.3) -> tuple[list, list, dict]:
    """Door pixel boxes, their room pairs and counts (``fallback_doors``, ``unplaced_openings``) for rooms
    ``rooms`` whose regions are ``lab`` (room index, -1 elsewhere) on the grid ``spec``."""
    info = {"fallback_doors": 0, "unplaced_openings": 0}
    if len(rooms) < 2:
        return [], [], info
    door_mask, lab2 = gap_cells(lab, free)
    openings = _openings(lab2, door_mask, spec, min_door)
    placed: list[tuple[Box, tuple[int, int]]] = []
    for op in openings:
        a, b = op.rooms
        box = door_box(rooms[a], rooms[b], op.center, op.width, op.axis, max_wall=MAX_WALL)
        if box is None:
            box = door_box(rooms[a], rooms[b], op.center, op.width, None, max_wall=MAX_WALL)
        if box is None:
            half = max(op.width, 2 * spec.resolution) / 2
            box = Box(op.center[0] - half, op.center[1] - half, op.center[0] + half, op.center[1] + half)
            info["fallback_doors"] += 1
        if any(pair == (a, b) and other.overlaps(box) for other, pair in placed):
            info["unplaced_openings"] += 1
            continue
        placed.append((box, (a, b)))
    return [spec.box_to_pixel(b.as_tuple()) for b, _ in placed], [p for _, p in placed], info


def world_graph(raster: Raster) -> dict:
    """The rooms and doors of a world in metres of the BoxMap frame (JSON-ready): ``rooms`` (``id``,
    ``label`` of the map when known, ``boxes`` ``[x0, y0, x1, y1]``), ``doors`` (``box``, ``rooms``) and
    ``adjacency`` (the room pairs a door joins)."""
    spec = raster.spec
    labels = raster.meta.get("room_labels", [])
    rooms = []
    for k in np.unique(raster.room_box_room).tolist():
        own = raster.room_boxes[raster.room_box_room == k]
        boxes = [np.round(spec.box_to_world(b), 6).tolist() for b in own]
        rooms.append({"id": k, "label": labels[k] if k < len(labels) else None, "boxes": boxes})
    doors = [{"box": np.round(spec.box_to_world(b), 6).tolist(), "rooms": [int(a) for a in p]}
             for b, p in zip(raster.door_boxes, raster.door_rooms, strict=True)]
    adjacency = sorted({tuple(sorted(int(a) for a in p)) for p in raster.door_rooms})
    return {"frame": "boxmap (x, y) = ROS map (x, -y), metres", "rooms": rooms, "doors": doors,
            "adjacency": [list(p) for p in adjacency]}


def reachable_free(world, start_rc) -> np.ndarray:
    """``bool [H, W]``: the free cells 4-connected to ``start_rc`` through free cells (what a robot starting
    there can reach and see; free space elsewhere is not counted). Empty when the start is not free.
    ``world``: a :class:`Raster` or its occupancy array."""
    free = np.asarray(getattr(world, "occupancy", world)) == FREE
    r, c = int(start_rc[0]), int(start_rc[1])
    if not (0 <= r < free.shape[0] and 0 <= c < free.shape[1]) or not free[r, c]:
        return np.zeros(free.shape, dtype=bool)
    _, comp = cv2.connectedComponents(free.astype(np.uint8), connectivity=4)
    return comp == comp[r, c]


def plan_map(plan: Floorplan, resolution: float = 0.05) -> OccupancyMap:
    """A floorplan as an occupancy map at ``resolution`` m/px: rooms and doors free, the rest wall; labels
    ``1 + room index`` on the cells of the room boxes (doors are 0)."""
    ras = rasterize(plan, resolution=resolution)
    rooms = (ras.room_id.astype(np.int32) + 1).clip(0)
    return OccupancyMap(ras.occupancy.copy(), resolution, ras.spec.origin, rooms, "", plan.name)
