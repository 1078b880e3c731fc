"""BoxMap's own JSON floorplan format: an exact, lossless round trip.

Schema (version 1)::

    {"format": "boxmap-floorplan", "version": 1, "name": "...",
     "rooms": [{"category": "bedroom", "boxes": [[x0, y0, x1, y1], ...]}, ...],
     "doors": [{"box": [x0, y0, x1, y1], "rooms": [i, j]}, ...],
     "meta": {...}}

Coordinates are metres. Floats are written with ``repr`` precision (Python's ``json`` does this), so
``read(write(plan)) == plan`` exactly (rooms, doors, name; ``meta`` too when it is JSON-serialisable:
tuples come back as lists, non-string keys as strings).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from boxmap.errors import FormatError
from boxmap.world.floorplan import Box, Door, Floorplan, Room
from boxmap.world.formats.common import build_plan, load_json, numbers, parse_json, require

FORMAT_NAME = "boxmap-floorplan"
VERSION = 1


def to_dict(plan: Floorplan) -> dict:
    return {
        "format": FORMAT_NAME,
        "version": VERSION,
        "name": plan.name,
        "rooms": [
            {"category": r.category, "boxes": [list(b.as_tuple()) for b in r.boxes]} for r in plan.rooms
        ],
        "doors": [{"box": list(d.box.as_tuple()), "rooms": list(d.rooms)} for d in plan.doors],
        "meta": plan.meta,
    }


def write(plan: Floorplan, path) -> Path:
    """Write ``plan`` to ``path`` (JSON); returns the path."""
    path = Path(path)
    try:
        text = json.dumps(to_dict(plan), indent=1, allow_nan=False, default=_jsonable)
    except (TypeError, ValueError) as e:
        raise FormatError(path, f"cannot serialise the plan's meta: {e}") from None
    path.write_text(text + "\n", encoding="utf-8")
    return path


def _jsonable(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (set, frozenset)):
        return sorted(obj)
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def is_native(data) -> bool:
    return isinstance(data, dict) and data.get("format") == FORMAT_NAME


def from_dict(data, path="<dict>") -> Floorplan:
    if not isinstance(data, dict):
        raise FormatError(path, "top level must be a JSON object")
    fmt = data.get("format")
    if fmt != FORMAT_NAME:
        raise FormatError(path, f"not a BoxMap floorplan (format {fmt!r}, expected {FORMAT_NAME!r})")
    version = data.get("version")
    if version != VERSION:
        raise FormatError(
            path, f"unsupported {FORMAT_NAME} version {version!r} (this reader knows {VERSION})"
        )
    name = data.get("name", "")
    if not isinstance(name, str):
        raise FormatError(path, "key 'name' must be a string")
    rooms_raw = require(path, data, "rooms", list)
    rooms = []
    for i, r in enumerate(rooms_raw):
        where = f" in room {i}"
        boxes_raw = require(path, r, "boxes", list, where)
        category = r.get("category", "room")
        if not isinstance(category, str):
            raise FormatError(path, f"key 'category'{where} must be a string")
        boxes = tuple(_box(path, b, f"box {k}{where}") for k, b in enumerate(boxes_raw))
        if not boxes:
            raise FormatError(path, f"room {i} has no boxes")
        rooms.append(Room(boxes, category))
    doors = []
    doors_raw = data.get("doors", [])
    if not isinstance(doors_raw, list):
        raise FormatError(path, "key 'doors' must be a list")
    for k, d in enumerate(doors_raw):
        where = f" in door {k}"
        box = _box(path, require(path, d, "box", list, where), f"box{where}")
        pair = require(path, d, "rooms", list, where)
        if len(pair) != 2 or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in pair):
            raise FormatError(path, f"'rooms'{where} must be two room indices, got {pair!r}")
        try:
            doors.append(Door(box, (pair[0], pair[1])))
        except ValueError as e:
            raise FormatError(path, f"door {k}: {e}") from None
    meta = data.get("meta", {})
    if not isinstance(meta, dict):
        raise FormatError(path, "key 'meta' must be an object")
    return build_plan(path, rooms, doors, name, meta)


def _box(path, raw, what: str) -> Box:
    vals = numbers(path, raw, 4, what)
    try:
        return Box(*vals)
    except ValueError as e:
        raise FormatError(path, f"{what}: {e}") from None


def read(path) -> Floorplan:
    """Read a BoxMap JSON floorplan; :class:`FormatError` for anything that is not a valid one."""
    return from_dict(load_json(path), path)


def loads(data: bytes | str, path="<bytes>") -> Floorplan:
    """:func:`read` of a file's contents (``path`` names it in messages)."""
    return from_dict(parse_json(data, path), path)
