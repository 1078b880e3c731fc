"""Raw RPLAN floorplan images (Wu et al. 2019): 256 x 256 RGBA PNG.

Channels (OpenCV loads the file as BGRA, so index 0 is B): R = boundary (0 outside, 127 exterior wall,
255 front door); G = category (0-12 rooms, :data:`CATEGORIES`; 13 external, 14 exterior wall, 15 front
door, 16 interior wall, 17 interior door); B = room instance id (1, 2, ...; 0 for non-room pixels);
A = inside mask.

Reader: each instance id (over room-category pixels) is a room, its category the most common G value of
its pixels; its pixel region becomes overlapping boxes (:func:`~boxmap.geometry.rectangles.decompose_region`).
Interior door pixels (G = 17) that have a room on either side across a wall become openings
(:func:`~.openings.find_openings`; a door pixel region touching three rooms is split by room pair) and
each a square door box straddling the wall (:func:`~.openings.door_box`). Front-door pixels (G = 15) lead
outside: they are kept as boxes in ``meta["front_doors"]``.

Scale: RPLAN stores none; by default a plan is taken to be 18 m across its 256 px
(:data:`DEFAULT_PIXEL_SIZE` = 18 / 256 = 0.0703125 m/px, the usual reading in published work). Pass
``pixel_size`` to change it. World frame: x = column * pixel_size, y = row * pixel_size.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from boxmap.errors import FormatError
from boxmap.world.floorplan import Floorplan
from boxmap.world.formats.common import native_stderr_muted, read_bytes
from boxmap.world.formats.labels import plan_from_labels

FORMAT_NAME = "rplan-png"
DEFAULT_PIXEL_SIZE = 18.0 / 256.0
"""Metres per RPLAN pixel: 18 m across 256 px."""

CATEGORIES = {
    0: "living_room",
    1: "master_room",
    2: "kitchen",
    3: "bathroom",
    4: "dining_room",
    5: "child_room",
    6: "study_room",
    7: "second_room",
    8: "guest_room",
    9: "balcony",
    10: "entrance",
    11: "storage",
    12: "wall_in",
}
EXTERNAL, EXTERIOR_WALL, FRONT_DOOR, INTERIOR_WALL, INTERIOR_DOOR = 13, 14, 15, 16, 17


MAX_PIXELS = 4096 * 4096
"""Largest image a reader decodes (RPLAN images are 256 x 256): a bigger one is refused, not allocated."""


def load_image(path) -> np.ndarray:
    """The BGRA image, or :class:`FormatError`."""
    return decode_image(read_bytes(path), path)


def decode_image(data: bytes, path="<bytes>") -> np.ndarray:
    """The BGRA image of a PNG file's bytes, or :class:`FormatError` naming ``path``."""
    buf = np.frombuffer(bytes(data), dtype=np.uint8)
    img = None
    if buf.size:
        try:
            with native_stderr_muted():
                img = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
        except cv2.error as e:  # e.g. a header announcing more pixels than OpenCV allows
            raise FormatError(path, f"not a readable image ({str(e).strip().splitlines()[-1]})") from None
    if img is None:
        raise FormatError(path, "not a readable image")
    if img.ndim != 3 or img.shape[2] != 4:
        shape = "x".join(str(v) for v in img.shape)
        raise FormatError(path, f"an RPLAN image has 4 channels (RGBA), this one is {shape}")
    if img.dtype != np.uint8:
        raise FormatError(path, f"an RPLAN image is 8-bit, this one is {img.dtype}")
    if img.shape[0] * img.shape[1] > MAX_PIXELS:
        raise FormatError(path, f"image of {img.shape[1]} x {img.shape[0]} px is too large for a floorplan")
    return img


def read(
    path,
    pixel_size: float = DEFAULT_PIXEL_SIZE,
    max_boxes: int = 8,
    min_box: float = 0.3,
    min_room_area: float = 0.5,
) -> Floorplan:
    """Read a raw RPLAN PNG into a :class:`Floorplan` (see the module docstring)."""
    return from_image(load_image(path), path, pixel_size, max_boxes, min_box, min_room_area)


def loads(data: bytes, path="<bytes>", **kw) -> Floorplan:
    """:func:`read` of a file's bytes (``path`` names it in messages; ``kw`` as for :func:`read`)."""
    return from_image(decode_image(data, path), path, **kw)


def from_image(
    img: np.ndarray,
    path="<image>",
    pixel_size: float = DEFAULT_PIXEL_SIZE,
    max_boxes: int = 8,
    min_box: float = 0.3,
    min_room_area: float = 0.5,
) -> Floorplan:
    """A :class:`Floorplan` of a decoded BGRA RPLAN image (see the module docstring)."""
    if not pixel_size > 0:
        raise ValueError(f"pixel_size must be positive, got {pixel_size}")
    b, g = img[..., 0].astype(np.int64), img[..., 1].astype(np.int64)
    room_px = (g <= 12) & (b > 0)
    ids = sorted(int(v) for v in np.unique(b[room_px]))
    if not ids:
        raise FormatError(path, "no room pixels (G channel 0-12 with an instance id in B)")
    labels = np.full(g.shape, -1, dtype=np.int64)
    categories = []
    for k, i in enumerate(ids):
        m = room_px & (b == i)
        labels[m] = k
        codes, counts = np.unique(g[m], return_counts=True)
        categories.append(CATEGORIES.get(int(codes[np.argmax(counts)]), "room"))
    door = g == INTERIOR_DOOR
    front = []
    n, comp = cv2.connectedComponents((g == FRONT_DOOR).astype(np.uint8), connectivity=8)
    for k in range(1, n):
        rr, cc = np.nonzero(comp == k)
        front.append(
            [
                cc.min() * pixel_size,
                rr.min() * pixel_size,
                (cc.max() + 1) * pixel_size,
                (rr.max() + 1) * pixel_size,
            ]
        )
    return plan_from_labels(
        path,
        labels,
        categories,
        door,
        pixel_size,
        (0.0, 0.0),
        source=FORMAT_NAME,
        name=Path(str(path)).stem,
        max_boxes=max_boxes,
        min_box=min_box,
        min_room_area=min_room_area,
        meta={"pixel_size": pixel_size, "front_doors": front},
    )
