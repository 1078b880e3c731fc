"""Numpy ops on continuous pixel boxes ``(u0, v0, u1, v1)`` (u = column, v = row; a cell (r, c) spans
``[c, c + 1) x [r, r + 1)``). The torch ops on normalised boxes are :mod:`boxmap.geometry.boxes`."""

from __future__ import annotations

import math

import cv2
import numpy as np


def box_area_np(b: np.ndarray) -> np.ndarray:
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    # np.maximum: cheaper than np.clip
    return np.maximum(b[:, 2] - b[:, 0], 0.0) * np.maximum(b[:, 3] - b[:, 1], 0.0)


def intersection_np(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise intersection areas ``[N, M]``."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    w = np.minimum(a[:, None, 2], b[None, :, 2]) - np.maximum(a[:, None, 0], b[None, :, 0])
    h = np.minimum(a[:, None, 3], b[None, :, 3]) - np.maximum(a[:, None, 1], b[None, :, 1])
    return np.maximum(w, 0.0) * np.maximum(h, 0.0)


def iou_np(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise IoU ``[N, M]`` of two sets of boxes."""
    inter = intersection_np(a, b)
    union = box_area_np(a)[:, None] + box_area_np(b)[None, :] - inter
    return np.where(union > 0, inter / np.maximum(union, 1e-12), 0.0)


def box_cells(box, shape) -> tuple[slice, slice]:
    """Row and column slices of the grid cells whose centres lie in ``box`` (clipped to ``shape``)."""
    u0, v0, u1, v1 = box.tolist() if isinstance(box, np.ndarray) else (float(x) for x in box)
    c0, c1 = math.ceil(u0 - 0.5 - 1e-9), math.ceil(u1 - 0.5 - 1e-9)  # math.ceil: an int, cheaper than np.ceil
    r0, r1 = math.ceil(v0 - 0.5 - 1e-9), math.ceil(v1 - 0.5 - 1e-9)
    h, w = shape
    return slice(max(r0, 0), max(min(r1, h), 0)), slice(max(c0, 0), max(min(c1, w), 0))


def box_center(b) -> np.ndarray:
    b = np.asarray(b, dtype=np.float64)
    return np.array([(b[0] + b[2]) / 2, (b[1] + b[3]) / 2])


def point_in_box(uv, b, margin: float = 0.0) -> bool:
    return b[0] - margin <= uv[0] < b[2] + margin and b[1] - margin <= uv[1] < b[3] + margin


def point_box_distance(uv, b) -> float:
    dx = max(b[0] - uv[0], 0.0, uv[0] - b[2])
    dy = max(b[1] - uv[1], 0.0, uv[1] - b[3])
    return float(np.hypot(dx, dy))


def cells_in_boxes(cells_rc, boxes) -> np.ndarray:
    """``bool [N, P]``: whether the centre of each grid cell ``(r, c)`` of ``cells_rc [P, 2]`` lies in each
    continuous pixel box of ``boxes [N, 4]`` (:func:`point_in_box` for every pair at once)."""
    p = np.asarray(cells_rc, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    u, v = p[:, 1] + 0.5, p[:, 0] + 0.5
    return (b[:, 0:1] <= u) & (u < b[:, 2:3]) & (b[:, 1:2] <= v) & (v < b[:, 3:4])


def cells_near_points(shape, points, radius: float) -> np.ndarray:
    """``bool [H, W]``: the grid cells whose index ``(r, c)`` lies within ``radius`` (inclusive) of a point
    of ``points [P, 2]`` (row, column; may be fractional or off the grid). Each point marks only its window
    of ``ceil(radius) + 1`` cells on each side, all points at once: the cost grows with the points, not
    with the grid."""
    h, w = shape
    near = np.zeros((h, w), bool)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if not len(p):
        return near
    k = int(np.ceil(radius)) + 1
    off = np.arange(-k, k + 2)  # floor(x) - k .. floor(x) + k + 1 holds every cell within k of x
    rr = (np.floor(p[:, 0]).astype(np.int64)[:, None] + off)[:, :, None]  # [P, n, 1]
    cc = (np.floor(p[:, 1]).astype(np.int64)[:, None] + off)[:, None, :]  # [P, 1, n]
    hit = (rr - p[:, 0, None, None]) ** 2 + (cc - p[:, 1, None, None]) ** 2 <= radius**2
    hit &= (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
    i, a, b = np.nonzero(hit)
    near[rr[i, a, 0], cc[i, 0, b]] = True
    return near


def _crop_sums(boxes: np.ndarray, known: np.ndarray, grows=(0,)) -> list[np.ndarray]:
    """Per ``grow`` of ``grows``: the known pixels ``[N]`` of the square mask ``known [S, S]`` in each
    normalised box ``[N, 4]`` grown by ``grow`` pixels on every side (clipped to the mask); a pixel counts
    when its centre lies in the box. One integral image (OpenCV's, faster than numpy's two cumsums;
    docs/results.md, "Decision latency") serves every grow."""
    s = known.shape[0]
    integral = cv2.integral(np.ascontiguousarray(known, dtype=np.uint8))
    px = _crop_px(boxes, s)
    out = []
    for grow in grows:
        x0, y0, x1, y1 = (np.clip(v, 0, s) for v in (px[:, 0] - grow, px[:, 1] - grow, px[:, 2] + grow,
                                                     px[:, 3] + grow))
        sums = integral[y1, x1] - integral[y0, x1] - integral[y1, x0] + integral[y0, x0]
        out.append(sums.astype(np.int64))
    return out


def _crop_px(boxes: np.ndarray, s: int) -> np.ndarray:
    """Normalised boxes ``[N, 4]`` in whole pixels of a square mask of side ``s`` (rounded, clipped)."""
    return np.clip(np.rint(np.asarray(boxes, dtype=np.float64).reshape(-1, 4) * s), 0, s).astype(np.int64)


def _crop_sides(boxes: np.ndarray, s: int) -> tuple[np.ndarray, np.ndarray]:
    """Width and height ``[N]`` in pixels of normalised boxes over a square mask of side ``s``."""
    px = _crop_px(boxes, s)
    return px[:, 2] - px[:, 0], px[:, 3] - px[:, 1]


def ring_fraction(boxes: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Share of known pixels ``[N]`` in the one-pixel ring just outside each normalised box ``[N, 4]`` over
    the square mask ``known bool [S, S]`` (the box's pixels as :func:`observed_fraction` counts them);
    ring pixels beyond the mask count as not known."""
    w, h = _crop_sides(boxes, known.shape[0])
    grown, own = _crop_sums(boxes, known, grows=(1, 0))
    ring = grown - own
    return ring / np.maximum((w + 2) * (h + 2) - w * h, 1)


def observed_fraction(boxes: np.ndarray, known: np.ndarray) -> np.ndarray:
    """Share of known pixels ``[N]`` inside each normalised box ``[N, 4]`` over the square mask
    ``known bool [S, S]``; a pixel counts when its centre lies in the box."""
    w, h = _crop_sides(boxes, known.shape[0])
    return _crop_sums(boxes, known)[0] / np.maximum(w * h, 1)
