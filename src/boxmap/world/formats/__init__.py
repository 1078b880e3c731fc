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
and :func:`read_world` turns any plan or map file into the simulator's
:class:`~boxmap.world.raster.Raster` (:func:`~.map_world.map_world` for maps).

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

from boxmap.errors import FormatError
from boxmap.geometry.rectangles import decompose_region
from boxmap.world.floorplan import Floorplan
from boxmap.world.formats import houseexpo, houseganpp, native, r2v, rplan_png
from boxmap.world.formats.common import load_json
from boxmap.world.formats.ipa import ipa_labels, ipa_map, is_ipa_gt
from boxmap.world.formats.map_world import map_world, reachable_free
from boxmap.world.formats.occupancy import OccupancyMap, read_map, resample, write_map
from boxmap.world.formats.openings import door_box, find_openings
from boxmap.world.grid import DEFAULT_RESOLUTION
from boxmap.world.raster import Raster, rasterize

FORMATS: dict[str, dict] = {
    "native": {"extensions": (".json",), "read": native.read, "write": native.write},
    "houseexpo": {"extensions": (".json",), "read": houseexpo.read, "write": houseexpo.write},
    "houseganpp": {"extensions": (".json",), "read": houseganpp.read, "write": None},
    "rplan-png": {"extensions": (".png",), "read": rplan_png.read, "write": None},
    "r2v": {"extensions": (".txt",), "read": r2v.read, "write": None},
}
"""Format name -> ``{"extensions", "read", "write"}`` (``write`` is None for read-only formats)."""

WRITE_FORMATS = tuple(k for k, v in FORMATS.items() if v["write"] is not None)
PLAN_SUFFIXES = frozenset(e for v in FORMATS.values() for e in v["extensions"])
"""File extensions that may hold a plan (what a folder of plans is filtered by)."""
MAP_FORMATS = {"ros-map": (".yaml", ".yml"), "map-image": (".pgm",), "ipa-gt": ("_gt_segmentation.png",)}
"""Occupancy-map formats :func:`detect_format` names (not floorplans: :func:`read_any_map` reads them)."""
MAP_SUFFIXES = frozenset((".yaml", ".yml", ".pgm"))
"""File extensions that hold an occupancy map (a folder of maps is filtered by them)."""


def detect_format(path) -> str:
    """The format name of ``path`` by extension and, for JSON, by content."""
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
        data = load_json(path)
        if native.is_native(data):
            return "native"
        if houseexpo.is_houseexpo(data):
            return "houseexpo"
        if houseganpp.is_houseganpp(data):
            return "houseganpp"
        keys = sorted(data)[:8] if isinstance(data, dict) else type(data).__name__
        raise FormatError(path, f"unknown JSON floorplan format (keys {keys})")
    if not Path(path).exists():
        raise FormatError(path, "no such file")
    raise FormatError(
        path,
        f"unknown floorplan format (extension {ext or 'none'!r}; known: .json .png .txt, maps .yaml .pgm)",
    )


def read_plan(path, format: str | None = None, **kw) -> Floorplan:
    """Read a floorplan file of any known format (``format`` overrides detection); ``kw`` go to the reader."""
    fmt = format or detect_format(path)
    if fmt in MAP_FORMATS:
        raise FormatError(path, "an occupancy map, not a floorplan (read it with read_any_map or read_world)")
    if fmt not in FORMATS:
        raise FormatError(path, f"unknown format {fmt!r} (known: {', '.join(FORMATS)})")
    return FORMATS[fmt]["read"](path, **kw)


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


def read_world(path, resolution: float = DEFAULT_RESOLUTION, map_resolution: float | None = None) -> Raster:
    """The simulator world of any plan or map file at ``resolution`` m/px: :func:`map_world` of a map
    (:func:`is_map_file`), :func:`rasterize` of a floorplan."""
    if is_map_file(path, map_resolution):
        return map_world(read_any_map(path, map_resolution), resolution)
    return rasterize(read_plan(path), resolution=resolution)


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
    "read_map",
    "read_plan",
    "read_world",
    "resample",
    "write_map",
    "write_plan",
]
