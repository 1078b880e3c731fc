"""Segmentation baselines, scored like the network (:mod:`.score`).

* ``distance``: free space eroded by ``erode_m`` (pixels farther than that from every non-free pixel, by
  the Euclidean distance transform), its 8-connected components grown back over free space
  (:func:`~boxmap.segmentation.labels.grow`): rooms are the wide parts, doorways and narrow passages
  separate them.
* ``morphological`` (Bormann et al., ICRA 2016): free space eroded step by step; a component whose area
  falls within the room limits is a room and leaves the erosion; rooms are grown back over free space.
* ``voronoi`` (after Bormann et al.'s Voronoi segmentation): the skeleton of free space (its medial axis,
  short spurs pruned) is the Voronoi graph; its critical points are the path points whose distance to the
  walls is the smallest within ``spacing_m`` along the graph and under ``max_half_door_m`` (doorways and
  other narrow passages); a line across free space through each, perpendicular to the graph, cuts the free
  space; pieces of at least ``min_room_m2`` are rooms, grown back over free space. Bormann's region-merging
  heuristics are not reproduced.
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy import ndimage
from skimage.morphology import medial_axis

from boxmap.pathing.astar import disk_kernel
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


def voronoi_labels(free: np.ndarray, resolution: float, spacing_m: float = 1.0, max_half_door_m: float = 0.9,
                   rise_m: float = 0.2, prune_m: float = 0.5, min_room_m2: float = 2.5) -> np.ndarray:
    """The ``voronoi`` baseline's labels ``int32`` (module doc) of a map's ``free`` pixels; a critical point
    must also lie ``rise_m`` below the widest point of the graph within twice ``spacing_m`` (a narrowing,
    not a corridor of even width)."""
    free = np.asarray(free, dtype=bool)
    skel, dist_px = medial_axis(free, return_distance=True, rng=0)  # ties broken the same way every run
    skel = _pruned(skel, max(1, round(prune_m / resolution)))
    dist = dist_px * resolution
    r = max(1, round(spacing_m / resolution))
    on_graph = np.where(skel, dist, np.inf)
    low = ndimage.minimum_filter(on_graph, footprint=disk_kernel(r), mode="constant", cval=np.inf)
    high = ndimage.maximum_filter(np.where(skel, dist, 0.0), footprint=disk_kernel(2 * r), mode="constant")
    crit = (skel & (_neighbours(skel) == 2) & (dist <= max_half_door_m) & (dist <= low + 1e-9)
            & (high >= dist + rise_m))
    cut = free.copy()
    kept: list[np.ndarray] = []
    pts = np.argwhere(crit)
    for p in pts[np.argsort(dist[crit], kind="stable")]:
        if kept and np.min(np.hypot(*(np.array(kept) - p).T)) < r:
            continue  # one cut per narrowing
        kept.append(p)
        _cut_across(cut, skel, (int(p[0]), int(p[1])), float(dist_px[tuple(p)]))
    _, cc, stats, _ = cv2.connectedComponentsWithStats(cut.astype(np.uint8), connectivity=4)
    big = stats[:, cv2.CC_STAT_AREA] * resolution**2 >= min_room_m2
    big[0] = False
    seeds = np.where(big[cc], cc, 0).astype(np.int32)  # cc is 0, never big, on the cuts and walls
    return relabel(grow(seeds, free))


def _neighbours(skel: np.ndarray) -> np.ndarray:
    """The number of 8-neighbours of each pixel that are on the skeleton (the pixel itself not counted
    where it is one)."""
    return ndimage.convolve(skel.astype(np.uint8), np.ones((3, 3), np.uint8), mode="constant") - skel


def _pruned(skel: np.ndarray, steps: int) -> np.ndarray:
    """``skel`` with its end pixels removed ``steps`` times (spurs shorter than that vanish)."""
    skel = skel.copy()
    for _ in range(steps):
        ends = skel & (_neighbours(skel) <= 1)
        if not ends.any():
            break
        skel &= ~ends
    return skel


def _cut_across(cut: np.ndarray, skel: np.ndarray, p: tuple[int, int], half_px: float) -> None:
    """Mark non-free on ``cut`` the segment through ``p`` perpendicular to the skeleton there (the principal
    axis of its pixels within 2 px), reaching just past the walls on both sides."""
    y, x = p
    y0, x0 = max(0, y - 2), max(0, x - 2)
    pts = np.argwhere(skel[y0:y + 3, x0:x + 3]).astype(float)
    pts -= pts.mean(0)
    d = np.linalg.svd(pts, full_matrices=False)[2][0]  # (dy, dx) along the skeleton
    n = np.array([-d[1], d[0]])
    reach = half_px + 2.0
    a = (int(round(x + n[1] * reach)), int(round(y + n[0] * reach)))
    b = (int(round(x - n[1] * reach)), int(round(y - n[0] * reach)))
    line = np.zeros(cut.shape, np.uint8)
    cv2.line(line, a, b, 1, 1)
    cut &= line == 0
