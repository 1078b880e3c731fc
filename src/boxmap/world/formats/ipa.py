"""ipa room-segmentation ground truth (ipa320/ipa_coverage_planning): ``NAME_gt_segmentation.png`` beside the
map ``NAME.png``, both 8-bit at 0.05 m/px.

* The map: white (255 in every colour channel) is free, everything darker is wall or outside (ipa's own
  convention: the maps hold no unknown).
* The ground truth: the same map with thin dark lines closing each doorway. A room is a 4-connected white
  region of the ground truth (:func:`ipa_labels`); regions under ``min_area`` (default 1 m², the size
  below which the segmentation score leaves rooms out) are no room (label 0): at 4-connectivity the
  1-px diagonal white strokes and specks of some maps fall apart into such scraps.
* The doorway pixels are those white in the map and not in the ground truth; :func:`ipa_map` keeps them
  free (the map the robot sees) and labels them 0.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from boxmap.errors import FormatError
from boxmap.world.formats.map_image import load_image
from boxmap.world.formats.occupancy import OccupancyMap
from boxmap.world.grid import FREE, OCCUPIED

IPA_RESOLUTION = 0.05
"""Metres per pixel of the ipa maps."""
GT_SUFFIX = "_gt_segmentation"
MIN_ROOM_AREA = 1.0
"""Smallest white region that is a room, m²."""


def is_ipa_gt(path) -> bool:
    """Whether ``path`` is named like an ipa ground truth (``NAME_gt_segmentation.png``)."""
    p = Path(path)
    return p.suffix.lower() == ".png" and p.stem.endswith(GT_SUFFIX)


def map_path_of(gt_path) -> Path:
    """The map ``NAME.png`` beside ``NAME_gt_segmentation.png``."""
    p = Path(gt_path)
    stem = p.stem[: -len(GT_SUFFIX)] if p.stem.endswith(GT_SUFFIX) else p.stem
    return p.with_name(stem + p.suffix)


def white(img: np.ndarray) -> np.ndarray:
    """``bool [H, W]``: pixels at full value in every colour channel (alpha ignored)."""
    full = np.iinfo(img.dtype).max
    if img.ndim == 2:
        return img == full
    colour = img[..., :3] if img.shape[2] >= 3 else img[..., :1]
    return np.all(colour == full, axis=2)


def ipa_labels(gt_path, min_area: float = MIN_ROOM_AREA, resolution: float = IPA_RESOLUTION) -> np.ndarray:
    """``int32 [H, W]`` room labels of an ipa ground truth: 0 = no room, 1..n the white 4-connected regions
    of at least ``min_area`` m² (at ``resolution`` m/px), numbered in the order OpenCV finds them (top-down).
    """
    return labels_of_white(white(load_image(gt_path, "ground-truth image")), min_area, resolution)


def labels_of_white(free: np.ndarray, min_area: float = MIN_ROOM_AREA,
                    resolution: float = IPA_RESOLUTION) -> np.ndarray:
    """Labels 1..n of the 4-connected regions of ``free`` of at least ``min_area`` m², 0 elsewhere."""
    n, comp, stats, _ = cv2.connectedComponentsWithStats(free.astype(np.uint8), connectivity=4)
    min_px = min_area / resolution**2
    keep = np.flatnonzero(stats[:, cv2.CC_STAT_AREA] >= min_px)
    keep = keep[keep > 0]
    relabel = np.zeros(n, dtype=np.int32)
    relabel[keep] = np.arange(1, len(keep) + 1, dtype=np.int32)
    return relabel[comp]


def ipa_map(gt_path, resolution: float = IPA_RESOLUTION, map_path=None,
            min_area: float = MIN_ROOM_AREA) -> OccupancyMap:
    """The map the robot sees (``NAME.png``: white free, the rest wall; doorways open) with the ground
    truth's rooms as labels, at ``resolution`` m/px, origin (0, 0), named ``NAME``."""
    gt_path = Path(gt_path)
    mp = Path(map_path) if map_path is not None else map_path_of(gt_path)
    if not mp.is_file():
        raise FormatError(gt_path, f"needs its map {mp.name} beside it to tell doorway lines from walls")
    gt = load_image(gt_path, "ground-truth image")
    img = load_image(mp, "map image")
    if gt.shape[:2] != img.shape[:2]:
        size = f"{gt.shape[1]}x{gt.shape[0]} px, its map {mp.name} {img.shape[1]}x{img.shape[0]}"
        raise FormatError(gt_path, f"is {size}")
    free = white(img)
    grid = np.where(free, FREE, OCCUPIED).astype(np.uint8)
    rooms = labels_of_white(white(gt), min_area, resolution)
    rooms[~free] = 0
    name = mp.stem
    return OccupancyMap(grid, float(resolution), (0.0, 0.0), rooms, str(gt_path), name)


def doorway_mask(gt_path, map_path=None) -> np.ndarray:
    """``bool [H, W]``: the doorway pixels (white in the map, not in the ground truth)."""
    gt = load_image(gt_path, "ground-truth image")
    img = load_image(map_path if map_path is not None else map_path_of(gt_path), "map image")
    if gt.shape[:2] != img.shape[:2]:
        raise FormatError(gt_path, "ground truth and map differ in size")
    return white(img) & ~white(gt)
