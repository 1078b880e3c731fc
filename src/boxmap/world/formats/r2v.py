"""Raster-to-Vector floorplan text files (Liu et al. 2017, LIFULL HOME'S apartments).

One element per line, tab-separated ``x1 y1 x2 y2 category d1 d2``, in pixels of the original image.
``wall`` and ``door`` lines are segments (a door lies on a wall line and opens it); room-type lines
(``bedroom``, ``kitchen``, ...) are small boxes *inside* a room, not its extent; icon lines
(:data:`ICONS`) are furniture and fixtures and are ignored.

Reader:

1. scale: ``pixel_size`` metres per source pixel when given; otherwise from the doors: the median door
   segment length is taken to be ``door_width`` metres (README: a door is about 0.8 m wide).
   ``meta["pixel_size"]`` and ``meta["scale_from"]`` (``"parameter"`` or ``"doors"``) record which;
2. walls *and* doors are drawn, ``wall_thickness`` thick, into a raster at ``resolution`` m/px; the
   4-connected regions that the walls enclose (not touching the raster's border) are the rooms;
   regions smaller than ``min_room_area`` are dropped;
3. a room's category is the most common room-type label whose box falls in it (``"room"`` when none);
4. each door segment, drawn a little thicker and kept where it covers wall, is the door mask: openings
   between the rooms on its two sides become square door boxes straddling the wall (doors to the
   outside are counted in ``meta["exterior_doors"]``);
5. rooms as boxes (:func:`~boxmap.geometry.rectangles.decompose_region`); rooms that no door
   reaches (pipe spaces, closets drawn without doors) are dropped and listed in ``meta["dropped_rooms"]``.

World frame: ``x = x_px * pixel_size``, ``y = y_px * pixel_size`` (image rows grow downwards, like ours).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from boxmap.errors import FormatError
from boxmap.world.floorplan import Floorplan
from boxmap.world.formats.common import decode_text, read_bytes
from boxmap.world.formats.labels import plan_from_labels

FORMAT_NAME = "r2v"
ICONS = frozenset(
    {"washing_basin", "cooking_counter", "bathtub", "toilet", "special", "stairs", "entrance", "point"}
)
"""Categories that mark fixtures, not rooms."""
DEFAULT_DOOR_WIDTH = 0.8
"""Metres taken for the median door when no ``pixel_size`` is given."""
SHIFT = 4
MAX_COORD = 1e6
"""Largest coordinate (source pixels) a line may have."""
SCALES = (1e-5, 10.0)
"""Plausible metres per source pixel when the scale comes from the doors."""
"""Fixed-point bits for sub-pixel line ends (cv2 drawing)."""
Element = tuple[float, float, float, float, str]
"""``(x1, y1, x2, y2, category)`` of one line of the file."""


def parse(path) -> list[Element]:
    """The elements of an R2V file as ``(x1, y1, x2, y2, category)``; :class:`FormatError` if malformed."""
    return parse_text(read_bytes(path), path)


def parse_text(data: bytes | str, path="<bytes>") -> list[Element]:
    """:func:`parse` of a file's contents (``path`` names it in messages)."""
    text = decode_text(data, path)
    out = []
    for n, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        fields = line.strip().split("\t")
        if len(fields) < 5:
            fields = line.split()
        if len(fields) < 5:
            raise FormatError(
                path, f"line {n}: expected 'x1 y1 x2 y2 category ...', got {line.strip()!r:.60}"
            )
        try:
            x1, y1, x2, y2 = (float(v) for v in fields[:4])
        except ValueError:
            raise FormatError(path, f"line {n}: coordinates are not numbers: {line.strip()!r:.60}") from None
        if not all(math.isfinite(v) for v in (x1, y1, x2, y2)):
            raise FormatError(path, f"line {n}: non-finite coordinate")
        if max(abs(x1), abs(y1), abs(x2), abs(y2)) > MAX_COORD:
            raise FormatError(path, f"line {n}: implausible coordinate (more than {MAX_COORD:g} px)")
        out.append((x1, y1, x2, y2, fields[4].strip()))
    if not out:
        raise FormatError(path, "empty file")
    return out


def read(
    path,
    pixel_size: float | None = None,
    door_width: float = DEFAULT_DOOR_WIDTH,
    resolution: float = 0.05,
    wall_thickness: float = 0.15,
    min_room_area: float = 0.5,
    max_boxes: int = 8,
    min_box: float = 0.3,
) -> Floorplan:
    """Read an R2V text file into a :class:`Floorplan`: parse, validate (walls, scale, size), rasterise,
    then build (see the module docstring)."""
    return loads(read_bytes(path), path, pixel_size, door_width, resolution, wall_thickness, min_room_area,
                 max_boxes, min_box)


def loads(
    data: bytes | str,
    path="<bytes>",
    pixel_size: float | None = None,
    door_width: float = DEFAULT_DOOR_WIDTH,
    resolution: float = 0.05,
    wall_thickness: float = 0.15,
    min_room_area: float = 0.5,
    max_boxes: int = 8,
    min_box: float = 0.3,
) -> Floorplan:
    """:func:`read` of a file's contents (``path`` names it in messages)."""
    walls, doors, room_labels = _split(path, parse_text(data, path))
    scale, scale_from, door_len = _scale(path, doors, pixel_size, door_width)
    frame = _frame(path, walls + doors, scale, float(resolution))
    thick = max(1, int(round(wall_thickness / frame.res)))
    wall, door_mask = _draw(frame, walls, doors, thick)
    labels, n_rooms = _rooms(wall, frame.res, min_room_area)
    categories = _categories(frame, labels, n_rooms, room_labels)
    p = Path(str(path))
    name = f"{p.parent.name}_{p.stem}" if p.parent.name else p.stem
    return plan_from_labels(
        path,
        labels,
        categories,
        door_mask,
        frame.res,
        (frame.ox, frame.oy),
        source=FORMAT_NAME,
        name=name,
        free_mask=(labels >= 0) | door_mask,
        max_boxes=max_boxes,
        min_box=min_box,
        min_room_area=min_room_area,
        meta={
            "pixel_size": scale,
            "scale_from": scale_from,
            "exterior_doors": _exterior_doors(door_mask, labels, thick),
            "median_door_px": float(np.median(door_len)) if door_len else None,
        },
    )


def _split(path, elems: list[Element]) -> tuple[list[Element], list[Element], list[Element]]:
    """Wall lines, door lines and room-type lines (icons left out); :class:`FormatError` without walls."""
    walls = [e for e in elems if e[4] == "wall"]
    doors = [e for e in elems if e[4] == "door"]
    room_labels = [e for e in elems if e[4] not in ICONS and e[4] not in ("wall", "door")]
    if not walls:
        raise FormatError(path, "no wall lines")
    return walls, doors, room_labels


def _scale(path, doors: list[Element], pixel_size: float | None, door_width: float):
    """Metres per source pixel, where it came from (``"parameter"`` or ``"doors"``), the door lengths."""
    door_len = [math.hypot(e[2] - e[0], e[3] - e[1]) for e in doors]
    door_len = [v for v in door_len if v > 0]
    if pixel_size is not None:
        if not pixel_size > 0:
            raise ValueError(f"pixel_size must be positive, got {pixel_size}")
        return float(pixel_size), "parameter", door_len
    if door_len:
        scale = door_width / float(np.median(door_len))
        if not SCALES[0] <= scale <= SCALES[1]:
            raise FormatError(path, f"doors of {float(np.median(door_len)):.3g} px give an implausible scale "
                              f"({scale:.3g} m/px; pass pixel_size)")
        return scale, "doors", door_len
    raise FormatError(path, "no door lines to infer the scale from; pass pixel_size")


@dataclass(frozen=True)
class _Frame:
    """The raster the lines are drawn into: source pixels -> metres (``scale``), origin, size."""

    scale: float
    res: float
    ox: float
    oy: float
    rows: int
    cols: int

    def px(self, x: float, y: float) -> tuple[int, int]:
        """Fixed-point (``SHIFT`` bits) raster coordinates of the source point ``(x, y)``."""
        u = ((x * self.scale - self.ox) / self.res - 0.5) * (1 << SHIFT)
        v = ((y * self.scale - self.oy) / self.res - 0.5) * (1 << SHIFT)
        return int(round(u)), int(round(v))


def _frame(path, lines: list[Element], scale: float, res: float, margin: float = 1.0) -> _Frame:
    """A raster covering every line with ``margin`` metres; :class:`FormatError` when too large."""
    pts = np.array([c for e in lines for c in ((e[0], e[1]), (e[2], e[3]))]) * scale
    ox = float(np.floor((pts[:, 0].min() - margin) / res) * res)
    oy = float(np.floor((pts[:, 1].min() - margin) / res) * res)
    cols = int(np.ceil((pts[:, 0].max() + margin - ox) / res))
    rows = int(np.ceil((pts[:, 1].max() + margin - oy) / res))
    if rows * cols > 4e7:
        raise FormatError(path, f"plan too large to rasterise ({rows} x {cols} px at {res} m/px)")
    return _Frame(scale, res, ox, oy, rows, cols)


def _draw(frame: _Frame, walls: list[Element], doors: list[Element], thick: int):
    """The wall raster (walls and doors drawn ``thick`` px) and the door mask (door pixels on walls)."""
    px = frame.px
    wall = np.zeros((frame.rows, frame.cols), dtype=np.uint8)
    for x1, y1, x2, y2, _ in walls + doors:
        cv2.line(wall, px(x1, y1), px(x2, y2), 1, thick, cv2.LINE_8, SHIFT)
    # door pixels: the segment widened across (to cover the wall) but not lengthened (no line caps)
    door_px = np.zeros((frame.rows, frame.cols), dtype=np.uint8)
    half = (thick + 2) / 2 * frame.res / frame.scale
    for x1, y1, x2, y2, _ in doors:
        length = math.hypot(x2 - x1, y2 - y1)
        if length == 0:
            continue
        nx, ny = -(y2 - y1) / length * half, (x2 - x1) / length * half
        quad = [px(x1 + nx, y1 + ny), px(x2 + nx, y2 + ny), px(x2 - nx, y2 - ny), px(x1 - nx, y1 - ny)]
        cv2.fillConvexPoly(door_px, np.array(quad, dtype=np.int32), 1, cv2.LINE_8, SHIFT)
    return wall, (door_px > 0) & (wall > 0)


def _rooms(wall: np.ndarray, res: float, min_room_area: float) -> tuple[np.ndarray, int]:
    """Label image and count of the regions the walls enclose (off the border, at least ``min_room_area``)."""
    n, comp, stats, _ = cv2.connectedComponentsWithStats((wall == 0).astype(np.uint8), connectivity=4)
    border = set(np.unique(np.concatenate([comp[0], comp[-1], comp[:, 0], comp[:, -1]])).tolist())
    min_px = min_room_area / res**2
    region_ids = [k for k in range(1, n) if k not in border and stats[k, cv2.CC_STAT_AREA] >= min_px]
    labels = np.full(wall.shape, -1, dtype=np.int64)
    for k, cid in enumerate(region_ids):
        labels[comp == cid] = k
    return labels, len(region_ids)


def _categories(frame: _Frame, labels: np.ndarray, n_rooms: int, room_labels: list[Element]) -> list[str]:
    """Each room's most common room-type label among the label boxes that fall in it (``"room"`` if none)."""
    votes: list[dict[str, int]] = [{} for _ in range(n_rooms)]
    for x1, y1, x2, y2, cat in room_labels:
        c0, r0 = (int(v) >> SHIFT for v in frame.px(min(x1, x2), min(y1, y2)))
        c1, r1 = (int(v) >> SHIFT for v in frame.px(max(x1, x2), max(y1, y2)))
        patch = labels[max(r0, 0) : max(r1 + 1, 0), max(c0, 0) : max(c1 + 1, 0)]
        inside = patch[patch >= 0]
        if inside.size:
            k = int(np.bincount(inside).argmax())
            votes[k][cat] = votes[k].get(cat, 0) + 1
    return [max(v, key=lambda c: v[c]) if v else "room" for v in votes]


def _exterior_doors(door_mask: np.ndarray, labels: np.ndarray, thick: int) -> int:
    """Door pieces with a room on one side only: they lead outside."""
    exterior = 0
    n_d, comp_d = cv2.connectedComponents(door_mask.astype(np.uint8), connectivity=8)
    for k in range(1, n_d):
        m = cv2.dilate((comp_d == k).astype(np.uint8), np.ones((3 + 2 * thick,) * 2, np.uint8)) > 0
        if len(np.unique(labels[m & (labels >= 0)])) == 1:
            exterior += 1
    return exterior
