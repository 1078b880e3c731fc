"""Floorplan file formats: read real datasets into :class:`~boxmap.world.floorplan.Floorplan`, write ours.

====================  ==========  ===========================================================  =====
format                extension   what                                                         write
====================  ==========  ===========================================================  =====
``native``            ``.json``   BoxMap JSON, exact round trip (:mod:`.native`)                yes
``houseexpo``         ``.json``   HouseExpo / PseudoSLAM free-space polygon (:mod:`.houseexpo`)  yes
``houseganpp``        ``.json``   House-GAN++ boxes and edges, RPLAN frame (:mod:`.houseganpp`)  no
``rplan-png``         ``.png``    raw RPLAN 256 x 256 RGBA image (:mod:`.rplan_png`)             no
``r2v``               ``.txt``    Raster-to-Vector wall/door/room-label lines (:mod:`.r2v`)      no
====================  ==========  ===========================================================  =====

Occupancy maps are not floorplans: :func:`detect_format` names them (``ros-map`` for ``.yaml``/``.yml``,
``map-image`` for ``.pgm``, ``ipa-gt`` for ``NAME_gt_segmentation.png``) and :func:`read_plan` refuses them;
:func:`read_any_map` reads them into an :class:`~.occupancy.OccupancyMap` (:mod:`.occupancy`, :mod:`.ipa`)
and :func:`~.map_world.map_world` turns one into the simulator's :class:`~boxmap.world.raster.Raster`
(:func:`boxmap.world.worlds.read_world` is the one reader of any plan or map file).

:func:`read_plan` detects the format by extension and, for ``.json``, by the keys (``"format":
"boxmap-floorplan"`` -> native, ``"verts"`` -> HouseExpo, ``"room_type"`` + ``"boxes"`` -> House-GAN++).
Every reader raises :class:`~boxmap.errors.FormatError` naming the file and the problem (missing file,
unreadable image, invalid JSON, missing keys, a plan that cannot be built), never a library traceback.
Raster readers record provenance in ``plan.meta``: ``source``, ``path``, ``resolution``,
``conversion_error`` (``1 -`` IoU of the plan's free space against the source's), ``room_iou``,
``dropped_rooms`` (rooms that could not be kept, with the reason) and ``unplaced_openings``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from boxmap.errors import FormatError
from boxmap.geometry.rectangles import decompose_region
from boxmap.world.floorplan import Floorplan
from boxmap.world.formats import houseexpo, houseganpp, native, r2v, rplan_png
from boxmap.world.formats.common import load_json, parse_json
from boxmap.world.formats.ipa import ipa_labels, ipa_map, is_ipa_gt
from boxmap.world.formats.map_image import read_labels
from boxmap.world.formats.map_world import map_world, reachable_free
from boxmap.world.formats.occupancy import OccupancyMap, read_map, resample, write_map
from boxmap.world.formats.openings import door_box, find_openings

FORMATS: dict[str, dict] = {
    "native": {"extensions": (".json",), "read": native.read, "loads": native.loads, "write": native.write},
    "houseexpo": {
        "extensions": (".json",), "read": houseexpo.read, "loads": houseexpo.loads, "write": houseexpo.write
    },
    "houseganpp": {
        "extensions": (".json",), "read": houseganpp.read, "loads": houseganpp.loads, "write": None
    },
    "rplan-png": {"extensions": (".png",), "read": rplan_png.read, "loads": rplan_png.loads, "write": None},
    "r2v": {"extensions": (".txt",), "read": r2v.read, "loads": r2v.loads, "write": None},
}
"""Format name -> ``{"extensions", "read", "loads", "write"}``: ``read(path)``, ``loads(bytes, path)`` (the
same reader on a file's contents), ``write`` (None for read-only formats)."""

WRITE_FORMATS = tuple(k for k, v in FORMATS.items() if v["write"] is not None)
PLAN_SUFFIXES = frozenset(e for v in FORMATS.values() for e in v["extensions"])
"""File extensions that may hold a plan (what a folder of plans is filtered by)."""
MAP_FORMATS = {"ros-map": (".yaml", ".yml"), "map-image": (".pgm",), "ipa-gt": ("_gt_segmentation.png",)}
"""Occupancy-map formats :func:`detect_format` names (not floorplans: :func:`read_any_map` reads them)."""
MAP_SUFFIXES = frozenset((".yaml", ".yml", ".pgm"))
"""File extensions that hold an occupancy map (a folder of maps is filtered by them)."""


def detect_format(path, data: bytes | None = None) -> str:
    """The format name of ``path`` by extension and, for JSON, by content (``data``: the file's bytes, read
    from ``path`` when not given)."""
    ext = Path(path).suffix.lower()
    if ext in (".yaml", ".yml"):
        return "ros-map"
    if ext == ".pgm":
        return "map-image"
    if is_ipa_gt(path):
        return "ipa-gt"
    if ext == ".png":
        return "rplan-png"
    if ext == ".txt":
        return "r2v"
    if ext == ".json":
        return json_format(load_json(path) if data is None else parse_json(data, path), path)
    if data is None and not Path(path).exists():
        raise FormatError(path, "no such file")
    raise FormatError(
        path,
        f"unknown floorplan format (extension {ext or 'none'!r}; known: .json .png .txt, maps .yaml .pgm)",
    )


def json_format(data, path="<json>") -> str:
    """The format name of parsed JSON floorplan ``data`` by its keys."""
    if native.is_native(data):
        return "native"
    if houseexpo.is_houseexpo(data):
        return "houseexpo"
    if houseganpp.is_houseganpp(data):
        return "houseganpp"
    keys = sorted(data)[:8] if isinstance(data, dict) else type(data).__name__
    raise FormatError(path, f"unknown JSON floorplan format (keys {keys})")


def read_plan(path, format: str | None = None, **kw) -> Floorplan:
    """Read a floorplan file of any known format (``format`` overrides detection); ``kw`` go to the reader."""
    fmt = format or detect_format(path)
    if fmt in MAP_FORMATS:
        raise FormatError(path, "an occupancy map, not a floorplan (read it with read_any_map or read_world)")
    if fmt not in FORMATS:
        raise FormatError(path, f"unknown format {fmt!r} (known: {', '.join(FORMATS)})")
    return FORMATS[fmt]["read"](path, **kw)


def loads_plan(data: bytes, path, format: str | None = None, **kw) -> Floorplan:
    """:func:`read_plan` of a file's bytes: ``path`` (its extension) picks the format and names it in
    messages; nothing is read from disk."""
    fmt = format or detect_format(path, bytes(data))
    if fmt not in FORMATS:
        raise FormatError(path, f"unknown format {fmt!r} (known: {', '.join(FORMATS)})")
    return FORMATS[fmt]["loads"](data, path, **kw)


def write_plan(plan: Floorplan, path, format: str = "native", **kw) -> Path:
    """Write ``plan`` to ``path`` as ``format`` (``"native"`` or ``"houseexpo"``)."""
    if format not in WRITE_FORMATS:
        raise FormatError(path, f"cannot write format {format!r} (writable: {', '.join(WRITE_FORMATS)})")
    try:
        return FORMATS[format]["write"](plan, path, **kw)
    except OSError as e:
        raise FormatError(path, f"cannot write file: {e}") from None


def is_map_file(path, map_resolution: float | None = None) -> bool:
    """Whether ``path`` is read as an occupancy map: a map format by name, or any ``.png`` when a
    ``map_resolution`` is given (a bare image map)."""
    ext = Path(path).suffix.lower()
    return ext in MAP_SUFFIXES or is_ipa_gt(path) or (map_resolution is not None and ext == ".png")


def read_any_map(path, map_resolution: float | None = None) -> OccupancyMap:
    """An occupancy map from a ROS YAML, a bare PGM/PNG (``map_resolution`` m/px required) or an ipa ground
    truth (``map_resolution`` default 0.05)."""
    if is_ipa_gt(path):
        return ipa_map(path) if map_resolution is None else ipa_map(path, map_resolution)
    return read_map(path, map_resolution)


def read_rooms(path) -> np.ndarray:
    """Room labels ``int32 [H, W]`` (0 = no room) of an ipa ground truth (:func:`ipa_labels`), of a map
    YAML with a ``rooms`` key, or of a single-channel 8/16-bit label image."""
    if is_ipa_gt(path):
        return ipa_labels(path)
    if Path(path).suffix.lower() in (".yaml", ".yml"):
        m = read_map(path)
        if m.rooms is None:
            raise FormatError(path, "the map has no room labels (no 'rooms' key)")
        return m.rooms
    return read_labels(path)


__all__ = [
    "FORMATS",
    "MAP_FORMATS",
    "MAP_SUFFIXES",
    "OccupancyMap",
    "PLAN_SUFFIXES",
    "WRITE_FORMATS",
    "decompose_region",
    "detect_format",
    "door_box",
    "find_openings",
    "ipa_labels",
    "ipa_map",
    "is_map_file",
    "map_world",
    "reachable_free",
    "read_any_map",
    "json_format",
    "loads_plan",
    "read_map",
    "read_plan",
    "read_rooms",
    "resample",
    "write_map",
    "write_plan",
]
