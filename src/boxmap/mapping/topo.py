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
       counted inside the crop only): the newer prediction wins a conflict. Given the scan (the paper's
       protocol), a dropped box that one scan showed free for ``keep_measured`` of its area keeps its part
       outside the new boxes (when that part is still certain to be measured for that share), reaching one
       pixel into the new boxes of its room: the rendered graph is the only memory of what was measured.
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
    one-pixel ring around that free space (the walls the boxes imply) and, with ``room_walls``, on one pixel
    where the boxes of two different rooms meet outside an open door (:mod:`boxmap.mapping.topo_render`),
    UNKNOWN elsewhere. This is what an
    accumulated occupancy map looks like, the network's pre-training input, rather than "occupied
    everywhere but the boxes". :meth:`TopoGraph.tsdf` is the TSDF of that map (non-free = wall), the one
    compared with the ground truth (metric M2).

Memory (:meth:`TopoGraph.to_bytes`)
    ``b"BXG1"``, counts (3 x uint16), rooms ``M x (4 float32)``, doors ``D x (4 float32 + 2 uint16 +
    1 uint8)``, same-room edges ``E x 2 uint16``: 10 + 16 M + 21 D + 4 E bytes, ``O(M^2)`` at worst (edges).

Modules
    This module holds the graph (its settings, nodes, structure, rendering and bytes) and runs the update;
    :mod:`boxmap.mapping.topo_update` holds steps 1-4, :mod:`boxmap.mapping.topo_checks` the checks of
    boxes and doors against the map, :mod:`boxmap.mapping.consolidate` the check against a whole map.
"""

from __future__ import annotations

import copy
import struct
from dataclasses import dataclass, field

import cv2
import networkx as nx
import numpy as np

from boxmap.geometry.conventions import GAMMA_PX
from boxmap.geometry.pixel_boxes import box_cells
from boxmap.mapping import consolidate, topo_checks
from boxmap.mapping.snapping import snap_box
from boxmap.mapping.topo_nodes import DoorBox, RoomBox
from boxmap.mapping.topo_render import room_walls
from boxmap.mapping.topo_update import (
    drop_duplicates,
    forget_doors,
    forget_rooms,
    match_stored_rooms,
    place_doors,
    place_rooms,
    predicted_doors,
    predicted_rooms,
    room_ids,
)
from boxmap.world.grid import CROP_SIZE, FREE, OCCUPIED, UNKNOWN
from boxmap.world.raster import tsdf_from_occupancy

__all__ = ["DoorBox", "RoomBox", "TopoGraph"]

MAGIC = b"BXG1"


@dataclass
class TopoGraph:
    """Ĝ^topo in the world frame of a grid of ``shape`` (see the module docstring for every rule)."""
    shape: tuple[int, int]
    crop_size: int = CROP_SIZE
    iou_match: float = 0.5
    nms_iomin: float = 0.95
    snap_px: int = 4
    snap_min_share: float = 0.5
    snap_min_seen: float | None = None
    """:func:`~boxmap.mapping.snapping.snap_box`'s ``min_seen`` for the update's snapping (None: the share
    of the whole edge)."""
    split_share: float = 0.0
    """Cut boxes along observed walls crossing them (e.g. 0.6); 0 (the default) disables it."""
    door_iou_match: float = 0.3
    forget_visible: float = 0.9
    door_forget_visible: float = 0.9
    """An unmatched stored door this much inside the crop is dropped (above 1: never for being unmatched)."""
    same_room_overlap_px: float = 0.5
    same_room_min_free: float = 0.9
    door_check_ext_px: int = 2
    min_side_px: float = 2.0
    max_occupied_share: float = 0.5
    min_known_share: float = 0.25
    keep_measured: float | None = 0.7
    """Step 3 when :meth:`update` is given the scan (exploration in ``paper``/``compact`` mode): an
    unmatched stored box that one scan showed free for at least this share is not dropped for what the crop
    saw or a new box overrides; its part outside the new boxes stays
    (:func:`boxmap.mapping.topo_update.forget_rooms`). The rendered graph is the only memory of the free
    space measured, and a prediction that leaves out a measured part of a room (the leg of an L) would
    erase it. None: off."""
    keep_measured_side_px: float = 6.0
    """... when that part has sides of at least this many pixels."""
    door_rings: bool = True
    """:meth:`render` draws the ring of walls around open door boxes too (True), or only around room boxes,
    the doors cut through it (False): a door whose far end no room box covers then ends in unknown space,
    a frontier, instead of a wall."""
    room_walls: bool = True
    """:meth:`render` draws a wall (one pixel) where the boxes of two different rooms meet or overlap, but in
    open doors (:func:`boxmap.mapping.topo_render.room_walls`); False: the boxes' union is free, so two
    rooms whose boxes touch have no wall between them."""
    rooms: dict[int, RoomBox] = field(default_factory=dict)
    doors: dict[int, DoorBox] = field(default_factory=dict)
    same_room: set = field(default_factory=set)
    n_updates: int = 0
    _next_room: int = 0
    _next_door: int = 0

    # --- construction ----------------------------------------------------------------------------------
    def add_room(self, box, score=1.0, exact=False) -> int:
        """Store a room box (world pixels) under a new id, which it returns."""
        k = self._next_room
        self._next_room += 1
        self.rooms[k] = RoomBox(
            np.asarray(box, dtype=np.float64).copy(), float(score), self.n_updates, bool(exact)
        )
        return k


    def add_door(self, box, rooms, score=1.0) -> int:
        """Store a door box between room ids ``rooms`` under a new id, which it returns."""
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
        ids = [g.add_room(b) for b in np.asarray(room_boxes, dtype=np.float64).reshape(-1, 4)]
        for b, (i, j) in zip(np.asarray(door_boxes, dtype=np.float64).reshape(-1, 4),
                             np.asarray(door_rooms, dtype=np.int64).reshape(-1, 2), strict=True):
            if i != j:
                g.add_door(b, (ids[i], ids[j]))
        if check_map is not None:
            g.check_doors(check_map)
        g.link_same_room(check_map)
        return g

    def crop_window(self, pose_rc) -> np.ndarray:
        s = self.crop_size
        r0, c0 = pose_rc[0] - s // 2, pose_rc[1] - s // 2
        return np.array([c0, r0, c0 + s, r0 + s], dtype=np.float64)

    # --- update ----------------------------------------------------------------------------------------
    def update(self, pred, pose_rc, check_map: np.ndarray | None = None,
               scan: np.ndarray | None = None) -> dict:
        """Merge a :class:`~boxmap.model.postprocess.CropPrediction` made at robot cell ``pose_rc`` into the
        graph (steps 1-6 of the module docstring, :mod:`boxmap.mapping.topo_update`).

        ``scan``: the world map of this measurement alone (uint8 codes), which says how much of each box was
        measured (:attr:`RoomBox.measured`, for :attr:`keep_measured`).

        Returns ``{"room_ids": [...], "door_ids": [...]}``: the node id each predicted room (its first part
        when a wall split it) and door ended up as (``-1`` where dropped), for pictures and tests.
        """
        self.n_updates += 1
        win = self.crop_window(pose_rc)
        # 1. the prediction's rooms in the world frame; duplicates within it (higher score wins)
        new = predicted_rooms(self, pred, pose_rc, check_map)
        alias, kept = drop_duplicates(new.boxes, new.scores, new.ok, self.iou_match, self.nms_iomin)
        # 2. kept new boxes replace the stored ones they match
        old_ids, new_id = match_stored_rooms(self, new.boxes, kept, win)
        touched = place_rooms(self, new, kept, new_id, win, scan)
        # 3. unmatched stored boxes: forget what the crop saw or what a new box overrides
        forget_rooms(self, old_ids, touched, win, check_map)
        part_ids, rooms = room_ids(self, new, alias, new_id)
        # 4. doors
        db, dr, ds = predicted_doors(self, pred, pose_rc, new)
        old_door_ids, touched_d, door_ids = place_doors(self, db, dr, ds, part_ids)
        forget_doors(self, old_door_ids, touched_d, win)
        # 5. multi-box rooms, 6. door check
        self.link_same_room(check_map)
        if check_map is not None:
            self.check_doors(check_map)
        return {"room_ids": rooms, "door_ids": [k for _, k in sorted(door_ids)]}

    def split_box(self, box, check_map: np.ndarray, depth: int = 2) -> list[np.ndarray]:
        """``box`` cut along observed walls that cross it (step 1), recursively up to ``depth`` cuts
        (:func:`boxmap.mapping.topo_checks.split_box` with ``split_share`` and ``min_side_px``)."""
        return topo_checks.split_box(box, check_map, self.split_share, self.min_side_px, depth)

    def snap_box(self, box, check_map: np.ndarray) -> np.ndarray:
        """Move each edge of ``box`` by at most ``snap_px`` onto an observed wall (step 1): the edge goes
        where the cells just outside are OCCUPIED and those just inside FREE along at least
        ``snap_min_share`` of its side (:func:`boxmap.mapping.snapping.snap_box`, shared with crop
        refinement)."""
        return snap_box(box, check_map, self.snap_px, self.snap_min_share, self.min_side_px,
                        self.snap_min_seen)

    def contradicted(self, box, check_map: np.ndarray) -> bool:
        """Whether the known cells of ``box`` on ``check_map`` are mostly OCCUPIED (step 1)."""
        return topo_checks.contradicted(box, check_map, self.min_known_share, self.max_occupied_share)

    # --- doors -----------------------------------------------------------------------------------------
    def crossing_axis(self, door: DoorBox) -> int:
        """0 when the door's rooms lie left/right of each other (one crosses it along u), 1 for up/down."""
        return topo_checks.crossing_axis(self.rooms[door.rooms[0]].box, self.rooms[door.rooms[1]].box)

    def door_passable(self, door: DoorBox, check_map: np.ndarray) -> bool:
        """The door check of the module docstring on ``check_map`` (uint8 occupancy codes)."""
        axis = self.crossing_axis(door)
        return topo_checks.door_passable(door.box, axis, check_map, self.door_check_ext_px)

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
        """A copy of the graph checked once against a whole accumulated map ``grid`` (the episode's end):
        rooms the map shows whole become exact, measured openings doors
        (:func:`boxmap.mapping.consolidate.consolidated` says how)."""
        return consolidate.consolidated(self, grid, match_iou, min_seen_free, max_boxes, coverage)

    def without_rooms(self, ids) -> TopoGraph:
        """A copy of the graph without the room boxes ``ids`` and the doors that touch them."""
        drop = {int(k) for k in ids}
        g = copy.deepcopy(self)
        g.rooms = {k: r for k, r in g.rooms.items() if k not in drop}
        g.doors = {k: d for k, d in g.doors.items() if not drop.intersection(d.rooms)}
        g.same_room = {e for e in g.same_room if not drop.intersection(e)}
        return g

    # --- rendering -------------------------------------------------------------------------------------
    def free_mask(self, shape=None, open_doors_only: bool = True, doors: bool = True) -> np.ndarray:
        shape = tuple(shape or self.shape)
        free = np.zeros(shape, dtype=bool)
        for r in self.rooms.values():
            free[box_cells(r.box, shape)] = True
        if doors:
            free |= self.door_mask(shape, open_only=open_doors_only)
        return free

    def door_mask(self, shape=None, open_only: bool = True) -> np.ndarray:
        """Cells of the doors' boxes (the open ones only with ``open_only``)."""
        shape = tuple(shape or self.shape)
        out = np.zeros(shape, dtype=bool)
        for d in self.doors.values():
            if d.open or not open_only:
                out[box_cells(d.box, shape)] = True
        return out

    def render(self, shape=None) -> np.ndarray:
        """M̂^topo ``uint8 [H, W]``: FREE in boxes and open doors, OCCUPIED around them (and, with
        :attr:`room_walls`, where the boxes of two rooms meet), else UNKNOWN."""
        rooms = self.free_mask(shape, doors=False)
        doors = self.door_mask(rooms.shape)
        free = rooms | doors
        out = np.full(free.shape, UNKNOWN, dtype=np.uint8)
        walled = free if self.door_rings or not self.doors else rooms
        ring = cv2.dilate(walled.astype(np.uint8), np.ones((3, 3), np.uint8), borderType=cv2.BORDER_CONSTANT,
                          borderValue=0).astype(bool) & ~free
        out[ring] = OCCUPIED
        out[free] = FREE
        if self.room_walls and len(self.rooms) > 1:
            out[room_walls(self, free.shape) & ~doors] = OCCUPIED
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
