"""Exploration metrics of the paper's Table I, room recall and precision, and coverage.

* **R1** ``steps``: pixels traversed (cell-to-cell moves, :mod:`boxmap.explore.episode`).
* **R2** ``updates``: laser measurements integrated (the start counts).
* **M1** ``memory_bytes``: bytes of the map each method must keep to go on exploring: BoxMap (C1, C2) its
  serialised graph Ĝ^topo (:meth:`boxmap.mapping.topo.TopoGraph.to_bytes`, ``O(M^2)`` in the number of
  boxes M), the frontier methods (C3, C4) and Hybrid (C5) the accumulated ``uint8`` grid (``O(N^2)`` for an
  ``N x N`` map).
* **M2** ``ssim``: :func:`skimage.metrics.structural_similarity` between the final TSDF and the ground-truth
  TSDF over the whole plan grid (the plan's bounding box plus the raster's 4-pixel margin), both truncated
  at ``gamma_px = 4`` and divided by it, so ``data_range = 2`` (values in ``[-1, 1]``); default 7 x 7
  uniform window (``win_size=7``, ``gaussian_weights=False``, K1 = 0.01, K2 = 0.03). The final TSDF is
  that of the method's final map: the rendered graph for BoxMap and Hybrid, the accumulated map for the
  frontier methods; in both only FREE cells are free space (unknown counts as wall, as in the ground truth
  where everything but rooms and doors is wall).
* **M3** ``hamming``: share of pixels whose class differs between the final map and the ground truth, with
  two classes, free (FREE) and not free (OCCUPIED or UNKNOWN), counted inside the bounding box of the
  ground truth's free space (the plan's rooms and doors; the raster's wall margin is left out).
* ``coverage``: share of the ground-truth room area (pixels of ``Raster.room_id >= 0``; a world without
  rooms, an unlabelled occupancy map: its free space) reachable from the start
  (:func:`boxmap.world.worlds.reachable_free`) that is known FREE in the accumulated map at the end: what
  the robot actually observed (a column, not a goal: a predicted map is meant to spare the robot seeing
  everything). Free space the robot cannot reach is not counted.
* ``room_recall`` / ``room_precision``: share of the ground-truth rooms / of the final map's rooms matched
  one-to-one at IoU >= 0.5 (:func:`room_match`). A room is the union of its boxes rasterised: ground truth
  ``Raster.room_id == i``; final map: the boxes of one :meth:`~boxmap.mapping.topo.TopoGraph.room_groups`
  group (boxes joined without a door), each box's cells by :func:`boxmap.geometry.pixel_boxes.box_cells`
  (the cells :meth:`~boxmap.mapping.topo.TopoGraph.render` makes free). The matching is Hungarian
  (:func:`scipy.optimize.linear_sum_assignment`): the most pairs at IoU >= 0.5, ties broken by the larger
  total IoU. Methods whose final map has no rooms (the frontier methods' occupancy map) get None, and so
  does every method on a world without rooms (an unlabelled map).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment
from skimage.metrics import structural_similarity

from boxmap.geometry.conventions import GAMMA_PX
from boxmap.geometry.pixel_boxes import box_cells
from boxmap.world.grid import FREE
from boxmap.world.raster import tsdf_from_occupancy
from boxmap.world.worlds import reachable_free

ROOM_IOU = 0.5
"""IoU at which a final-map room matches a ground-truth room."""
SSIM_KW = {"data_range": 2.0, "win_size": 7, "gaussian_weights": False}


def ssim(a: np.ndarray, b: np.ndarray) -> float:
    """SSIM of two TSDFs in ``[-1, 1]`` (see the module docstring for the parameters)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        raise ValueError(f"shapes differ: {a.shape} vs {b.shape}")
    if min(a.shape) < SSIM_KW["win_size"]:
        return float(np.mean(a == b))
    return float(structural_similarity(a, b, **SSIM_KW))


def tsdf_ssim(final_map: np.ndarray, gt_occupancy: np.ndarray, gamma_px: float = GAMMA_PX) -> float:
    """M2: SSIM between the TSDFs of a final occupancy map and of the ground truth."""
    return ssim(tsdf_from_occupancy(final_map, gamma_px), tsdf_from_occupancy(gt_occupancy, gamma_px))


def free_bbox(gt_occupancy: np.ndarray) -> tuple[slice, slice]:
    rr, cc = np.nonzero(np.asarray(gt_occupancy) == FREE)
    if len(rr) == 0:
        return slice(0, 0), slice(0, 0)
    return slice(int(rr.min()), int(rr.max()) + 1), slice(int(cc.min()), int(cc.max()) + 1)


def hamming(final_map: np.ndarray, gt_occupancy: np.ndarray) -> float:
    """M3: share of pixels whose free / not-free class differs, in the ground truth's free bounding box."""
    a, b = np.asarray(final_map), np.asarray(gt_occupancy)
    if a.shape != b.shape:
        raise ValueError(f"shapes differ: {a.shape} vs {b.shape}")
    rs, cs = free_bbox(b)
    fa, fb = a[rs, cs] == FREE, b[rs, cs] == FREE
    if fa.size == 0:
        return 0.0
    return float(np.count_nonzero(fa != fb) / fa.size)


def coverage(accumulated: np.ndarray, room_id: np.ndarray, reachable: np.ndarray | None = None) -> float:
    """Share of the ground-truth room pixels known FREE in the accumulated map (1.0 without rooms); with
    ``reachable`` (``bool [H, W]``), of those in it, or of all of it when there are no rooms."""
    rooms = np.asarray(room_id) >= 0
    if reachable is not None:
        rooms = rooms & reachable if rooms.any() else np.asarray(reachable, bool)
    n = int(rooms.sum())
    if n == 0:
        return 1.0
    return float(np.count_nonzero(rooms & (np.asarray(accumulated) == FREE)) / n)


def gt_room_masks(room_id: np.ndarray) -> list[np.ndarray]:
    """One boolean mask per ground-truth room (``room_id == i``, ids in increasing order)."""
    room_id = np.asarray(room_id)
    return [room_id == i for i in np.unique(room_id) if i >= 0]


def graph_room_masks(graph, shape) -> list[np.ndarray]:
    """One boolean mask per room of a :class:`~boxmap.mapping.topo.TopoGraph`: the union of the cells of
    the boxes of each :meth:`room_groups` group."""
    masks = []
    for group in graph.room_groups():
        m = np.zeros(tuple(shape), dtype=bool)
        for k in group:
            m[box_cells(graph.rooms[k].box, tuple(shape))] = True
        masks.append(m)
    return masks


def iou_matrix(a: list[np.ndarray], b: list[np.ndarray]) -> np.ndarray:
    """``float [len(a), len(b)]`` pixel IoU of every pair of masks."""
    out = np.zeros((len(a), len(b)))
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            union = np.count_nonzero(x | y)
            out[i, j] = np.count_nonzero(x & y) / union if union else 0.0
    return out


def room_match(gt: list[np.ndarray], pred: list[np.ndarray], iou: float = ROOM_IOU) -> tuple[float, float]:
    """``(recall, precision)``: shares of ``gt`` and of ``pred`` rooms matched one-to-one at IoU >= ``iou``
    (Hungarian: the most matched pairs, then the largest total IoU). An empty side scores 1.0 on its own
    share (nothing to find, nothing wrong), 0.0 on the other's when that one is not empty."""
    if not gt or not pred:
        return (1.0 if not gt else 0.0), (1.0 if not pred else 0.0)
    n = len(matched_pairs(iou_matrix(gt, pred), iou))
    return n / len(gt), n / len(pred)


def matched_pairs(ious: np.ndarray, iou: float = ROOM_IOU) -> list[tuple[int, int]]:
    """The one-to-one ``(row, column)`` pairs at IoU >= ``iou`` of an IoU matrix: Hungarian on the most
    such pairs first, the total IoU second (a greedy match by IoU can find fewer)."""
    ious = np.asarray(ious, dtype=np.float64)
    if ious.size == 0:
        return []
    ok = ious >= iou - 1e-12
    rows, cols = linear_sum_assignment(-(ok + 1e-3 * ious))
    return [(int(r), int(c)) for r, c in zip(rows, cols, strict=True) if ok[r, c]]


def room_scores(room_id: np.ndarray, pred: list[np.ndarray] | None) -> dict:
    """``{"room_recall", "room_precision"}`` of the final map's room masks ``pred`` (None: not defined)."""
    if pred is None or not (np.asarray(room_id) >= 0).any():
        return {"room_recall": None, "room_precision": None}
    recall, precision = room_match(gt_room_masks(room_id), pred)
    return {"room_recall": recall, "room_precision": precision}


def episode_metrics(result, world, final_map: np.ndarray | None = None, rooms: list[np.ndarray] | None = None,
                    memory_bytes: int | None = None) -> dict:
    """R1, R2, M1, M2, M3, room recall and precision, and coverage of one
    :class:`~boxmap.explore.episode.EpisodeResult`.

    ``final_map`` is the method's map estimate (BoxMap: the rendered graph); default: the accumulated map.
    ``rooms``: the final map's room masks (:func:`graph_room_masks`; None: the map has no rooms).
    ``memory_bytes``: M1 measured on the map kept at the end; default: ``result.memory_bytes``.
    """
    acc = result.final_grid
    if acc is None:
        raise ValueError("the episode result has no final_grid")
    fm = acc if final_map is None else final_map
    return {
        "steps": int(result.steps),
        "updates": int(result.updates),
        "memory_bytes": int(result.memory_bytes if memory_bytes is None else memory_bytes),
        "ssim": tsdf_ssim(fm, world.occupancy),
        "hamming": hamming(fm, world.occupancy),
        **room_scores(world.room_id, rooms),
        "coverage": coverage(acc, world.room_id, reachable_free(world.occupancy, result.start)),
    }
