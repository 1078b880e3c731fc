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
from boxmap.world.formats.openings import door_box, find_openings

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


def detect_format(path) -> str:
    """The format name of ``path`` by extension and, for JSON, by content."""
    ext = Path(path).suffix.lower()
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
    raise FormatError(path, f"unknown floorplan format (extension {ext or 'none'!r}; known: .json .png .txt)")


def read_plan(path, format: str | None = None, **kw) -> Floorplan:
    """Read a floorplan file of any known format (``format`` overrides detection); ``kw`` go to the reader."""
    fmt = format or detect_format(path)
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


__all__ = [
    "FORMATS",
    "PLAN_SUFFIXES",
    "WRITE_FORMATS",
    "decompose_region",
    "detect_format",
    "door_box",
    "find_openings",
    "read_plan",
    "write_plan",
]
