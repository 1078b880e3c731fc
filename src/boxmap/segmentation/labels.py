"""A room graph turned into a label image at the input's size (``int32``, 0 = no room).

:func:`graph_labels` does, on the free pixels of the input map:

1. **shut the doors** (``shut_door_side``): the measured openings of the network's grid
   (:func:`boxmap.mapping.openings.door_openings`, the refinement's own test: a gap in a straight wall,
   closed by wall at both ends) are closed across their wall, so no label grows through a doorway; the
   gaps may be wider than the refinement's doors (an office's open-fronted bay is a room);
2. **seeds** (:func:`combined_seeds`): the wide parts of the shut free space (farther than ``erode_m``
   from a wall, :func:`wide_parts`, the distance baseline's seeds) cut by the graph's rooms (each a group
   of boxes joined without door, on the pixels its boxes cover, :func:`graph_seeds`): one seed for each
   pair (room, wide part) that meets, so the network splits what the measured map joins and the measured
   narrow passages split what one network box spans;
3. **growth** (:func:`grow`): a watershed of the negated distance to walls from the seeds, restricted to
   free space, so labels follow the walls and meet where the free space is narrowest; free components no
   seed reaches become rooms of their own;
4. **merge** (:func:`merge_open`): two rooms that meet through an opening nearly as wide as the narrower
   of them are one room (a door is much narrower than its rooms; a corridor the network cut into boxes is
   not);
5. the shut doorway pixels go to the room beside them;
6. labels are renumbered 1..n row by row (:func:`relabel`).
"""

from __future__ import annotations

import cv2
import networkx as nx
import numpy as np
from skimage.segmentation import watershed

from boxmap.mapping.openings import door_openings
from boxmap.mapping.topo import TopoGraph


def _scaled(box, scale: float, shape) -> tuple[slice, slice]:
    """Pixels of the input image a box of the network's grid (continuous pixels) covers."""
    x0, y0, x1, y1 = (float(v) * scale for v in box)
    h, w = shape
    return (slice(int(np.clip(np.floor(y0), 0, h)), int(np.clip(np.ceil(y1), 0, h))),
            slice(int(np.clip(np.floor(x0), 0, w)), int(np.clip(np.ceil(x1), 0, w))))


def grow(seeds: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Labels ``int32``: ``seeds`` (0 = none) grown over ``free`` by a watershed of the negated distance to
    the nearest non-free pixel; free components without a seed take new labels after the seeds'."""
    free = np.asarray(free, dtype=bool)
    seeds = np.where(free, seeds, 0).astype(np.int32)
    dist = cv2.distanceTransform(free.astype(np.uint8), cv2.DIST_L2, 5)
    lab = watershed(-dist, seeds, mask=free).astype(np.int32)
    rest = free & (lab == 0)
    if rest.any():
        _, cc = cv2.connectedComponents(rest.astype(np.uint8), connectivity=4)
        lab[rest] = cc[rest] + lab.max()
    return lab


def _pairs(labels: np.ndarray, values: np.ndarray | None = None):
    """The 4-neighbour pixel pairs across two different rooms: ``(keys, n, lo, hi, value)`` with
    ``key = lo * n + hi`` for labels ``lo < hi`` and, with ``values``, the smaller value of the pair."""
    lab = np.asarray(labels)
    n = int(lab.max(initial=0)) + 1
    a = np.concatenate([lab[:, :-1].ravel(), lab[:-1, :].ravel()])
    b = np.concatenate([lab[:, 1:].ravel(), lab[1:, :].ravel()])
    ok = (a > 0) & (b > 0) & (a != b)
    lo, hi = np.minimum(a[ok], b[ok]).astype(np.int64), np.maximum(a[ok], b[ok]).astype(np.int64)
    val = None
    if values is not None:
        v = np.asarray(values)
        val = np.minimum(np.concatenate([v[:, :-1].ravel(), v[:-1, :].ravel()])[ok],
                         np.concatenate([v[:, 1:].ravel(), v[1:, :].ravel()])[ok])
    return lo * n + hi, n, val


def boundaries(labels: np.ndarray) -> dict[tuple[int, int], int]:
    """``{(a, b): n}`` for labels ``a < b`` (both > 0) that touch: ``n`` 4-neighbour pixel pairs across."""
    keys, n, _ = _pairs(labels)
    u, counts = np.unique(keys, return_counts=True)
    return {(int(k // n), int(k % n)): int(c) for k, c in zip(u, counts, strict=True)}


def merge_open(labels: np.ndarray, free: np.ndarray, ratio: float) -> np.ndarray:
    """``labels`` with rooms joined where they meet through an opening nearly as wide as the narrower of
    the two (step 4): the widest point of their boundary (the largest distance to a wall along it) is at
    least ``ratio`` times the largest distance to a wall inside the narrower room. A doorway is much
    narrower than the rooms it joins; a cut across a corridor, or between boxes of one open room, is not."""
    lab = np.asarray(labels)
    dist = cv2.distanceTransform(np.asarray(free, dtype=np.uint8), cv2.DIST_L2, 5)
    keys, n, val = _pairs(lab, dist)
    if len(keys) == 0:
        return lab
    u, inv = np.unique(keys, return_inverse=True)
    widest = np.zeros(len(u))
    np.maximum.at(widest, inv, val)
    radius = np.zeros(n)
    np.maximum.at(radius, lab.ravel(), dist.ravel())
    lo, hi = u // n, u % n
    join = widest >= ratio * np.minimum(radius[lo], radius[hi])
    g = nx.Graph()
    g.add_edges_from(zip(lo[join].tolist(), hi[join].tolist(), strict=True))
    root = np.arange(n)
    for comp in nx.connected_components(g):
        root[list(comp)] = min(comp)
    return root[lab]


def relabel(labels: np.ndarray) -> np.ndarray:
    """Labels renumbered 1..n in order of first appearance (row by row); 0 stays 0."""
    lab = np.asarray(labels)
    flat = lab.ravel()
    ids, first = np.unique(flat, return_index=True)
    order = ids[np.argsort(first)]
    order = order[order > 0]
    lut = np.zeros(int(lab.max()) + 1, np.int32)
    lut[order] = np.arange(1, len(order) + 1, dtype=np.int32)
    return lut[lab]


def shut_doorways(free: np.ndarray, grid: np.ndarray, scale: float, door_side=(3, 12)) -> np.ndarray:
    """``free`` without the wall pixels of the measured openings of ``grid`` (step 1), openings of
    ``door_side`` cells (:func:`~boxmap.mapping.openings.door_openings`); ``scale``: input pixels per grid
    cell."""
    shut = np.asarray(free, dtype=bool).copy()
    for wall in door_openings(grid, tuple(door_side))[2]:
        shut[_scaled(wall, scale, shut.shape)] = False
    return shut


def graph_seeds(topo: TopoGraph, free: np.ndarray, scale: float) -> np.ndarray:
    """``int32`` seeds: each room of ``topo`` (a group of boxes joined without door, numbered from 1) on the
    ``free`` pixels its boxes cover (``scale`` input pixels per graph pixel); pixels two rooms claim: 0."""
    seeds = np.zeros(free.shape, np.int32)
    claims = np.zeros(free.shape, np.int32)
    for gi, group in enumerate(topo.room_groups(), start=1):
        mine = np.zeros(free.shape, bool)
        for k in group:
            mine[_scaled(topo.rooms[k].box, scale, free.shape)] = True
        mine &= free
        claims += mine
        seeds[mine] = gi
    seeds[claims > 1] = 0
    return seeds


def wide_parts(free: np.ndarray, resolution: float, erode_m: float) -> np.ndarray:
    """``int32`` 8-connected components of the ``free`` pixels farther than ``erode_m`` from every other
    pixel (Euclidean distance transform), 0 elsewhere: the wide parts of free space."""
    dist = cv2.distanceTransform(np.asarray(free, dtype=np.uint8), cv2.DIST_L2, 5) * resolution
    return cv2.connectedComponents((dist > erode_m).astype(np.uint8), connectivity=8)[1].astype(np.int32)


def combined_seeds(rooms: np.ndarray, parts: np.ndarray) -> np.ndarray:
    """Seeds ``int32`` where every wide part (``parts > 0``) is cut by the graph's rooms (``rooms``, 0 = none
    of them): one seed per pair (room, part) that meets."""
    key = rooms.astype(np.int64) * (int(parts.max(initial=0)) + 1) + parts
    key[parts == 0] = 0
    ids, inv = np.unique(key, return_inverse=True)
    seeds = inv.reshape(key.shape).astype(np.int32)
    return seeds if ids[0] == 0 else seeds + 1


def graph_labels(topo: TopoGraph, free: np.ndarray, grid: np.ndarray, scale: float, resolution: float,
                 shut_door_side=(3, 16), erode_m: float = 0.6, merge_ratio: float = 0.8,
                 network_seeds: bool = True) -> np.ndarray:
    """Room labels ``int32`` of the input map (``free``: its free pixels at ``resolution`` m/px) from the
    graph ``topo`` built on ``grid`` (``scale`` input pixels per grid cell): steps 1-6 of the module
    docstring (``shut_door_side`` None: no door shut; ``network_seeds`` False: the wide parts alone)."""
    free = np.asarray(free, dtype=bool)
    shut = shut_doorways(free, grid, scale, shut_door_side) if shut_door_side else free
    parts = wide_parts(shut, resolution, erode_m)
    seeds = combined_seeds(graph_seeds(topo, shut, scale), parts) if network_seeds else parts
    lab = grow(seeds, shut)
    if merge_ratio > 0:
        lab = merge_open(lab, shut, merge_ratio)
    lab = watershed(np.zeros(free.shape, np.float32), lab, mask=free).astype(np.int32)
    return relabel(lab)
