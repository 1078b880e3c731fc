"""A floorplan from a label image: the pipeline every raster-based reader (HouseExpo, RPLAN PNG, House-GAN++,
R2V) ends in.

1. a *label image* (``int``, ``-1`` where no room is, ``0..n-1`` room indices) and a *door mask* (pixels,
   outside every room, that open the wall between two rooms) on a grid of known resolution and origin;
2. :func:`~boxmap.geometry.rectangles.decompose_region` turns each room's pixel region into a few
   overlapping axis-aligned boxes (greedy maximal rectangles), measuring the error as the IoU of the union
   of the boxes against the region;
3. :func:`~.openings.find_openings` finds, for each door pixel, the nearest room on either side of it
   across a wall (scanning left/right and up/down through at most ``max_gap`` non-room pixels), groups the
   pixels by the pair of rooms and into connected pieces: one opening per piece, with its centre, width
   and the wall's orientation;
4. :func:`~.openings.door_box` snaps each opening to a square door box straddling the wall between a box
   of each room, so that it passes :meth:`Floorplan.validate`;
5. :func:`plan_from_labels` assembles the :class:`Floorplan`: rooms no chain of doors reaches from the
   largest connected group of rooms are dropped (listed in ``meta["dropped_rooms"]``) because the plan
   must be connected; ``meta["conversion_error"]`` is ``1 - IoU`` of the plan's rasterised free space
   against the source's free space on the same grid, ``meta["room_iou"]`` the per-room box-union IoU.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from boxmap.errors import FormatError
from boxmap.geometry.rectangles import boxes_iou, decompose_region, iou
from boxmap.world.floorplan import MAX_WALL, Box, Door, Floorplan, Room
from boxmap.world.formats.common import build_plan
from boxmap.world.formats.openings import Opening, door_box, find_openings
from boxmap.world.grid import FREE, GridSpec
from boxmap.world.raster import rasterize


def plan_from_labels(
    path,
    labels: np.ndarray,
    categories: Sequence[str],
    door_mask: np.ndarray,
    resolution: float,
    origin: tuple[float, float] = (0.0, 0.0),
    *,
    source: str,
    name: str = "",
    free_mask: np.ndarray | None = None,
    openings: Sequence[Opening] | None = None,
    max_boxes: int = 8,
    coverage: float = 0.98,
    min_box: float = 0.3,
    min_room_area: float = 0.5,
    min_door: float = 0.3,
    max_door: float | None = None,
    max_gap: float = MAX_WALL,
    meta: dict | None = None,
) -> Floorplan:
    """A plan from a label image: rooms from its regions, doors from its openings, then build (module doc).

    Args:
        path: the source file, for messages and ``meta["path"]``.
        labels: ``int [H, W]``, ``-1`` outside rooms, else an index into ``categories``.
        categories: category of each label.
        door_mask: ``bool [H, W]`` door pixels (only those outside rooms count).
        resolution, origin: the grid frame of ``labels`` (metres per pixel, world position of pixel
            (0, 0)'s corner).
        source: format name for ``meta["source"]``.
        free_mask: the source's free space for ``meta["conversion_error"]`` (default: rooms and doors).
        openings: precomputed openings (default :func:`find_openings` on ``labels`` and ``door_mask``).
        max_boxes, coverage, min_box: :func:`decompose_region` parameters (``min_box`` in metres).
        min_room_area: rooms smaller than this (m²) are dropped.
        min_door: openings narrower than this (metres) are ignored.
        max_door: cap on a door's side (metres), ``None`` for no cap.
        max_gap: widest wall a door may cross (metres).
        meta: extra provenance merged into the plan's ``meta``.
    """
    labels = np.asarray(labels)
    door_mask = np.asarray(door_mask, dtype=bool)
    min_side = max(1, int(round(min_box / resolution)))
    decompose = {"max_boxes": max_boxes, "coverage": coverage, "min_side": min_side}
    rooms, room_iou, label_of, dropped = _rooms_from_labels(
        labels, categories, resolution, origin, min_room_area, decompose
    )
    if not rooms:
        raise FormatError(path, "no room could be recovered")
    if openings is None:
        openings = find_openings(labels, door_mask, resolution, origin, max_gap=max_gap, min_width=min_door)
    doors, unplaced = _place_doors(rooms, label_of, openings, min_door, max_door, max_gap)
    rooms, doors, room_iou, lost = _keep_connected(rooms, doors, room_iou)
    plan = build_plan(path, rooms, doors, name)
    src_free = (labels >= 0) | door_mask if free_mask is None else np.asarray(free_mask, dtype=bool)
    info = _provenance(plan, path, source, labels.shape, resolution, origin, src_free, room_iou)
    info.update({"dropped_rooms": dropped + lost, "unplaced_openings": unplaced})
    info.update(meta or {})
    plan.meta.update(info)
    return plan


def _rooms_from_labels(labels, categories, resolution, origin, min_room_area, decompose):
    """Rooms (boxes in metres) of the label image's regions, with each region's box-union IoU, its label,
    and notes on the regions dropped as too small or too narrow for a box."""
    ox, oy = origin
    dropped: list[dict] = []
    rooms: list[Room] = []
    room_iou: list[float] = []
    label_of: list[int] = []
    for k, cat in enumerate(categories):
        m = labels == k
        area = float(m.sum()) * resolution**2
        if area < min_room_area:
            if area > 0:
                dropped.append({"category": cat, "area": round(area, 3), "reason": "too small"})
            continue
        pboxes = decompose_region(m, **decompose)
        if not pboxes:
            dropped.append({"category": cat, "area": round(area, 3), "reason": "too narrow for a box"})
            continue
        boxes = tuple(
            Box(ox + c0 * resolution, oy + r0 * resolution, ox + c1 * resolution, oy + r1 * resolution)
            for r0, c0, r1, c1 in pboxes
        )
        rooms.append(Room(boxes, str(cat)))
        room_iou.append(boxes_iou(m, pboxes))
        label_of.append(k)
    return rooms, room_iou, label_of, dropped


def _place_doors(rooms, label_of, openings, min_door, max_door, max_gap) -> tuple[list[Door], int]:
    """Door boxes for the openings between kept rooms (one per opening, none overlapping another door of
    the same pair), and the number of openings left unplaced."""
    index = {lab: i for i, lab in enumerate(label_of)}
    doors: list[Door] = []
    unplaced = 0
    for op in openings:
        a, b = op.rooms
        if a not in index or b not in index or op.width < min_door:
            unplaced += 1
            continue
        ia, ib = index[a], index[b]
        width = op.width if max_door is None else min(op.width, max_door)
        box = door_box(rooms[ia], rooms[ib], op.center, width, op.axis, max_wall=max_gap)
        if box is None:
            box = door_box(rooms[ia], rooms[ib], op.center, width, None, max_wall=max_gap)
        if box is None or any(d.rooms == (min(ia, ib), max(ia, ib)) and d.box.overlaps(box) for d in doors):
            unplaced += 1
            continue
        doors.append(Door(box, (ia, ib)))
    return doors, unplaced


def _provenance(plan, path, source, shape, resolution, origin, src_free, room_iou) -> dict:
    """``meta`` of a converted plan: source, path, resolution and the conversion errors (the plan
    rasterised on the source grid against the source's free space; each room's box-union IoU)."""
    plan_free = rasterize(plan, GridSpec(shape, resolution, origin)).occupancy == FREE
    return {
        "source": source,
        "path": str(path),
        "resolution": resolution,
        "conversion_error": round(1.0 - iou(plan_free, src_free), 6),
        "room_iou": [round(v, 6) for v in room_iou],
        "min_room_iou": round(min(room_iou), 6),
    }


def _keep_connected(rooms, doors, room_iou):
    """The group of rooms, connected by doors, with the largest total area; the others as dropped notes."""
    n = len(rooms)
    parent = list(range(n))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for d in doors:
        parent[find(d.rooms[0])] = find(d.rooms[1])
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    best = max(groups.values(), key=lambda g: (sum(rooms[i].area for i in g), -g[0]))
    keep = sorted(best)
    if len(keep) == n:
        return rooms, doors, room_iou, []
    new = {old: k for k, old in enumerate(keep)}
    lost = [
        {"category": rooms[i].category, "area": round(rooms[i].area, 3), "reason": "unreachable"}
        for i in range(n)
        if i not in new
    ]
    kept_doors = [Door(d.box, (new[d.rooms[0]], new[d.rooms[1]])) for d in doors if d.rooms[0] in new]
    return [rooms[i] for i in keep], kept_doors, [room_iou[i] for i in keep], lost
