"""The topological graph Ĝ^topo (paper §IV.E): room boxes and doors in the world frame, kept across steps.

Frames
    Boxes are stored as continuous pixel boxes ``(u0, v0, u1, v1)`` of the plan's grid (``u`` along the
    columns, :mod:`boxmap.world.grid`), the frame of :attr:`boxmap.world.raster.Raster.room_boxes`. A crop
    prediction made at robot cell ``(r, c)`` covers world pixels ``[c - S/2, c + S/2) x [r - S/2, r + S/2)``
    (crop pixel (0, 0) is world cell ``(r - S/2, c - S/2)``, :class:`boxmap.data.crops.CropMaker`), so a
    normalised crop box ``b`` moves to the world as ``b * S + (c - S/2, r - S/2, c - S/2, r - S/2)``.

Update (:meth:`TopoGraph.update`, one call per measurement)
    1. The predicted room boxes move to the world frame, and each edge snaps to an observed wall within
       ``snap_px`` when ``check_map`` shows one (:meth:`TopoGraph.snap_box`: the edge moves to where the
       cells just outside it are mostly OCCUPIED and the cells just inside mostly FREE, along the box's
       side), and, with ``split_share > 0``, a box that an observed wall crosses (a line of OCCUPIED cells
       over at least ``split_share`` of the box's extent, :meth:`TopoGraph.split_box`) is cut along it;
       duplicates inside one prediction (IoU >= ``iou_match``, or one box inside the other for
       ``nms_iomin`` of the smaller's area; the two crossing maximal rectangles of an L/T room share
       less than that, though often more than half of the smaller) keep the higher-scoring box. A box
       that ``check_map`` contradicts (more than ``max_occupied_share`` of its known cells OCCUPIED,
       with at least ``min_known_share`` of it known: a room predicted in a wall) is dropped, now and
       whenever the map later contradicts a stored box.
    2. Each new box replaces the stored box it matches best (IoU >= ``iou_match`` with the part of the
       stored box inside the crop), keeping that node's id; where the new box touches the crop border and
       the old one reached beyond it, the old extent beyond the border is kept (the network cannot see past
       its crop).
    3. Stored boxes the prediction did not match are kept when they lie mostly outside the current crop
       (less than ``forget_visible`` of their area inside it): this is how Ĝ_{t-1} survives outside the
       field of view. Unmatched boxes the crop saw (``>= forget_visible`` inside) are dropped, and so are
       unmatched boxes that a new box covers for at least half of the smaller of the two (the stored box
       counted inside the crop only): the newer prediction wins a conflict.
    4. Doors follow the same rules (matched by IoU >= ``door_iou_match`` or centre distance below half a
       side); a door's two room ids are the ids of the boxes it connects after step 2. Doors whose rooms are
       gone are dropped.
    5. Multi-box rooms: two room boxes whose intersection is at least ``same_room_overlap_px`` wide in both
       axes, that no door joins, and whose intersection is seen free on ``check_map`` (at least
       ``same_room_min_free`` of its cells FREE: two boxes of one room overlap in free space, while two
       rooms whose predicted boxes bleed through a wall overlap on the wall) are boxes of one room, joined
       by an edge without door. Until the overlap has been seen the boxes count as two rooms (the robot may
       visit both: the safe mistake). Without ``check_map`` overlap alone decides. The edges are decided at
       each update and stored.
    6. Door check: a door edge is kept (``door.open``) only if points on opposite sides of the door box are
       connected inside the door region through cells that are not OCCUPIED on ``check_map`` (the
       accumulated map, which includes the current scan: "accumulated map ⊕ current scan"). The region is
       the door box extended by ``door_check_ext_px`` along the crossing axis; the crossing axis is the
       one along which the two rooms lie. Unknown cells count as passable, so a door nobody has seen yet
       stays open (optimistic) and closes once a wall is seen across it. Connectivity is 4-neighbour.

Rendering (:meth:`TopoGraph.render`)
    The next step's M̂^topo: FREE in every room box and open door box (pixel centres inside), OCCUPIED on the
    one-pixel ring around that free space (the walls the boxes imply), UNKNOWN elsewhere. This is what an
    accumulated occupancy map looks like, the network's pre-training input, rather than "occupied
    everywhere but the boxes". :meth:`TopoGraph.tsdf` is the TSDF of that map (non-free = wall), the one
    compared with the ground truth (metric M2).

Memory (:meth:`TopoGraph.to_bytes`)
    ``b"BXG1"``, counts (3 x uint16), rooms ``M x (4 float32)``, doors ``D x (4 float32 + 2 uint16 +
    1 uint8)``, same-room edges ``E x 2 uint16``: 10 + 16 M + 21 D + 4 E bytes, ``O(M^2)`` at worst (edges).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

import cv2
import networkx as nx
import numpy as np

from boxmap.geometry.conventions import GAMMA_PX
from boxmap.geometry.pixel_boxes import (  # noqa: F401 - part of the graph's API
    box_area_np,
    box_cells,
    box_center,
    intersection_np,
    iou_np,
    point_box_distance,
    point_in_box,
)
from boxmap.mapping.openings import boxes_joined_by_door, door_openings, points_across_door
from boxmap.mapping.snapping import snap_box
from boxmap.mapping.whole_rooms import closed_rooms, trim_out
from boxmap.world.grid import CROP_SIZE, FREE, OCCUPIED, UNKNOWN, crop_to_world, world_to_crop  # noqa: F401
from boxmap.world.raster import tsdf_from_occupancy

MAGIC = b"BXG1"


# --------------------------------------------------------------------------------------------------------
# graph
# --------------------------------------------------------------------------------------------------------
@dataclass
class RoomBox:
    box: np.ndarray
    score: float = 1.0
    updated: int = 0
    """Index of the update that last predicted it."""
    exact: bool = False
    """Measured whole (:func:`boxmap.mapping.refine.closed_rooms`): kept until the map contradicts it."""


@dataclass
class DoorBox:
    box: np.ndarray
    rooms: tuple[int, int]
    score: float = 1.0
    open: bool = True
    updated: int = 0


@dataclass
class TopoGraph:
    """Ĝ^topo in the world frame of a grid of ``shape`` (see the module docstring for every rule)."""
    shape: tuple[int, int]
    crop_size: int = CROP_SIZE
    iou_match: float = 0.5
    nms_iomin: float = 0.95
    snap_px: int = 4
    snap_min_share: float = 0.5
    split_share: float = 0.0
    """Cut boxes along observed walls crossing them (e.g. 0.6); 0 disables it (the default: with the
    current network the cut parts rarely get doors, which costs more steps than the map gains)."""
    door_iou_match: float = 0.3
    forget_visible: float = 0.9
    same_room_overlap_px: float = 0.5
    same_room_min_free: float = 0.9
    door_check_ext_px: int = 2
    min_side_px: float = 2.0
    max_occupied_share: float = 0.5
    min_known_share: float = 0.25
    rooms: dict[int, RoomBox] = field(default_factory=dict)
    doors: dict[int, DoorBox] = field(default_factory=dict)
    same_room: set = field(default_factory=set)
    n_updates: int = 0
    _next_room: int = 0
    _next_door: int = 0

    # --- construction ----------------------------------------------------------------------------------
    def _add_room(self, box, score=1.0, exact=False) -> int:
        k = self._next_room
        self._next_room += 1
        self.rooms[k] = RoomBox(
            np.asarray(box, dtype=np.float64).copy(), float(score), self.n_updates, bool(exact)
        )
        return k

    def _add_door(self, box, rooms, score=1.0) -> int:
        k = self._next_door
        self._next_door += 1
        a, b = int(rooms[0]), int(rooms[1])
        self.doors[k] = DoorBox(np.asarray(box, dtype=np.float64).copy(), (min(a, b), max(a, b)),
                                float(score), True, self.n_updates)
        return k

    @classmethod
    def from_boxes(cls, shape, room_boxes, door_boxes=(), door_rooms=(), check_map=None, **kw) -> TopoGraph:
        """A graph holding exactly these world pixel boxes (doors index into ``room_boxes``)."""
        g = cls(shape=tuple(shape), **kw)
        ids = [g._add_room(b) for b in np.asarray(room_boxes, dtype=np.float64).reshape(-1, 4)]
        for b, (i, j) in zip(np.asarray(door_boxes, dtype=np.float64).reshape(-1, 4),
                             np.asarray(door_rooms, dtype=np.int64).reshape(-1, 2), strict=True):
            if i != j:
                g._add_door(b, (ids[i], ids[j]))
        if check_map is not None:
            g.check_doors(check_map)
        g.link_same_room(check_map)
        return g

    def _clip(self, b: np.ndarray) -> np.ndarray:
        h, w = self.shape
        return np.array([np.clip(b[0], 0, w), np.clip(b[1], 0, h), np.clip(b[2], 0, w), np.clip(b[3], 0, h)])

    def crop_window(self, pose_rc) -> np.ndarray:
        s = self.crop_size
        r0, c0 = pose_rc[0] - s // 2, pose_rc[1] - s // 2
        return np.array([c0, r0, c0 + s, r0 + s], dtype=np.float64)

    # --- update ----------------------------------------------------------------------------------------
    def update(self, pred, pose_rc, check_map: np.ndarray | None = None) -> dict:
        """Merge a :class:`~boxmap.model.postprocess.CropPrediction` made at robot cell ``pose_rc`` into the graph.

        Returns ``{"room_ids": [...], "door_ids": [...]}``: the node id each predicted room (its first part
        when a wall split it) and door ended
        up as (``-1`` where dropped), for pictures and tests.
        """
        self.n_updates += 1
        s = self.crop_size
        win = self.crop_window(pose_rc)
        rb = crop_to_world(pred.room_boxes, pose_rc, s)
        rs = np.asarray(getattr(pred, "room_scores", np.ones(len(rb))), dtype=np.float64).reshape(-1)
        if len(rs) != len(rb):
            rs = np.ones(len(rb))
        ex = getattr(pred, "room_exact", None)
        ex = np.zeros(len(rb), bool) if ex is None or len(ex) != len(rb) else np.asarray(ex, bool)
        rb = np.array([self._clip(b) for b in rb]).reshape(-1, 4)
        if check_map is not None and self.snap_px > 0:
            rb = np.array([self.snap_box(b, check_map) for b in rb]).reshape(-1, 4)
        if check_map is not None and 0 < self.split_share <= 1 and len(rb):
            parts, owner = [], []
            for i, b in enumerate(rb):
                for q in self.split_box(b, check_map):
                    parts.append(self.snap_box(q, check_map) if self.snap_px > 0 else q)
                    owner.append(i)
            owner = np.array(owner, dtype=np.int64)
            # a door of a split box goes with the part nearest to it
            split_of = {i: np.flatnonzero(owner == i) for i in range(len(rb))}
            rb, rs, ex = np.array(parts).reshape(-1, 4), rs[owner], ex[owner]
        else:
            split_of = {i: np.array([i]) for i in range(len(rb))}
        # rooms measured whole (boxmap.mapping.refine) stay: other boxes are trimmed out of them
        exact = [r.box for r in self.rooms.values() if r.exact]
        inside_exact = np.zeros(len(rb), bool)
        for i in range(len(rb) if exact else 0):
            if not ex[i]:
                t = trim_out(rb[i], np.array(exact), self.min_side_px)
                if t is None:
                    inside_exact[i] = True
                else:
                    rb[i] = t
        ok = ((rb[:, 2] - rb[:, 0]) >= self.min_side_px) & ((rb[:, 3] - rb[:, 1]) >= self.min_side_px)
        ok &= ~inside_exact
        if check_map is not None:
            ok &= np.array([not self.contradicted(b, check_map) for b in rb], dtype=bool).reshape(-1)
        # 1. duplicates within the prediction: higher score wins (alias maps a dropped box to its keeper)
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
                if iou[j] >= self.iou_match or iomin[j] >= self.nms_iomin:
                    alias[i] = kept[j]
                    continue
            alias[i] = i
            kept.append(int(i))
        # 2. match kept new boxes to stored ones
        old_ids = list(self.rooms)
        old = np.array([self.rooms[k].box for k in old_ids]).reshape(-1, 4)
        new_id = {}
        taken: set[int] = set()
        if kept and old_ids:
            # compare with the part of each stored box the crop can show
            seen = np.concatenate([np.maximum(old[:, :2], win[:2]), np.minimum(old[:, 2:], win[2:])], axis=1)
            iou = iou_np(rb[kept], seen)
            pairs = sorted(((iou[a, b], a, b) for a in range(len(kept)) for b in range(len(old_ids))
                            if iou[a, b] >= self.iou_match), reverse=True)
            used_new: set[int] = set()
            for _, a, b in pairs:
                if a in used_new or b in taken:
                    continue
                used_new.add(a)
                taken.add(b)
                new_id[kept[a]] = old_ids[b]
        touched: set[int] = set()
        for i in kept:
            box = rb[i].copy()
            if i in new_id:
                k = new_id[i]
                ob = self.rooms[k].box
                # the crop border clipped the new box: keep the old extent beyond it
                if box[0] <= win[0] + 1 and ob[0] < box[0]:
                    box[0] = ob[0]
                if box[1] <= win[1] + 1 and ob[1] < box[1]:
                    box[1] = ob[1]
                if box[2] >= win[2] - 1 and ob[2] > box[2]:
                    box[2] = ob[2]
                if box[3] >= win[3] - 1 and ob[3] > box[3]:
                    box[3] = ob[3]
                if self.rooms[k].exact and not ex[i]:
                    box = ob  # measured whole before: the network does not move it
                self.rooms[k] = RoomBox(box, float(rs[i]), self.n_updates, bool(ex[i] or self.rooms[k].exact))
            else:
                k = self._add_room(box, rs[i], ex[i])
                new_id[i] = k
            touched.add(k)
        # 3. unmatched stored boxes: forget what the crop saw or what a new box overrides
        new_boxes = np.array([self.rooms[k].box for k in touched]).reshape(-1, 4)
        for k in old_ids:
            if k in touched:
                continue
            b = self.rooms[k].box
            area = max(float(box_area_np(b)[0]), 1e-9)
            vis = float(intersection_np(b, win)[0, 0]) / area
            drop = vis >= self.forget_visible
            if self.rooms[k].exact:
                drop = False  # measured whole: only the map can take it back (contradicted, below)
            elif not drop and len(new_boxes):
                inter = intersection_np(b, new_boxes)[0]
                seen_area = float(intersection_np(b, win)[0, 0])
                smaller = np.minimum(seen_area, box_area_np(new_boxes))
                drop = bool(((inter >= 0.5 * smaller) & (smaller > 0)).any())
            if drop:
                del self.rooms[k]
        if check_map is not None:  # the map grows: stored boxes it now contradicts go
            for k in [k for k, r in self.rooms.items() if self.contradicted(r.box, check_map)]:
                del self.rooms[k]
        part_ids = [int(new_id[alias[i]]) if alias[i] >= 0 and alias[i] in new_id and new_id[alias[i]] in
                    self.rooms else -1 for i in range(len(rb))]
        room_ids = [part_ids[int(v[0])] if len(v) else -1 for _, v in sorted(split_of.items())]
        # 4. doors
        db = crop_to_world(pred.door_boxes, pose_rc, s)
        dr = np.asarray(pred.door_rooms, dtype=np.int64).reshape(-1, 2)
        dr = np.array([[self._part_near(split_of.get(int(x), np.array([-1])), rb, db[n]) for x in dr[n]]
                       for n in range(len(dr))], dtype=np.int64).reshape(-1, 2)
        ds = np.asarray(getattr(pred, "door_scores", np.ones(len(db))), dtype=np.float64).reshape(-1)
        if len(ds) != len(db):
            ds = np.ones(len(db))
        old_door_ids = list(self.doors)
        odb = np.array([self.doors[k].box for k in old_door_ids]).reshape(-1, 4)
        touched_d: set[int] = set()
        door_ids = []
        for n in np.argsort(-ds, kind="stable"):
            a, b = (part_ids[int(x)] if 0 <= int(x) < len(part_ids) else -1 for x in dr[n])
            box = self._clip(db[n])
            if a < 0 or b < 0 or a == b or a not in self.rooms or b not in self.rooms:
                door_ids.append((int(n), -1))
                continue
            k = self._match_door(box, odb, old_door_ids, touched_d)
            if k is None:
                # a second prediction of a door already placed in this update
                k2 = self._match_door(box, np.array([self.doors[t].box for t in touched_d]).reshape(-1, 4),
                                      list(touched_d), set())
                if k2 is not None:
                    door_ids.append((int(n), k2))
                    continue
                k = self._add_door(box, (a, b), ds[n])
            else:
                self.doors[k] = DoorBox(box, (min(a, b), max(a, b)), float(ds[n]), True, self.n_updates)
            touched_d.add(k)
            door_ids.append((int(n), k))
        for k in old_door_ids:
            if k in touched_d:
                continue
            d = self.doors[k]
            area = max(float(box_area_np(d.box)[0]), 1e-9)
            vis = float(intersection_np(d.box, win)[0, 0]) / area
            if vis >= self.forget_visible or d.rooms[0] not in self.rooms or d.rooms[1] not in self.rooms:
                del self.doors[k]
        for k in list(self.doors):  # rooms dropped in step 3
            a, b = self.doors[k].rooms
            if a not in self.rooms or b not in self.rooms:
                del self.doors[k]
        # 5. multi-box rooms, 6. door check
        self.link_same_room(check_map)
        if check_map is not None:
            self.check_doors(check_map)
        door_ids = [k for _, k in sorted(door_ids)]
        return {"room_ids": room_ids, "door_ids": door_ids}

    @staticmethod
    def _part_near(parts, boxes, door) -> int:
        if len(parts) == 0 or parts[0] < 0:
            return -1
        if len(parts) == 1:
            return int(parts[0])
        c = box_center(door)
        return int(min(parts, key=lambda p: point_box_distance(c, boxes[p])))

    def split_box(self, box, check_map: np.ndarray, depth: int = 2) -> list[np.ndarray]:
        """``box`` cut along observed walls that cross it (step 1), recursively up to ``depth`` cuts.

        A wall is a run of columns (rows) strictly inside the box, at least 2 px from its edges, in each of
        which at least ``split_share`` of the box's rows (columns) are OCCUPIED; the cut leaves the wall
        out of both parts.
        """
        b = np.asarray(box, dtype=np.float64)
        if depth <= 0 or not 0 < self.split_share <= 1:
            return [b]
        g = np.asarray(check_map)
        rs, cs = box_cells(b, g.shape)
        occ = g[rs, cs] == OCCUPIED
        if occ.size == 0:
            return [b]
        best = None
        for axis in (0, 1):  # 0: a vertical wall (columns), 1: a horizontal wall (rows)
            share = occ.mean(axis=0) if axis == 0 else occ.mean(axis=1)
            n = len(share)
            wall = np.flatnonzero(share >= self.split_share)
            wall = wall[(wall >= 2) & (wall <= n - 3)]
            if len(wall) == 0:
                continue
            k = int(wall[np.argmax(share[wall])])
            lo, hi = k, k
            while lo - 1 >= 2 and share[lo - 1] >= self.split_share:
                lo -= 1
            while hi + 1 <= n - 3 and share[hi + 1] >= self.split_share:
                hi += 1
            if best is None or share[k] > best[0]:
                best = (share[k], axis, lo, hi)
        if best is None:
            return [b]
        _, axis, lo, hi = best
        off = (cs.start if axis == 0 else rs.start)
        a, c = b.copy(), b.copy()
        if axis == 0:
            a[2], c[0] = off + lo, off + hi + 1
        else:
            a[3], c[1] = off + lo, off + hi + 1
        out = []
        for q in (a, c):
            if q[2] - q[0] >= self.min_side_px and q[3] - q[1] >= self.min_side_px:
                out.extend(self.split_box(q, check_map, depth - 1))
        return out or [b]

    def snap_box(self, box, check_map: np.ndarray) -> np.ndarray:
        """Move each edge of ``box`` by at most ``snap_px`` onto an observed wall (step 1): the edge goes
        where the cells just outside are OCCUPIED and those just inside FREE along at least
        ``snap_min_share`` of its side (:func:`boxmap.mapping.refine.snap_box`, shared with crop refinement)."""
        return snap_box(box, check_map, self.snap_px, self.snap_min_share, self.min_side_px)

    def contradicted(self, box, check_map: np.ndarray) -> bool:
        """Whether the known cells of ``box`` on ``check_map`` are mostly OCCUPIED (step 1)."""
        cells = np.asarray(check_map)[box_cells(box, check_map.shape)]
        if cells.size == 0:
            return False
        known = cells != UNKNOWN
        n = int(known.sum())
        if n < self.min_known_share * cells.size:
            return False
        return float((cells == OCCUPIED).sum()) > self.max_occupied_share * n

    def _match_door(self, box, odb, ids, taken) -> int | None:
        if not len(ids):
            return None
        iou = iou_np(box, odb)[0]
        c = box_center(box)
        side = max(box[2] - box[0], box[3] - box[1])
        dist = np.hypot(*(np.stack([(odb[:, 0] + odb[:, 2]) / 2, (odb[:, 1] + odb[:, 3]) / 2], 1) - c).T)
        score = np.where((iou >= self.door_iou_match) | (dist <= 0.5 * side), iou + 1.0 / (1.0 + dist), -1.0)
        for j in np.argsort(-score):
            if score[j] < 0:
                return None
            if ids[j] not in taken:
                return ids[j]
        return None

    # --- doors -----------------------------------------------------------------------------------------
    def crossing_axis(self, door: DoorBox) -> int:
        """0 when the door's rooms lie left/right of each other (one crosses it along u), 1 for up/down."""
        a, b = self.rooms[door.rooms[0]].box, self.rooms[door.rooms[1]].box
        gap_u = max(a[0] - b[2], b[0] - a[2])
        gap_v = max(a[1] - b[3], b[1] - a[3])
        if gap_u > -1.0 and gap_u >= gap_v:
            return 0
        if gap_v > -1.0:
            return 1
        ca, cb = box_center(a), box_center(b)
        return 0 if abs(ca[0] - cb[0]) >= abs(ca[1] - cb[1]) else 1

    def door_passable(self, door: DoorBox, check_map: np.ndarray) -> bool:
        """The door check of the module docstring on ``check_map`` (uint8 occupancy codes)."""
        axis = self.crossing_axis(door)
        b = np.asarray(door.box, dtype=np.float64).copy()
        e = self.door_check_ext_px
        if axis == 0:
            b[0] -= e
            b[2] += e
        else:
            b[1] -= e
            b[3] += e
        rs, cs = box_cells(b, check_map.shape)
        region = np.asarray(check_map)[rs, cs]
        if region.size == 0 or min(region.shape) < 1:
            return True
        passable = (region != OCCUPIED).astype(np.uint8)
        if axis == 1:
            passable = passable.T  # cross along columns from now on
        if passable.shape[1] < 2:
            return bool(passable.any())
        n, lab = cv2.connectedComponents(passable, connectivity=4)
        left = set(np.unique(lab[:, 0][passable[:, 0] > 0]).tolist())
        right = set(np.unique(lab[:, -1][passable[:, -1] > 0]).tolist())
        return bool(left & right)

    def check_doors(self, check_map: np.ndarray) -> None:
        for d in self.doors.values():
            d.open = self.door_passable(d, check_map)

    # --- structure -------------------------------------------------------------------------------------
    def door_pairs(self, open_only: bool = True) -> set[tuple[int, int]]:
        return {d.rooms for d in self.doors.values() if d.open or not open_only}

    def link_same_room(self, check_map: np.ndarray | None = None) -> None:
        """Decide the edges without door (step 5 of the module docstring) and store them."""
        ids = sorted(self.rooms)
        self.same_room = set()
        if len(ids) < 2:
            return
        b = np.array([self.rooms[k].box for k in ids])
        w = np.minimum(b[:, None, 2], b[None, :, 2]) - np.maximum(b[:, None, 0], b[None, :, 0])
        h = np.minimum(b[:, None, 3], b[None, :, 3]) - np.maximum(b[:, None, 1], b[None, :, 1])
        pairs = self.door_pairs(open_only=False)
        t = self.same_room_overlap_px
        for i in range(len(ids)):
            for j in range(i + 1, len(ids)):
                if not (w[i, j] >= t and h[i, j] >= t) or (ids[i], ids[j]) in pairs:
                    continue
                if check_map is not None:
                    inter = (max(b[i, 0], b[j, 0]), max(b[i, 1], b[j, 1]),
                             min(b[i, 2], b[j, 2]), min(b[i, 3], b[j, 3]))
                    cells = np.asarray(check_map)[box_cells(inter, check_map.shape)]
                    if cells.size == 0 or (cells == FREE).mean() < self.same_room_min_free:
                        continue
                self.same_room.add((ids[i], ids[j]))

    def same_room_edges(self) -> list[tuple[int, int]]:
        """Pairs of room boxes of one multi-box room (edges without door), as stored by the last update."""
        return sorted((a, b) for a, b in self.same_room if a in self.rooms and b in self.rooms)

    def room_groups(self) -> list[list[int]]:
        """Rooms as lists of box ids (connected components of the same-room edges), sorted."""
        g = nx.Graph()
        g.add_nodes_from(self.rooms)
        g.add_edges_from(self.same_room_edges())
        return sorted(sorted(c) for c in nx.connected_components(g))

    def to_networkx(self) -> nx.Graph:
        """Nodes: room box ids (``box``, ``score``, ``room`` = group index); edges ``kind`` = ``"same_room"``
        or ``"door"`` (open doors only; ``doors`` lists their ids)."""
        g = nx.Graph()
        groups = self.room_groups()
        for gi, grp in enumerate(groups):
            for k in grp:
                r = self.rooms[k]
                g.add_node(k, box=tuple(float(x) for x in r.box), score=r.score, room=gi)
        for a, b in self.same_room_edges():
            g.add_edge(a, b, kind="same_room", doors=[])
        for k, d in self.doors.items():
            if not d.open:
                continue
            a, b = d.rooms
            if g.has_edge(a, b):
                g.edges[a, b]["doors"].append(k)
                g.edges[a, b]["kind"] = "door"
            else:
                g.add_edge(a, b, kind="door", doors=[k])
        return g

    # --- the whole map ---------------------------------------------------------------------------------
    def consolidated(self, grid: np.ndarray, match_iou: float = 0.8, min_seen_free: float = 0.05,
                     max_boxes: int = 16, coverage: float = 0.97) -> TopoGraph:
        """A copy of the graph checked once against a whole accumulated map ``grid`` (the episode's end).

        Per crop, :mod:`boxmap.mapping.refine` can only make a room exact when the crop shows it whole; here every
        room the map shows whole (:func:`boxmap.mapping.refine.closed_rooms` on the whole map, doors shut at their
        measured openings; ``max_boxes`` and ``coverage`` as there) becomes exact: a stored box that
        matches one (IoU >= ``match_iou``) takes its box and keeps its id and doors, the others are added;
        non-exact boxes are then trimmed out of the exact ones (:func:`boxmap.mapping.refine.trim_out`) or dropped
        when mostly inside one or when less than ``min_seen_free`` of what is left was seen free (the rule
        of the labels); every measured opening between two rooms of the graph becomes a door
        (:func:`boxmap.mapping.refine.door_openings`, paired by :func:`boxmap.mapping.refine._door_pair`) unless one joins
        them there already; then the same-room edges and the door check are decided again. Boxes in
        unmeasured space stay what the network said. Up to 16 boxes covering 97% of a room are accepted
        here (a crop takes 3, exactly): a slanted wall of a real plan is a staircase (HouseExpo, 8 plans
        x 3: SSIM 0.766 with 3 exact boxes, 0.925 with 8 at 95%, 0.935 with 16 at 97%).
        """
        import copy


        grid = np.asarray(grid)
        if grid.shape != tuple(self.shape):
            raise ValueError(f"map shape {grid.shape} is not the graph's {tuple(self.shape)}")
        g = copy.deepcopy(self)
        dboxes, axes, walls = door_openings(grid)
        closed = closed_rooms(grid, walls, max_boxes=max_boxes, coverage=coverage)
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
            exact_ids.append(g._add_room(c, 1.0, True))
        exact = np.array([g.rooms[k].box for k in exact_ids]).reshape(-1, 4)
        for k in [k for k in g.rooms if k not in exact_ids]:
            r = g.rooms[k]
            if r.exact:
                # measured whole in a crop but not on the whole map (the map since grew past it): the
                # whole map's rooms win where they overlap
                inter = intersection_np(r.box, exact)[0] if len(exact) else np.zeros(0)
                if not len(inter) or inter.max() <= 0:
                    continue
            t = trim_out(r.box, exact, self.min_side_px) if len(exact) else r.box
            cells = grid[box_cells(t, grid.shape)] if t is not None else np.zeros(0)
            if t is None or cells.size == 0 or (cells == FREE).mean() < min_seen_free:
                del g.rooms[k]  # mostly a room seen whole, or nothing of it seen (the labels' rule)
            else:
                r.box = np.asarray(t, dtype=np.float64)
        for k in [k for k, d in g.doors.items() if d.rooms[0] not in g.rooms or d.rooms[1] not in g.rooms]:
            del g.doors[k]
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
                g._add_door(box, pair)
        g.link_same_room(grid)
        g.check_doors(grid)
        return g

    # --- rendering -------------------------------------------------------------------------------------
    def free_mask(self, shape=None, open_doors_only: bool = True) -> np.ndarray:
        shape = tuple(shape or self.shape)
        free = np.zeros(shape, dtype=bool)
        for r in self.rooms.values():
            free[box_cells(r.box, shape)] = True
        for d in self.doors.values():
            if d.open or not open_doors_only:
                free[box_cells(d.box, shape)] = True
        return free

    def render(self, shape=None) -> np.ndarray:
        """M̂^topo ``uint8 [H, W]``: FREE in boxes and open doors, OCCUPIED around them, else UNKNOWN."""
        free = self.free_mask(shape)
        out = np.full(free.shape, UNKNOWN, dtype=np.uint8)
        ring = cv2.dilate(free.astype(np.uint8), np.ones((3, 3), np.uint8), borderType=cv2.BORDER_CONSTANT,
                          borderValue=0).astype(bool) & ~free
        out[ring] = OCCUPIED
        out[free] = FREE
        return out

    def tsdf(self, gamma_px: float = GAMMA_PX, shape=None) -> np.ndarray:
        """TSDF ``float32 [H, W]`` of :meth:`render` (everything not FREE is wall)."""
        return tsdf_from_occupancy(self.render(shape), gamma_px)

    # --- serialisation ---------------------------------------------------------------------------------
    def to_bytes(self) -> bytes:
        """Compact serialisation: what BoxMap must keep (metric M1); see the module docstring."""
        ids = sorted(self.rooms)
        index = {k: n for n, k in enumerate(ids)}
        edges = self.same_room_edges()
        doors = [self.doors[k] for k in sorted(self.doors)]
        parts = [MAGIC, struct.pack("<3H", len(ids), len(doors), len(edges))]
        parts.append(np.array([self.rooms[k].box for k in ids], dtype="<f4").reshape(-1, 4).tobytes())
        rec = np.dtype([("box", "<f4", 4), ("rooms", "<u2", 2), ("open", "u1")])
        arr = np.zeros(len(doors), dtype=rec)
        for n, d in enumerate(doors):
            arr[n] = (d.box, (index[d.rooms[0]], index[d.rooms[1]]), int(d.open))
        parts.append(arr.tobytes())
        parts.append(np.array([(index[a], index[b]) for a, b in edges], dtype="<u2").reshape(-1, 2).tobytes())
        return b"".join(parts)

    @classmethod
    def from_bytes(cls, data: bytes, shape, **kw) -> TopoGraph:
        if data[:4] != MAGIC:
            raise ValueError("not a BoxMap graph (bad magic)")
        m, d, e = struct.unpack("<3H", data[4:10])
        off = 10
        rooms = np.frombuffer(data, dtype="<f4", count=4 * m, offset=off).reshape(m, 4).astype(np.float64)
        off += 16 * m
        rec = np.dtype([("box", "<f4", 4), ("rooms", "<u2", 2), ("open", "u1")])
        doors = np.frombuffer(data, dtype=rec, count=d, offset=off)
        off += rec.itemsize * d
        edges = np.frombuffer(data, dtype="<u2", count=2 * e, offset=off).reshape(e, 2)
        g = cls.from_boxes(shape, rooms, doors["box"].astype(np.float64), doors["rooms"].astype(np.int64),
                           **kw)
        for k, dd in zip(sorted(g.doors), doors, strict=False):
            g.doors[k].open = bool(dd["open"])
        ids = sorted(g.rooms)
        g.same_room = {(ids[int(a)], ids[int(b)]) for a, b in edges}
        return g

    @property
    def memory_bytes(self) -> int:
        return len(self.to_bytes())
