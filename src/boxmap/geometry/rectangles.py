"""Boxes from a binary pixel region: maximal rectangles and the greedy decomposition of a region into a few
overlapping axis-aligned boxes (:func:`decompose_region`), and the IoU of a box union against a region.

Pixel boxes here are integer, half-open ``(r0, c0, r1, c1)``; the continuous pixel boxes of the network
side are :mod:`boxmap.geometry.pixel_boxes`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numba as nb
import numpy as np

PixelBox = tuple[int, int, int, int]


def _maximal_rectangles(mask: np.ndarray, min_h: int, min_w: int):
    """Every maximal all-True rectangle of ``mask`` with at least ``min_h`` rows and ``min_w`` columns.

    Row-by-row histogram + stack algorithm, O(H * W): for each bottom row, each rectangle as wide as its
    height allows. Any all-True rectangle lies inside one of these, so size constraints can be applied
    to the candidates. Yields ``(area, (r0, c0, r1, c1))``.
    """
    h_, w_ = mask.shape
    heights = np.zeros(w_ + 1, dtype=np.int64)
    for r in range(h_):
        heights[:w_] = np.where(mask[r], heights[:w_] + 1, 0)
        if heights.max() < min_h:
            continue
        hs = heights.tolist()
        stack: list[tuple[int, int]] = []
        for c, h in enumerate(hs):
            start = c
            while stack and stack[-1][1] >= h:
                s, sh = stack.pop()
                if sh >= min_h and c - s >= min_w:
                    yield sh * (c - s), (r - sh + 1, s, r + 1, c)
                start = s
            stack.append((start, h))


@nb.njit(cache=True)
def _bridges(sums, r0, c0, r1, c1):  # pragma: no cover (compiled)
    """Whether the rectangle overlaps the region of ``sums[0]`` and that of one of ``sums[1:]``."""
    if sums[0, r1, c1] - sums[0, r0, c1] - sums[0, r1, c0] + sums[0, r0, c0] <= 0:
        return False
    for g in range(1, sums.shape[0]):
        if sums[g, r1, c1] - sums[g, r0, c1] - sums[g, r1, c0] + sums[g, r0, c0] > 0:
            return True
    return False


@nb.njit(cache=True)
def _best_rectangle_nb(mask, min_h, min_w, sums):  # pragma: no cover (compiled)
    """:func:`_maximal_rectangles` folded to the first rectangle of the largest area, compiled:
    ``(area, r0, c0, r1, c1)``, area 0 when none fits. ``sums``: summed-area tables ``[G, H + 1, W + 1]``;
    with ``G > 0`` only rectangles that overlap the region of ``sums[0]`` and that of one of ``sums[1:]``
    count (a bridge of :func:`_connect`), with ``G = 0`` every one."""
    h_, w_ = mask.shape
    heights = np.zeros(w_ + 1, np.int64)
    st_s = np.empty(w_ + 1, np.int64)
    st_h = np.empty(w_ + 1, np.int64)
    best, b0, b1, b2, b3 = 0, -1, -1, -1, -1
    for r in range(h_):
        top = 0
        for c in range(w_):
            heights[c] = heights[c] + 1 if mask[r, c] else 0
            top = max(top, heights[c])
        if top < min_h:
            continue
        n = 0
        for c in range(w_ + 1):
            h = heights[c]
            start = c
            while n > 0 and st_h[n - 1] >= h:
                n -= 1
                s, sh = st_s[n], st_h[n]
                if sh >= min_h and c - s >= min_w and sh * (c - s) > best and (
                        sums.shape[0] == 0 or _bridges(sums, r - sh + 1, s, r + 1, c)):
                    best, b0, b1, b2, b3 = sh * (c - s), r - sh + 1, s, r + 1, c
                start = s
            st_s[n], st_h[n] = start, h
            n += 1
    return best, b0, b1, b2, b3


_ANY = np.zeros((0, 1, 1), np.int64)
"""No group constraint for :func:`_best_rectangle_nb`."""


def _largest_rectangle(mask: np.ndarray, min_h: int, min_w: int) -> PixelBox | None:
    """Largest-area all-True rectangle of ``mask`` with sides of at least ``min_h`` x ``min_w`` pixels (the
    first of :func:`_maximal_rectangles` with that area; compiled, the same rectangle)."""
    area, r0, c0, r1, c1 = _best_rectangle_nb(np.ascontiguousarray(mask, dtype=np.bool_), int(min_h),
                                               int(min_w), _ANY)
    return (int(r0), int(c0), int(r1), int(c1)) if area > 0 else None


def _summed(mask: np.ndarray) -> np.ndarray:
    out = np.zeros((mask.shape[0] + 1, mask.shape[1] + 1), dtype=np.int64)
    out[1:, 1:] = mask.astype(np.int64).cumsum(0).cumsum(1)
    return out


def _extend_maximal(box: PixelBox, integral: np.ndarray) -> PixelBox:
    """Grow ``box`` one row/column at a time while it stays inside the region (summed-area table)."""
    rows, cols = integral.shape[0] - 1, integral.shape[1] - 1

    def full(r0, c0, r1, c1):
        s = integral[r1, c1] - integral[r0, c1] - integral[r1, c0] + integral[r0, c0]
        return s == (r1 - r0) * (c1 - c0)

    r0, c0, r1, c1 = box
    changed = True
    while changed:
        changed = False
        while r0 > 0 and full(r0 - 1, c0, r0, c1):
            r0 -= 1
            changed = True
        while r1 < rows and full(r1, c0, r1 + 1, c1):
            r1 += 1
            changed = True
        while c0 > 0 and full(r0, c0 - 1, r1, c0):
            c0 -= 1
            changed = True
        while c1 < cols and full(r0, c1, r1, c1 + 1):
            c1 += 1
            changed = True
    return (r0, c0, r1, c1)


def _overlap(a: PixelBox, b: PixelBox) -> bool:
    return min(a[2], b[2]) > max(a[0], b[0]) and min(a[3], b[3]) > max(a[1], b[1])


def decompose_region(
    mask: np.ndarray, max_boxes: int = 8, coverage: float = 0.98, min_side: int = 3
) -> list[PixelBox]:
    """A few overlapping axis-aligned boxes whose union approximates a binary region from inside.

    Greedy maximal rectangles: repeatedly take the largest rectangle of still-uncovered region pixels
    whose sides are at least ``min_side`` pixels (narrower slivers are never taken), grow it to be
    maximal inside the whole region (so consecutive boxes overlap), until ``coverage`` of the region is
    covered, ``max_boxes`` boxes are taken, or no rectangle of the minimum size is left. A room's boxes
    must form one overlapping group: groups of boxes that do not overlap the first box's group (parts of
    the region joined through a gap narrower than themselves) get a bridge box, the largest rectangle of
    the region overlapping both (beyond ``max_boxes``); groups that no bridge reaches are dropped.
    Boxes lie inside the region, so the IoU of their union with the region is the fraction covered
    (:func:`boxes_iou`). Rectilinear regions are covered exactly with few boxes;
    slanted walls become staircases and leave the corners uncovered.

    Args:
        mask: ``bool [H, W]`` region (need not be connected; only the part reached from the first box
            is kept).
        max_boxes: cap on the number of boxes.
        coverage: stop once this fraction of the region is covered.
        min_side: minimum box side, pixels.

    Returns:
        ``(r0, c0, r1, c1)`` half-open pixel boxes in ``mask``'s frame; empty when no box fits.
    """
    mask = np.asarray(mask, dtype=bool)
    total = int(mask.sum())
    if total == 0:
        return []
    rr, cc = np.nonzero(mask)
    R0, C0, R1, C1 = rr.min(), cc.min(), rr.max() + 1, cc.max() + 1
    sub = mask[R0:R1, C0:C1]
    integral = np.zeros((sub.shape[0] + 1, sub.shape[1] + 1), dtype=np.int64)
    integral[1:, 1:] = sub.astype(np.int64).cumsum(0).cumsum(1)
    uncovered = sub.copy()
    boxes: list[PixelBox] = []
    covered = 0
    while len(boxes) < max_boxes and covered < coverage * total:
        rect = _largest_rectangle(uncovered, min_side, min_side)
        if rect is None:
            break
        rect = _extend_maximal(rect, integral)
        r0, c0, r1, c1 = rect
        covered += int(uncovered[r0:r1, c0:c1].sum())
        uncovered[r0:r1, c0:c1] = False
        boxes.append(rect)
    boxes = _connect(sub, boxes, min_side)
    return [(b[0] + R0, b[1] + C0, b[2] + R0, b[3] + C0) for b in boxes]


def _groups(boxes: Sequence[PixelBox]) -> list[list[int]]:
    """Indices of ``boxes`` grouped by chains of overlaps, the group of box 0 first."""
    left, out = set(range(len(boxes))), []
    while left:
        seed = min(left)
        group, stack = {seed}, [seed]
        while stack:
            p = stack.pop()
            for q in list(left - group):
                if _overlap(boxes[p], boxes[q]):
                    group.add(q)
                    stack.append(q)
        left -= group
        out.append(sorted(group))
    return out


def _connect(region: np.ndarray, boxes: list[PixelBox], min_side: int) -> list[PixelBox]:
    """Make the boxes one overlapping group: add bridge boxes, drop what cannot be bridged.

    Boxes can end up apart when the region joins two parts through an opening narrower than the parts
    (a wide gap in a wall). A bridge is the largest maximal rectangle of the region that overlaps a box
    of the first group and a box of another; groups no bridge reaches are dropped.
    """
    boxes = list(boxes)
    if not boxes:
        return []
    for _ in range(len(boxes)):
        groups = _groups(boxes)
        if len(groups) < 2:
            break
        sums = np.zeros((len(groups), region.shape[0] + 1, region.shape[1] + 1), dtype=np.int64)
        for n, g in enumerate(groups):
            m = np.zeros(region.shape, dtype=bool)
            for k in g:
                r0, c0, r1, c1 = boxes[k]
                m[r0:r1, c0:c1] = True
            sums[n] = _summed(m)
        area, r0, c0, r1, c1 = _best_rectangle_nb(np.ascontiguousarray(region, dtype=np.bool_), int(min_side),
                                                  int(min_side), sums)
        if area <= 0:
            break
        boxes.append((int(r0), int(c0), int(r1), int(c1)))  # maximal already: it cannot grow further
    main = _groups(boxes)[0]
    return [boxes[k] for k in main]


def boxes_mask(shape: tuple[int, int], boxes: Sequence[PixelBox]) -> np.ndarray:
    out = np.zeros(shape, dtype=bool)
    for r0, c0, r1, c1 in boxes:
        out[r0:r1, c0:c1] = True
    return out


def iou(a: np.ndarray, b: np.ndarray) -> float:
    union = int(np.logical_or(a, b).sum())
    return float(np.logical_and(a, b).sum()) / union if union else 1.0


def boxes_iou(mask: np.ndarray, boxes: Sequence[PixelBox]) -> float:
    """IoU of the union of ``boxes`` against the region ``mask``."""
    return iou(np.asarray(mask, dtype=bool), boxes_mask(mask.shape, boxes))

