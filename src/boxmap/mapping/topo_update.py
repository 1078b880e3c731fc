"""The steps of :meth:`boxmap.mapping.topo.TopoGraph.update` (steps 1-4 of :mod:`boxmap.mapping.topo`): the
predicted boxes in the world frame, duplicates, matching stored boxes, forgetting, doors.

Each step takes the graph ``g`` being updated (a :class:`~boxmap.mapping.topo.TopoGraph`) and reads its
settings from it; the update calls them in the order of this module.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from boxmap.geometry.pixel_boxes import (
    box_area_np,
    box_cells,
    box_center,
    intersection_np,
    iou_np,
    point_box_distance,
)
from boxmap.mapping.topo_nodes import DoorBox, RoomBox
from boxmap.mapping.whole_rooms import trim_out
from boxmap.world.grid import FREE, crop_to_world


@dataclass
class NewRooms:
    """One prediction's room boxes in world pixels after step 1 (rows are parts when a wall split a box)."""

    boxes: np.ndarray
    """``float64 [K, 4]``."""
    scores: np.ndarray
    exact: np.ndarray
    """Measured whole by the refinement."""
    ok: np.ndarray
    """Usable: large enough, outside rooms measured whole, not contradicted by the map."""
    split_of: dict[int, np.ndarray]
    """Predicted room -> its rows."""


def clip_to_grid(b: np.ndarray, shape) -> np.ndarray:
    """Box ``b`` clipped to a grid of ``shape`` ``(H, W)``."""
    h, w = shape
    return np.array([np.clip(b[0], 0, w), np.clip(b[1], 0, h), np.clip(b[2], 0, w), np.clip(b[3], 0, h)])


# --- step 1: the prediction's rooms in the world frame ---------------------------------------------------
def predicted_rooms(g, pred, pose_rc, check_map: np.ndarray | None) -> NewRooms:
    """Step 1: the predicted rooms moved to the world, snapped onto walls, split along walls, trimmed out
    of the stored rooms measured whole, and which of them are usable."""
    rb, rs, ex = _rooms_in_world(g, pred, pose_rc)
    if check_map is not None and g.snap_px > 0:
        rb = np.array([g.snap_box(b, check_map) for b in rb]).reshape(-1, 4)
    if check_map is not None and 0 < g.split_share <= 1 and len(rb):
        rb, rs, ex, split_of = _split_on_walls(g, rb, rs, ex, check_map)
    else:
        split_of = {i: np.array([i]) for i in range(len(rb))}
    inside_exact = _trim_out_exact(g, rb, ex)
    ok = ((rb[:, 2] - rb[:, 0]) >= g.min_side_px) & ((rb[:, 3] - rb[:, 1]) >= g.min_side_px)
    ok &= ~inside_exact
    if check_map is not None:
        ok &= np.array([not g.contradicted(b, check_map) for b in rb], dtype=bool).reshape(-1)
    return NewRooms(rb, rs, ex, ok, split_of)


def _rooms_in_world(g, pred, pose_rc) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The predicted room boxes in world pixels clipped to the grid, their scores and exact flags."""
    rb = crop_to_world(pred.room_boxes, pose_rc, g.crop_size)
    rs = np.asarray(getattr(pred, "room_scores", np.ones(len(rb))), dtype=np.float64).reshape(-1)
    if len(rs) != len(rb):
        rs = np.ones(len(rb))
    ex = getattr(pred, "room_exact", None)
    ex = np.zeros(len(rb), bool) if ex is None or len(ex) != len(rb) else np.asarray(ex, bool)
    rb = np.array([clip_to_grid(b, g.shape) for b in rb]).reshape(-1, 4)
    return rb, rs, ex


def _split_on_walls(g, rb, rs, ex, check_map):
    """Boxes cut along the observed walls crossing them (snapped again), with their scores, exact flags
    and the rows each predicted room became (a door of a split box goes with the part nearest to it)."""
    parts, owner = [], []
    for i, b in enumerate(rb):
        for q in g.split_box(b, check_map):
            parts.append(g.snap_box(q, check_map) if g.snap_px > 0 else q)
            owner.append(i)
    owner = np.array(owner, dtype=np.int64)
    split_of = {i: np.flatnonzero(owner == i) for i in range(len(rb))}
    return np.array(parts).reshape(-1, 4), rs[owner], ex[owner], split_of


def _trim_out_exact(g, rb: np.ndarray, ex: np.ndarray) -> np.ndarray:
    """Trim the non-exact rows of ``rb`` (in place) out of the stored rooms measured whole, which stay;
    returns which rows lie inside one."""
    exact = [r.box for r in g.rooms.values() if r.exact]
    inside_exact = np.zeros(len(rb), bool)
    for i in range(len(rb) if exact else 0):
        if not ex[i]:
            t = trim_out(rb[i], np.array(exact), g.min_side_px)
            if t is None:
                inside_exact[i] = True
            else:
                rb[i] = t
    return inside_exact


def drop_duplicates(rb, rs, ok, iou_match: float, nms_iomin: float) -> tuple[np.ndarray, list[int]]:
    """Duplicates within one prediction: the higher score wins. Returns ``(alias, kept)``: the row each
    row is kept as (-1 when unusable) and the kept rows, best first."""
    order = np.argsort(-rs, kind="stable")
    alias = np.full(len(rb), -1, dtype=np.int64)
    kept: list[int] = []
    for i in order:
        if not ok[i]:
            continue
        if kept:
            iou = iou_np(rb[i], rb[kept])[0]
            iomin = intersection_np(rb[i], rb[kept])[0] / np.maximum(
                np.minimum(box_area_np(rb[i])[0], box_area_np(rb[kept])), 1e-9)
            j = int(np.argmax(np.maximum(iou, iomin)))
            if iou[j] >= iou_match or iomin[j] >= nms_iomin:
                alias[i] = kept[j]
                continue
        alias[i] = i
        kept.append(int(i))
    return alias, kept


# --- step 2: new boxes replace the stored ones they match ------------------------------------------------
def match_stored_rooms(g, rb, kept: list[int], win) -> tuple[list[int], dict[int, int]]:
    """The stored room ids before the update and, for each kept row that matches one, its id: pairs by
    decreasing IoU >= ``iou_match`` with the part of the stored box inside the crop ``win``."""
    old_ids = list(g.rooms)
    old = np.array([g.rooms[k].box for k in old_ids]).reshape(-1, 4)
    new_id = {}
    taken: set[int] = set()
    if kept and old_ids:
        # compare with the part of each stored box the crop can show
        seen = np.concatenate([np.maximum(old[:, :2], win[:2]), np.minimum(old[:, 2:], win[2:])], axis=1)
        iou = iou_np(rb[kept], seen)
        pairs = sorted(((iou[a, b], a, b) for a in range(len(kept)) for b in range(len(old_ids))
                        if iou[a, b] >= g.iou_match), reverse=True)
        used_new: set[int] = set()
        for _, a, b in pairs:
            if a in used_new or b in taken:
                continue
            used_new.add(a)
            taken.add(b)
            new_id[kept[a]] = old_ids[b]
    return old_ids, new_id


def place_rooms(g, new: NewRooms, kept: list[int], new_id: dict[int, int], win,
                scan: np.ndarray | None = None) -> set[int]:
    """Store the kept rows: a matched one replaces its stored box (keeping the id, the old extent beyond
    the crop border and a box measured whole), the others are added (``new_id`` gets their ids). Returns
    the ids stored. ``scan``: this measurement's map, for :attr:`RoomBox.measured`."""
    touched: set[int] = set()
    for i in kept:
        box = new.boxes[i].copy()
        if i in new_id:
            k = new_id[i]
            ob = g.rooms[k].box
            # the crop border clipped the new box: keep the old extent beyond it
            if box[0] <= win[0] + 1 and ob[0] < box[0]:
                box[0] = ob[0]
            if box[1] <= win[1] + 1 and ob[1] < box[1]:
                box[1] = ob[1]
            if box[2] >= win[2] - 1 and ob[2] > box[2]:
                box[2] = ob[2]
            if box[3] >= win[3] - 1 and ob[3] > box[3]:
                box[3] = ob[3]
            if g.rooms[k].exact and not new.exact[i]:
                box = ob  # measured whole before: the network does not move it
            exact = bool(new.exact[i] or g.rooms[k].exact)
            # what the old box had measured carries over to the part of the new one inside it (at worst)
            carried = measured_within(g.rooms[k].measured, ob, float(intersection_np(box, ob)[0, 0]),
                                      float(box_area_np(box)[0]))
            g.rooms[k] = RoomBox(box, float(new.scores[i]), g.n_updates, exact,
                                 max(free_share(box, scan), carried))
        else:
            k = g.add_room(box, new.scores[i], new.exact[i])
            g.rooms[k].measured = free_share(box, scan)
            new_id[i] = k
        touched.add(k)
    return touched


def measured_within(measured: float, box, inside: float, area: float) -> float:
    """The least share of a region of ``area`` pixels measured free, when ``inside`` pixels of it lie in
    ``box``, which was measured free for the share ``measured``: every pixel of ``box`` left out may have
    been a measured one."""
    a = float(box_area_np(box)[0])
    return float(np.clip((measured * a - (a - inside)) / max(area, 1e-9), 0.0, 1.0))


def free_share(box, scan: np.ndarray | None) -> float:
    """Share of the cells of ``box`` FREE on ``scan`` (0 without one)."""
    if scan is None:
        return 0.0
    cells = scan[box_cells(box, scan.shape)]
    return float((cells == FREE).mean()) if cells.size else 0.0


# --- step 3: unmatched stored boxes ----------------------------------------------------------------------
def forget_rooms(g, old_ids: list[int], touched: set[int], win, check_map: np.ndarray | None) -> None:
    """Drop the unmatched stored boxes the crop saw or a new box overrides, and stored boxes the map now
    contradicts. With :attr:`~boxmap.mapping.topo.TopoGraph.keep_measured`, a box one scan showed free for
    that share keeps its part outside the new boxes instead (:func:`measured_rest`)."""
    new_ids = sorted(touched)
    new_boxes = np.array([g.rooms[k].box for k in new_ids]).reshape(-1, 4)
    ids = [k for k in old_ids if k not in touched]
    boxes = np.array([g.rooms[k].box for k in ids], dtype=np.float64).reshape(-1, 4)
    seen = intersection_np(boxes, win)[:, 0]
    drop = seen / np.maximum(box_area_np(boxes), 1e-9) >= g.forget_visible
    if len(new_boxes):  # a new box covers half of the smaller of it and the stored box's part in view
        smaller = np.minimum(seen[:, None], box_area_np(new_boxes)[None])
        drop |= ((intersection_np(boxes, new_boxes) >= 0.5 * smaller) & (smaller > 0)).any(axis=1)
    keeps = g.keep_measured is not None and any(
        d and not g.rooms[k].exact and g.rooms[k].measured >= g.keep_measured
        for k, d in zip(ids, drop, strict=True))
    # the room of each box id, before any box goes (the same-room edges are still the previous update's)
    group_of = {j: n for n, grp in enumerate(g.room_groups()) for j in grp} if keeps else {}
    for k, d in zip(ids, drop, strict=True):
        if not d or g.rooms[k].exact:  # measured whole: only the map can take it back (below)
            continue
        rest = None
        if keeps and g.rooms[k].measured >= g.keep_measured:
            same = [n for n, j in enumerate(new_ids) if group_of[j] == group_of[k]]
            rest = measured_rest(g.rooms[k].box, new_boxes, same, g.keep_measured_side_px)
        if rest is not None:
            m = measured_within(g.rooms[k].measured, g.rooms[k].box, float(box_area_np(rest)[0]),
                                float(box_area_np(rest)[0]))
            rest = rest if m >= g.keep_measured else None
        if rest is None:
            del g.rooms[k]
        else:
            g.rooms[k].box, g.rooms[k].measured = rest, m
    if check_map is not None:  # the map grows: stored boxes it now contradicts go
        for k in [k for k, r in g.rooms.items() if g.contradicted(r.box, check_map)]:
            del g.rooms[k]


def measured_rest(box, new_boxes: np.ndarray, same_room: list[int], min_side: float) -> np.ndarray | None:
    """The part of a measured stored ``box`` outside ``new_boxes`` (the largest rectangle
    :func:`~boxmap.mapping.whole_rooms.trim_out` leaves; None when no part has sides of ``min_side``),
    reaching one pixel back into the rows ``same_room`` of ``new_boxes`` it was cut by (boxes of its room
    before the update), so that the two stay one room (the update's step 5 needs an overlap)."""
    rest = trim_out(box, new_boxes, min_side, min_keep=0.0)
    if rest is None:
        return None
    for n in same_room:  # trim_out's box is a new array
        c = new_boxes[n]
        if min(rest[3], c[3]) - max(rest[1], c[1]) > 0:  # beside it along u
            if abs(rest[0] - c[2]) < 1e-6:
                rest[0] = max(box[0], rest[0] - 1)
            elif abs(rest[2] - c[0]) < 1e-6:
                rest[2] = min(box[2], rest[2] + 1)
        if min(rest[2], c[2]) - max(rest[0], c[0]) > 0:  # beside it along v
            if abs(rest[1] - c[3]) < 1e-6:
                rest[1] = max(box[1], rest[1] - 1)
            elif abs(rest[3] - c[1]) < 1e-6:
                rest[3] = min(box[3], rest[3] + 1)
    return rest


def room_ids(g, new: NewRooms, alias, new_id: dict[int, int]) -> tuple[list[int], list[int]]:
    """``(part_ids, room_ids)``: the node id of each row and of each predicted room (its first part), -1
    where dropped."""
    part_ids = [int(new_id[alias[i]]) if alias[i] >= 0 and alias[i] in new_id and new_id[alias[i]] in
                g.rooms else -1 for i in range(len(new.boxes))]
    ids = [part_ids[int(v[0])] if len(v) else -1 for _, v in sorted(new.split_of.items())]
    return part_ids, ids


# --- step 4: doors ---------------------------------------------------------------------------------------
def predicted_doors(g, pred, pose_rc, new: NewRooms) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The predicted doors in world pixels, their rooms as rows of ``new`` (the part nearest to the door
    where a wall split a room) and their scores."""
    db = crop_to_world(pred.door_boxes, pose_rc, g.crop_size)
    dr = np.asarray(pred.door_rooms, dtype=np.int64).reshape(-1, 2)
    dr = np.array([[part_near(new.split_of.get(int(x), np.array([-1])), new.boxes, db[n]) for x in dr[n]]
                   for n in range(len(dr))], dtype=np.int64).reshape(-1, 2)
    ds = np.asarray(getattr(pred, "door_scores", np.ones(len(db))), dtype=np.float64).reshape(-1)
    if len(ds) != len(db):
        ds = np.ones(len(db))
    return db, dr, ds


def part_near(parts, boxes, door) -> int:
    """The row among ``parts`` of ``boxes`` nearest to the centre of ``door`` (-1 for none)."""
    if len(parts) == 0 or parts[0] < 0:
        return -1
    if len(parts) == 1:
        return int(parts[0])
    c = box_center(door)
    return int(min(parts, key=lambda p: point_box_distance(c, boxes[p])))


def place_doors(g, db, dr, ds, part_ids: list[int]) -> tuple[list[int], set[int], list[tuple[int, int]]]:
    """Store the predicted doors, best first: each replaces the stored door it matches or joins one placed
    in this update, else is added. Returns the stored door ids before, the ids stored and ``(row, id)``
    per predicted door (-1 where dropped: a room gone)."""
    old_door_ids = list(g.doors)
    odb = np.array([g.doors[k].box for k in old_door_ids]).reshape(-1, 4)
    touched_d: set[int] = set()
    door_ids = []
    for n in np.argsort(-ds, kind="stable"):
        a, b = (part_ids[int(x)] if 0 <= int(x) < len(part_ids) else -1 for x in dr[n])
        box = clip_to_grid(db[n], g.shape)
        if a < 0 or b < 0 or a == b or a not in g.rooms or b not in g.rooms:
            door_ids.append((int(n), -1))
            continue
        k = match_door(box, odb, old_door_ids, touched_d, g.door_iou_match)
        if k is None:
            # a second prediction of a door already placed in this update
            k2 = match_door(box, np.array([g.doors[t].box for t in touched_d]).reshape(-1, 4),
                            list(touched_d), set(), g.door_iou_match)
            if k2 is not None:
                door_ids.append((int(n), k2))
                continue
            k = g.add_door(box, (a, b), ds[n])
        else:
            g.doors[k] = DoorBox(box, (min(a, b), max(a, b)), float(ds[n]), True, g.n_updates)
        touched_d.add(k)
        door_ids.append((int(n), k))
    return old_door_ids, touched_d, door_ids


def match_door(box, odb, ids, taken, door_iou_match: float) -> int | None:
    """The id among ``ids`` (boxes ``odb``, not in ``taken``) of the door ``box`` matches best: IoU >=
    ``door_iou_match`` or centre distance within half its side; None for none."""
    if not len(ids):
        return None
    iou = iou_np(box, odb)[0]
    c = box_center(box)
    side = max(box[2] - box[0], box[3] - box[1])
    dist = np.hypot(*(np.stack([(odb[:, 0] + odb[:, 2]) / 2, (odb[:, 1] + odb[:, 3]) / 2], 1) - c).T)
    score = np.where((iou >= door_iou_match) | (dist <= 0.5 * side), iou + 1.0 / (1.0 + dist), -1.0)
    for j in np.argsort(-score):
        if score[j] < 0:
            return None
        if ids[j] not in taken:
            return ids[j]
    return None


def forget_doors(g, old_door_ids: list[int], touched_d: set[int], win) -> None:
    """Drop the unmatched stored doors the crop saw, and every door whose rooms are gone."""
    for k in old_door_ids:
        if k in touched_d:
            continue
        d = g.doors[k]
        area = max(float(box_area_np(d.box)[0]), 1e-9)
        vis = float(intersection_np(d.box, win)[0, 0]) / area
        if vis >= g.door_forget_visible or d.rooms[0] not in g.rooms or d.rooms[1] not in g.rooms:
            del g.doors[k]
    for k in list(g.doors):  # rooms dropped in step 3
        a, b = g.doors[k].rooms
        if a not in g.rooms or b not in g.rooms:
            del g.doors[k]
