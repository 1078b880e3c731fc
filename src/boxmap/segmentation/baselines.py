"""Segmentation baselines, scored like the network (:mod:`.score`).

* ``distance``: free space eroded by ``erode_m`` (pixels farther than that from every non-free pixel, by
  the Euclidean distance transform), its 8-connected components grown back over free space
  (:func:`~boxmap.segmentation.labels.grow`): rooms are the wide parts, doorways and narrow passages
  separate them.
* ``morphological`` (Bormann et al., ICRA 2016): free space eroded step by step; a component whose area
  falls within the room limits is a room and leaves the erosion; rooms are grown back over free space.
"""

from __future__ import annotations

import cv2
import numpy as np

from boxmap.segmentation.labels import grow, relabel


def distance_labels(free: np.ndarray, resolution: float, erode_m: float = 0.6) -> np.ndarray:
    """The ``distance`` baseline's labels ``int32`` of a map's ``free`` pixels at ``resolution`` m/px."""
    free = np.asarray(free, dtype=bool)
    dist = cv2.distanceTransform(free.astype(np.uint8), cv2.DIST_L2, 5) * resolution
    _, seeds = cv2.connectedComponents((dist > erode_m).astype(np.uint8), connectivity=8)
    return relabel(grow(seeds.astype(np.int32), free))


def morphological_labels(free: np.ndarray, resolution: float, step_m: float = 0.05, max_m: float = 2.5,
                         room_m2: tuple[float, float] = (0.8, 47.0)) -> np.ndarray:
    """The ``morphological`` baseline's labels ``int32`` (Bormann et al.; ipa_room_segmentation's area
    limits ``room_m2``): free space eroded ``step_m`` at a time up to ``max_m``; after each step, every
    component whose area lies within ``room_m2`` is a room seed and leaves the erosion."""
    free = np.asarray(free, dtype=bool)
    dist = cv2.distanceTransform(free.astype(np.uint8), cv2.DIST_L2, 5) * resolution
    seeds = np.zeros(free.shape, np.int32)
    lo, hi = room_m2[0] / resolution**2, room_m2[1] / resolution**2
    for r in np.arange(step_m, max_m + 1e-9, step_m):
        n, cc, stats, _ = cv2.connectedComponentsWithStats(((dist > r) & (seeds == 0)).astype(np.uint8),
                                                           connectivity=8)
        area = stats[:, cv2.CC_STAT_AREA]
        room = (area >= lo) & (area <= hi)
        room[0] = False
        if room.any():
            ids = np.cumsum(room) * room + seeds.max()
            pick = room[cc]
            seeds[pick] = ids[cc[pick]]
    return relabel(grow(seeds, free))
