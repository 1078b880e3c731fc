"""Floorplan types: boxes, rooms (one box or several overlapping boxes), doors and plans, in metres.

A :class:`Floorplan` describes free space: each room is the union of its boxes; everything that no room or
door covers is wall (or outside, which the raster treats the same). Two rooms are separated by a wall: a
gap between facing box edges. A door is a square box straddling the wall shared by exactly two rooms; it
opens that wall where it lies.

Validation (:meth:`Floorplan.validate`, run on construction) raises :class:`~boxmap.errors.FloorplanError`
for degenerate boxes, boxes of one room that do not form one connected overlapping group, boxes of two
rooms that overlap, a door that does not straddle a wall shared by its two rooms, and a room that no chain
of doors reaches.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from boxmap.errors import FloorplanError

EPS = 1e-6
MAX_WALL = 0.6
"""Widest gap between two rooms' facing edges that still counts as one shared wall, in metres."""


@dataclass(frozen=True, order=True)
class Box:
    """Axis-aligned box ``(x0, y0, x1, y1)`` in metres with ``x0 < x1`` and ``y0 < y1``."""

    x0: float
    y0: float
    x1: float
    y1: float

    def __post_init__(self) -> None:
        vals = (self.x0, self.y0, self.x1, self.y1)
        if not all(math.isfinite(v) for v in vals):
            raise FloorplanError(f"box {vals} has a non-finite coordinate")
        if not (self.x1 - self.x0 > EPS and self.y1 - self.y0 > EPS):
            raise FloorplanError(f"degenerate box {vals}: need x0 < x1 and y0 < y1")
        for name, v in zip(("x0", "y0", "x1", "y1"), vals, strict=True):
            object.__setattr__(self, name, float(v))

    @property
    def width(self) -> float:
        return self.x1 - self.x0

    @property
    def height(self) -> float:
        return self.y1 - self.y0

    @property
    def area(self) -> float:
        return self.width * self.height

    @property
    def center(self) -> tuple[float, float]:
        return ((self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2)

    def as_tuple(self) -> tuple[float, float, float, float]:
        return (self.x0, self.y0, self.x1, self.y1)

    def intersection_area(self, other: Box) -> float:
        w = min(self.x1, other.x1) - max(self.x0, other.x0)
        h = min(self.y1, other.y1) - max(self.y0, other.y0)
        return max(w, 0.0) * max(h, 0.0)

    def overlaps(self, other: Box, tol: float = EPS) -> bool:
        """True when the two boxes share an area wider than ``tol`` in both axes."""
        w = min(self.x1, other.x1) - max(self.x0, other.x0)
        h = min(self.y1, other.y1) - max(self.y0, other.y0)
        return w > tol and h > tol

    def contains_point(self, x: float, y: float) -> bool:
        return self.x0 <= x < self.x1 and self.y0 <= y < self.y1

    def shifted(self, dx: float, dy: float) -> Box:
        return Box(self.x0 + dx, self.y0 + dy, self.x1 + dx, self.y1 + dy)

    def scaled(self, s: float) -> Box:
        return Box(self.x0 * s, self.y0 * s, self.x1 * s, self.y1 * s)


@dataclass(frozen=True)
class Room:
    """A room: one box, or several overlapping boxes (L-, T- and other rectilinear shapes)."""

    boxes: tuple[Box, ...]
    category: str = "room"

    def __post_init__(self) -> None:
        boxes = tuple(self.boxes)
        if not boxes:
            raise FloorplanError("a room needs at least one box")
        object.__setattr__(self, "boxes", boxes)

    @property
    def area(self) -> float:
        """Area of the union of the boxes (inclusion-exclusion over a coordinate grid)."""
        xs = sorted({b.x0 for b in self.boxes} | {b.x1 for b in self.boxes})
        ys = sorted({b.y0 for b in self.boxes} | {b.y1 for b in self.boxes})
        total = 0.0
        for xa, xb in zip(xs, xs[1:], strict=False):
            for ya, yb in zip(ys, ys[1:], strict=False):
                cx, cy = (xa + xb) / 2, (ya + yb) / 2
                if any(b.contains_point(cx, cy) for b in self.boxes):
                    total += (xb - xa) * (yb - ya)
        return total

    @property
    def bbox(self) -> Box:
        return Box(
            min(b.x0 for b in self.boxes),
            min(b.y0 for b in self.boxes),
            max(b.x1 for b in self.boxes),
            max(b.y1 for b in self.boxes),
        )

    @property
    def center(self) -> tuple[float, float]:
        """Area-weighted centre of the boxes."""
        w = sum(b.area for b in self.boxes)
        return (
            sum(b.center[0] * b.area for b in self.boxes) / w,
            sum(b.center[1] * b.area for b in self.boxes) / w,
        )

    def contains_point(self, x: float, y: float) -> bool:
        return any(b.contains_point(x, y) for b in self.boxes)


@dataclass(frozen=True)
class Door:
    """A square box straddling the wall shared by rooms ``rooms[0]`` and ``rooms[1]`` (indices)."""

    box: Box
    rooms: tuple[int, int]

    def __post_init__(self) -> None:
        a, b = (int(r) for r in self.rooms)
        if a == b:
            raise FloorplanError(f"door {self.box.as_tuple()} connects room {a} to itself")
        object.__setattr__(self, "rooms", (min(a, b), max(a, b)))

    @property
    def center(self) -> tuple[float, float]:
        return self.box.center

    @property
    def width(self) -> float:
        """Side of the door square, the opening width."""
        return max(self.box.width, self.box.height)


def shared_wall(a: Box, b: Box, max_wall: float = MAX_WALL) -> tuple[str, float, float, float, float] | None:
    """The wall between two boxes of different rooms, if their facing edges are close and overlap.

    Returns ``(axis, w0, w1, s0, s1)``: ``axis`` is ``"x"`` when the wall is vertical (the boxes face each
    other across x), ``[w0, w1]`` the wall's extent across it, ``[s0, s1]`` the overlap of the facing
    edges along it. ``None`` when the boxes do not face each other across a gap of at most ``max_wall``.
    """
    for axis, (a0, a1, b0, b1, a_s0, a_s1, b_s0, b_s1) in (
        ("x", (a.x0, a.x1, b.x0, b.x1, a.y0, a.y1, b.y0, b.y1)),
        ("y", (a.y0, a.y1, b.y0, b.y1, a.x0, a.x1, b.x0, b.x1)),
    ):
        s0, s1 = max(a_s0, b_s0), min(a_s1, b_s1)
        if s1 - s0 <= EPS:
            continue
        for lo, hi in ((a1, b0), (b1, a0)):
            gap = hi - lo
            if -EPS <= gap <= max_wall + EPS:
                return axis, lo, hi, s0, s1
    return None


@dataclass(frozen=True)
class Floorplan:
    """Rooms and doors of one building, in metres.

    Attributes:
        rooms: the rooms; a door refers to rooms by index into this tuple.
        doors: the doors.
        name: an identifier (file stem, generator seed, dataset id).
        meta: free-form provenance (source format, generator parameters, conversion error).
    """

    rooms: tuple[Room, ...]
    doors: tuple[Door, ...] = ()
    name: str = ""
    meta: dict = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "rooms", tuple(self.rooms))
        object.__setattr__(self, "doors", tuple(self.doors))
        self.validate()

    # --- derived -------------------------------------------------------------------------------------
    @property
    def boxes(self) -> list[tuple[int, Box]]:
        """Every room box with the index of its room."""
        return [(i, b) for i, r in enumerate(self.rooms) for b in r.boxes]

    @property
    def bbox(self) -> Box:
        boxes = [b for _, b in self.boxes] + [d.box for d in self.doors]
        return Box(
            min(b.x0 for b in boxes),
            min(b.y0 for b in boxes),
            max(b.x1 for b in boxes),
            max(b.y1 for b in boxes),
        )

    def door_graph(self):
        """networkx ``MultiGraph`` with one node per room and one edge per door (key = door index)."""
        import networkx as nx  # deferred: networkx is slow to import and only this method needs it

        g = nx.MultiGraph()
        for i, r in enumerate(self.rooms):
            g.add_node(i, center=r.center, category=r.category)
        for k, d in enumerate(self.doors):
            g.add_edge(*d.rooms, key=k, center=d.center)
        return g

    def room_at(self, x: float, y: float) -> int | None:
        for i, r in enumerate(self.rooms):
            if r.contains_point(x, y):
                return i
        return None

    def translated(self, dx: float, dy: float) -> Floorplan:
        rooms = tuple(Room(tuple(b.shifted(dx, dy) for b in r.boxes), r.category) for r in self.rooms)
        doors = tuple(Door(d.box.shifted(dx, dy), d.rooms) for d in self.doors)
        return Floorplan(rooms, doors, self.name, dict(self.meta))

    # --- validation ----------------------------------------------------------------------------------
    def validate(self, require_doors: bool = True) -> None:
        """Raise :class:`FloorplanError` naming the first problem found."""
        if not self.rooms:
            raise FloorplanError(f"plan {self.name!r} has no rooms")
        for i, room in enumerate(self.rooms):
            _check_connected_boxes(i, room.boxes)
        indexed = self.boxes
        for p, (i, a) in enumerate(indexed):
            for j, b in indexed[p + 1 :]:
                if i != j and a.overlaps(b):
                    raise FloorplanError(
                        f"rooms {i} and {j} overlap: boxes {a.as_tuple()} and {b.as_tuple()}"
                    )
        n = len(self.rooms)
        for k, d in enumerate(self.doors):
            i, j = d.rooms
            if j >= n:
                raise FloorplanError(f"door {k} refers to room {j}, but the plan has {n} rooms")
            if not _door_on_shared_wall(d, self.rooms[i], self.rooms[j]):
                raise FloorplanError(
                    f"door {k} at {d.box.as_tuple()} does not straddle a wall shared by rooms {i} and {j}"
                )
        if require_doors and n > 1:
            unreached = _unreached_rooms(n, [d.rooms for d in self.doors])
            if unreached:
                raise FloorplanError(f"no door reaches room(s) {sorted(unreached)} from room 0")


def _check_connected_boxes(i: int, boxes: Sequence[Box]) -> None:
    seen, stack = {0}, [0]
    while stack:
        p = stack.pop()
        for q in range(len(boxes)):
            if q not in seen and boxes[p].overlaps(boxes[q]):
                seen.add(q)
                stack.append(q)
    if len(seen) != len(boxes):
        lone = [boxes[q].as_tuple() for q in range(len(boxes)) if q not in seen]
        raise FloorplanError(f"room {i}: boxes {lone} do not overlap the rest of the room")


def _door_on_shared_wall(d: Door, ra: Room, rb: Room, tol: float = 0.02) -> bool:
    """The door crosses a wall between a box of each room, and its opening lies along their shared edge."""
    for a in ra.boxes:
        for b in rb.boxes:
            w = shared_wall(a, b)
            if w is None:
                continue
            axis, w0, w1, s0, s1 = w
            lo, hi = (d.box.x0, d.box.x1) if axis == "x" else (d.box.y0, d.box.y1)
            a_lo, a_hi = (d.box.y0, d.box.y1) if axis == "x" else (d.box.x0, d.box.x1)
            crosses = lo <= w0 + tol and hi >= w1 - tol
            along = a_lo >= s0 - tol and a_hi <= s1 + tol
            if crosses and along:
                return True
    return False


def _unreached_rooms(n: int, edges: Iterable[tuple[int, int]]) -> set[int]:
    adj: dict[int, set[int]] = {i: set() for i in range(n)}
    for a, b in edges:
        adj[a].add(b)
        adj[b].add(a)
    seen, stack = {0}, [0]
    while stack:
        p = stack.pop()
        for q in adj[p] - seen:
            seen.add(q)
            stack.append(q)
    return set(range(n)) - seen
