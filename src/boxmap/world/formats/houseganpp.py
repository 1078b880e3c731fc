"""House-GAN++ JSON (Nauata et al. 2021): RPLAN plans as typed boxes and wall edges.

Keys: ``room_type`` (a code per entry: :data:`ROOM_TYPES`; 15 front door, 17 interior door), ``boxes``
(``[x0, y0, x1, y1]`` per entry, in the 256 x 256 pixel frame of the RPLAN image, *inclusive* pixel
indices: ``[72, 161, 124, 220]`` is columns 72-124 and rows 161-220), ``edges`` (``[x0, y0, x1, y1, type,
...]`` outline segments, same frame) and ``ed_rm`` (the entry, or entries, each edge belongs to).

Reader: a room's pixel mask is the polygon traced by its own edges (those whose first ``ed_rm`` entry is
the room), filled inclusive of its boundary; a room without edges falls back to its box (a box is the
room's bounding box, which for L-shaped rooms covers neighbours: hence the outlines). Larger rooms are
painted first so that a smaller room nested in a larger one's box keeps its pixels. Interior doors (17)
are thin boxes in the walls: their pixels, outside rooms, are the door mask for
:func:`~.openings.find_openings` and :func:`~.openings.door_box`, as for the RPLAN PNG reader. Front doors
(15) lead outside and are kept in ``meta["front_doors"]``.

Scale: as for RPLAN PNG, :data:`~.rplan_png.DEFAULT_PIXEL_SIZE` (18 m / 256 px) unless ``pixel_size`` is
given, so that plan ``0`` read from ``png/0.png`` and from ``houseganpp_json/0.json`` coincide.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from boxmap.errors import FormatError
from boxmap.world.floorplan import Floorplan
from boxmap.world.formats.common import load_json, numbers, parse_json, require
from boxmap.world.formats.labels import plan_from_labels
from boxmap.world.formats.rplan_png import DEFAULT_PIXEL_SIZE

FORMAT_NAME = "houseganpp"
ROOM_TYPES = {
    1: "living_room",
    2: "kitchen",
    3: "bedroom",
    4: "bathroom",
    5: "balcony",
    6: "entrance",
    7: "dining_room",
    8: "study_room",
    10: "storage",
    16: "other",
}
FRONT_DOOR, INTERIOR_DOOR = 15, 17
SIZE = 256


def is_houseganpp(data) -> bool:
    return isinstance(data, dict) and "room_type" in data and "boxes" in data


def read(
    path,
    pixel_size: float = DEFAULT_PIXEL_SIZE,
    max_boxes: int = 8,
    min_box: float = 0.3,
    min_room_area: float = 0.5,
) -> Floorplan:
    """Read a House-GAN++ JSON file into a :class:`Floorplan` (see the module docstring)."""
    return from_dict(load_json(path), path, pixel_size, max_boxes, min_box, min_room_area)


def loads(data: bytes | str, path="<bytes>", **kw) -> Floorplan:
    """:func:`read` of a file's contents (``path`` names it in messages; ``kw`` as for :func:`read`)."""
    return from_dict(parse_json(data, path), path, **kw)


def from_dict(
    data,
    path="<dict>",
    pixel_size: float = DEFAULT_PIXEL_SIZE,
    max_boxes: int = 8,
    min_box: float = 0.3,
    min_room_area: float = 0.5,
) -> Floorplan:
    """A :class:`Floorplan` from a parsed House-GAN++ dictionary: parse and validate the entries, paint the
    rooms' masks and the door mask, then build (see the module docstring)."""
    if not pixel_size > 0:
        raise ValueError(f"pixel_size must be positive, got {pixel_size}")
    types, boxes, outline = _parse(data, path)
    rooms, size = _validate(path, types, boxes)
    labels = _labels(rooms, boxes, outline, size)
    categories = [ROOM_TYPES.get(types[k], "room") for k in rooms]
    door, front = _doors(types, boxes, size, pixel_size)
    name = Path(str(path)).stem
    return plan_from_labels(
        path,
        labels,
        categories,
        door,
        pixel_size,
        (0.0, 0.0),
        source=FORMAT_NAME,
        name=name,
        max_boxes=max_boxes,
        min_box=min_box,
        min_room_area=min_room_area,
        meta={"pixel_size": pixel_size, "front_doors": front},
    )


def _parse(data, path):
    """Room-type codes, boxes and each room's outline points (from its edges); :class:`FormatError` for
    a malformed dictionary."""
    if not isinstance(data, dict):
        raise FormatError(path, "top level must be a JSON object")
    types = require(path, data, "room_type", list)
    boxes_raw = require(path, data, "boxes", list)
    if len(types) != len(boxes_raw):
        raise FormatError(path, f"'room_type' has {len(types)} entries but 'boxes' has {len(boxes_raw)}")
    if not all(isinstance(t, int) and not isinstance(t, bool) for t in types):
        raise FormatError(path, "'room_type' must hold integer codes")
    boxes = [numbers(path, b, 4, f"box {k}") for k, b in enumerate(boxes_raw)]
    edges = data.get("edges", []) or []
    ed_rm = data.get("ed_rm", []) or []
    if not isinstance(edges, list) or not isinstance(ed_rm, list):
        raise FormatError(path, "'edges' and 'ed_rm' must be lists")
    if edges and len(edges) != len(ed_rm):
        raise FormatError(path, f"'edges' has {len(edges)} entries but 'ed_rm' has {len(ed_rm)}")
    outline: dict[int, list[tuple[float, float]]] = {}
    for k, (e, owners) in enumerate(zip(edges, ed_rm, strict=False)):
        if not isinstance(e, list) or len(e) < 4:
            raise FormatError(path, f"edge {k} must start with 4 coordinates")
        x0, y0, _, _ = numbers(path, e[:4], 4, f"edge {k}", limit=4 * SIZE)
        if not isinstance(owners, list) or not owners or not isinstance(owners[0], int):
            raise FormatError(path, f"'ed_rm' entry {k} must list room indices")
        outline.setdefault(owners[0], []).append((x0, y0))
    return types, boxes, outline


def _validate(path, types, boxes) -> tuple[list[int], int]:
    """The entries that are rooms and the side of the pixel frame; :class:`FormatError` when there is no
    room or a box lies outside the frame."""
    rooms = [k for k, t in enumerate(types) if t not in (FRONT_DOOR, INTERIOR_DOOR)]
    if not rooms:
        raise FormatError(path, "no rooms (every entry is a door)")
    lo = min(min(b[0], b[1]) for b in boxes)
    hi = max(max(b[2], b[3]) for b in boxes)
    if lo < 0 or hi >= 4 * SIZE:
        raise FormatError(path, f"box coordinates outside the pixel frame ({lo}..{hi})")
    return rooms, max(SIZE, int(np.ceil(hi)) + 2)


def _box_mask(b, size: int) -> np.ndarray:
    """The pixels of an inclusive pixel box ``[x0, y0, x1, y1]``."""
    m = np.zeros((size, size), dtype=bool)
    x0, y0, x1, y1 = (int(round(v)) for v in b)
    m[y0 : y1 + 1, x0 : x1 + 1] = True
    return m


def _labels(rooms, boxes, outline, size) -> np.ndarray:
    """Label image of the rooms' masks (their outline polygon, else their box), larger rooms painted first."""
    masks = {}
    for k in rooms:
        poly = outline.get(k)
        if poly and len(poly) >= 3:
            m = np.zeros((size, size), dtype=np.uint8)
            cv2.fillPoly(m, [np.round(poly).astype(np.int32)], 1)
            masks[k] = m.astype(bool)
        else:
            masks[k] = _box_mask(boxes[k], size)
    labels = np.full((size, size), -1, dtype=np.int64)
    order = sorted(rooms, key=lambda k: -int(masks[k].sum()))
    for k in order:
        labels[masks[k]] = rooms.index(k)
    return labels


def _doors(types, boxes, size, pixel_size):
    """The interior doors' pixel mask and the front doors as boxes in metres."""
    door = np.zeros((size, size), dtype=bool)
    front = []
    for k, t in enumerate(types):
        if t == INTERIOR_DOOR:
            door |= _box_mask(boxes[k], size)
        elif t == FRONT_DOOR:
            x0, y0, x1, y1 = boxes[k]
            front.append([x0 * pixel_size, y0 * pixel_size, (x1 + 1) * pixel_size, (y1 + 1) * pixel_size])
    return door, front
