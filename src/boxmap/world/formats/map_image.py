"""Images of occupancy maps: decoding (8- or 16-bit PGM/PNG, grey, RGB or RGBA), ROS ``map_server``'s
thresholds (trinary / scale / raw, ``negate``) and writing the trinary PGM and the 16-bit room-label PNG.

Thresholds (ROS ``map_server`` / nav2 ``map_io``): the grey value of a pixel is the mean of its colour
channels (alpha left out), scaled to ``shade`` in [0, 1]; ``occ = 1 - shade`` (``occ = shade`` when
``negate``). ``occ > occupied_thresh`` is :data:`OCCUPIED`, ``occ < free_thresh`` is :data:`FREE`, anything
between is :data:`UNKNOWN`. ``scale`` is the same except that a pixel with alpha below opaque is unknown
(ROS would keep the in-between values as probabilities; the project's grid has three codes, so they are
unknown too). ``raw``: the 8-bit value is the occupancy in percent, ``> 100`` unknown, then the same two
thresholds times 100.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from boxmap.errors import FormatError
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN

MODES = ("trinary", "scale", "raw")
DEFAULT_OCCUPIED_THRESH = 0.65
DEFAULT_FREE_THRESH = 0.196
"""ROS ``map_saver``'s thresholds: the trinary PGM it writes (254 free, 0 occupied, 205 unknown) reads back
as written."""
PGM_FREE, PGM_OCCUPIED, PGM_UNKNOWN = 254, 0, 205
"""Grey values of the trinary PGM :func:`write_pgm` writes (as ROS ``map_saver`` does)."""


def load_image(path, what: str = "map image") -> np.ndarray:
    """The image at ``path`` as stored (``uint8`` or ``uint16``; ``[H, W]`` or ``[H, W, C]`` in BGR(A)
    order), or :class:`FormatError` naming the file: missing, unreadable, not 8/16-bit, empty."""
    p = Path(path)
    if not p.is_file():
        raise FormatError(path, f"no such file ({what})")
    data = np.fromfile(str(p), dtype=np.uint8)
    img = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
    if img is None:
        raise FormatError(path, f"not a readable image ({what})")
    if img.dtype not in (np.uint8, np.uint16):
        raise FormatError(path, f"{what} must be 8- or 16-bit, this one is {img.dtype}")
    if img.ndim not in (2, 3) or img.size == 0 or (img.ndim == 3 and img.shape[2] not in (1, 3, 4)):
        raise FormatError(path, f"{what} has an unsupported shape {img.shape}")
    return img


def shade_and_alpha(img: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(shade, opaque)``: the mean of the colour channels in [0, 1] and whether alpha is full."""
    full = float(np.iinfo(img.dtype).max)
    if img.ndim == 2:
        return img.astype(np.float64) / full, np.ones(img.shape, dtype=bool)
    colour = img[..., :3] if img.shape[2] >= 3 else img[..., :1]
    shade = colour.astype(np.float64).mean(axis=2) / full
    opaque = img[..., 3] == full if img.shape[2] == 4 else np.ones(img.shape[:2], dtype=bool)
    return shade, opaque


def classify(
    path,
    img: np.ndarray,
    *,
    mode: str = "trinary",
    negate: bool = False,
    occupied_thresh: float = DEFAULT_OCCUPIED_THRESH,
    free_thresh: float = DEFAULT_FREE_THRESH,
) -> np.ndarray:
    """``uint8 [H, W]`` occupancy codes of a map image under ROS ``map_server``'s rules (module docstring)."""
    if mode not in MODES:
        raise FormatError(path, f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    if not (0.0 <= free_thresh <= occupied_thresh <= 1.0):
        raise FormatError(
            path, f"need 0 <= free_thresh <= occupied_thresh <= 1, got {free_thresh} and {occupied_thresh}"
        )
    shade, opaque = shade_and_alpha(img)
    out = np.full(shade.shape, UNKNOWN, dtype=np.uint8)
    if mode == "raw":
        pct = np.rint(shade * 255.0)
        known = pct <= 100
        out[known & (pct > occupied_thresh * 100)] = OCCUPIED
        out[known & (pct < free_thresh * 100)] = FREE
        return out
    occ = shade if negate else 1.0 - shade
    ok = opaque if mode == "scale" else np.ones(shade.shape, dtype=bool)
    out[ok & (occ > occupied_thresh)] = OCCUPIED
    out[ok & (occ < free_thresh)] = FREE
    return out


def write_pgm(grid: np.ndarray, path) -> Path:
    """Write occupancy codes as ROS ``map_saver``'s trinary 8-bit PGM (254 free, 0 occupied, 205 unknown)."""
    img = np.full(grid.shape, PGM_UNKNOWN, dtype=np.uint8)
    img[grid == FREE] = PGM_FREE
    img[grid == OCCUPIED] = PGM_OCCUPIED
    return _imwrite(path, img)


def write_labels(rooms: np.ndarray, path) -> Path:
    """Write a room-label image (0 = no room) as a 16-bit single-channel PNG."""
    rooms = np.asarray(rooms)
    if rooms.size and (rooms.min() < 0 or rooms.max() > np.iinfo(np.uint16).max):
        raise FormatError(path, f"room labels must lie in 0..65535, got {rooms.min()}..{rooms.max()}")
    return _imwrite(path, rooms.astype(np.uint16))


def read_labels(path, shape: tuple[int, int]) -> np.ndarray:
    """A room-label image (``int32``, 0 = no room) that must be single-channel and of ``shape``."""
    img = load_image(path, "rooms image")
    if img.ndim == 3:
        if img.shape[2] != 1:
            raise FormatError(path, f"rooms image must have one channel of labels, it has {img.shape[2]}")
        img = img[..., 0]
    if img.shape != tuple(shape):
        got, want = f"{img.shape[0]}x{img.shape[1]}", f"{shape[0]}x{shape[1]}"
        raise FormatError(path, f"rooms image is {got} px (rows x columns), the map {want}")
    return img.astype(np.int32)


def _imwrite(path, img: np.ndarray) -> Path:
    p = Path(path)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        ok, buf = cv2.imencode(p.suffix or ".png", img)
        if not ok:
            raise FormatError(path, "cannot encode image")
        buf.tofile(str(p))
    except (OSError, cv2.error) as e:
        raise FormatError(path, f"cannot write file: {e}") from None
    return p
