"""Box tensor helpers: format conversions, pairwise IoU / GIoU, room adjacency (paper Fig. 3), door frames.

Boxes are ``(x0, y0, x1, y1)`` (``xyxy``) unless a name says ``cxcywh``. Image convention: y grows downward,
so a box's North edge is ``y0``, South ``y1``, West ``x0``, East ``x1``. Every function accepts any number
of leading batch dimensions.
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import Tensor

__all__ = [
    "EDGE_PAIRS",
    "Adjacency",
    "box_cxcywh_to_xyxy",
    "box_xyxy_to_cxcywh",
    "box_area",
    "box_iou",
    "generalized_box_iou",
    "room_adjacency",
    "door_boxes_from_edges",
    "upper_pairs",
]

EDGE_PAIRS: tuple[str, ...] = ("N-S", "S-N", "W-E", "E-W")
"""Edge pair codes of :attr:`Adjacency.edge`: ``k`` means edge ``EDGE_PAIRS[k][0]`` of box ``i`` faces edge
``EDGE_PAIRS[k][2]`` of box ``j`` (0: ``i`` North / ``j`` South, ``j`` lies above ``i``; 1: ``i`` South /
``j`` North; 2: ``i`` West / ``j`` East; 3: ``i`` East / ``j`` West). Codes 0, 1 are horizontal walls, 2, 3
vertical ones; ``-1`` means not adjacent."""


def box_cxcywh_to_xyxy(b: Tensor) -> Tensor:
    """``[..., 4]`` ``(cx, cy, w, h)`` -> ``(x0, y0, x1, y1)``."""
    cx, cy, w, h = b.unbind(-1)
    return torch.stack([cx - 0.5 * w, cy - 0.5 * h, cx + 0.5 * w, cy + 0.5 * h], dim=-1)


def box_xyxy_to_cxcywh(b: Tensor) -> Tensor:
    """``[..., 4]`` ``(x0, y0, x1, y1)`` -> ``(cx, cy, w, h)``."""
    x0, y0, x1, y1 = b.unbind(-1)
    return torch.stack([(x0 + x1) / 2, (y0 + y1) / 2, x1 - x0, y1 - y0], dim=-1)


def box_area(b: Tensor) -> Tensor:
    """``[..., 4]`` -> ``[...]`` (negative extents clamp to 0)."""
    return (b[..., 2] - b[..., 0]).clamp(min=0) * (b[..., 3] - b[..., 1]).clamp(min=0)


def _iou_union(a: Tensor, b: Tensor, eps: float) -> tuple[Tensor, Tensor]:
    area_a, area_b = box_area(a), box_area(b)
    lt = torch.maximum(a[..., :, None, :2], b[..., None, :, :2])  # [..., N, M, 2]
    rb = torch.minimum(a[..., :, None, 2:], b[..., None, :, 2:])
    wh = (rb - lt).clamp(min=0)
    inter = wh[..., 0] * wh[..., 1]
    union = area_a[..., :, None] + area_b[..., None, :] - inter
    return inter / union.clamp(min=eps), union


def box_iou(a: Tensor, b: Tensor, eps: float = 1e-12) -> Tensor:
    """Pairwise IoU: ``a [..., N, 4]``, ``b [..., M, 4]`` -> ``[..., N, M]``."""
    return _iou_union(a, b, eps)[0]


def generalized_box_iou(a: Tensor, b: Tensor, eps: float = 1e-12) -> Tensor:
    """Pairwise generalised IoU (Rezatofighi et al. 2019) in ``[-1, 1]``.

    ``a [..., N, 4]``, ``b [..., M, 4]`` -> ``[..., N, M]``.
    """
    iou, union = _iou_union(a, b, eps)
    lt = torch.minimum(a[..., :, None, :2], b[..., None, :, :2])
    rb = torch.maximum(a[..., :, None, 2:], b[..., None, :, 2:])
    wh = (rb - lt).clamp(min=0)
    hull = wh[..., 0] * wh[..., 1]
    return iou - (hull - union) / hull.clamp(min=eps)


class Adjacency(NamedTuple):
    """Room-box adjacency of :func:`room_adjacency`, for boxes ``[..., N, 4]``.

    Attributes:
        adjacent: ``bool [..., N, N]``, symmetric, False on the diagonal.
        soft: ``float [..., N, N]`` in ``[0, 1]``, a differentiable score (sigmoids of the edge gap and the
            overlap, max over the four edge pairs), 0 on the diagonal.
        edge: ``long [..., N, N]``: the facing edge pair (code into :data:`EDGE_PAIRS`), ``-1`` where not
            adjacent.
        segment: ``[..., N, N, 4]`` the shared edge segment ``(x0, y0, x1, y1)``: a horizontal wall has
            ``y0 == y1`` (midway between the two facing edges) and spans the overlap ``[x0, x1]``; a
            vertical one has ``x0 == x1``. It is the door's reference frame. Where not adjacent it is the
            segment of the closest edge pair (meaningless, but finite).
    """

    adjacent: Tensor
    soft: Tensor
    edge: Tensor
    segment: Tensor


def room_adjacency(
    boxes: Tensor, tol: float = 0.05, min_overlap: float = 0.02, temperature: float = 0.01
) -> Adjacency:
    """Paper Fig. 3: boxes ``i`` and ``j`` are adjacent when an edge N/S/W/E of ``i`` lies within ``tol`` of
    the facing edge S/N/E/W of ``j`` and the two edges overlap by at least ``min_overlap`` along the wall.

    ``tol``, ``min_overlap`` and ``temperature`` (of the soft score) are in the boxes' units (normalised:
    0.05 of a 128-px crop is 6.4 px, wider than the 0.6 m thickest wall). When several edge pairs qualify
    the one with the smallest gap wins. No data-dependent control flow (exportable).
    """
    x0, y0, x1, y1 = boxes.unbind(-1)  # [..., N]

    def col(t):  # box i along rows
        return t[..., :, None]

    def row(t):  # box j along columns
        return t[..., None, :]

    # facing edge coordinates (of i, of j) for the four codes
    e_i = torch.stack([col(y0), col(y1), col(x0), col(x1)], dim=-1)  # [..., N, 1, 4]
    e_j = torch.stack([row(y1), row(y0), row(x1), row(x0)], dim=-1)  # [..., 1, N, 4]
    e_i, e_j = torch.broadcast_tensors(e_i, e_j)
    gap = (e_i - e_j).abs()  # [..., N, N, 4]
    # overlap along the wall: x-extent for horizontal walls (codes 0, 1), y-extent for vertical ones
    lo_x, hi_x = torch.maximum(col(x0), row(x0)), torch.minimum(col(x1), row(x1))
    lo_y, hi_y = torch.maximum(col(y0), row(y0)), torch.minimum(col(y1), row(y1))
    lo = torch.stack([lo_x, lo_x, lo_y, lo_y], dim=-1)
    hi = torch.stack([hi_x, hi_x, hi_y, hi_y], dim=-1)
    overlap = hi - lo

    n = boxes.shape[-2]
    off_diag = ~torch.eye(n, dtype=torch.bool, device=boxes.device)
    valid = (gap <= tol) & (overlap >= min_overlap) & off_diag[..., None]
    adjacent = valid.any(dim=-1)
    best = torch.where(valid, gap, torch.full_like(gap, float("inf"))).argmin(dim=-1)  # [..., N, N]
    # non-adjacent pairs: fall back to the closest edge pair for a finite segment
    best = torch.where(adjacent, best, gap.argmin(dim=-1))
    edge = torch.where(adjacent, best, torch.full_like(best, -1))

    pick = best.unsqueeze(-1)
    wall = 0.5 * (e_i + e_j).gather(-1, pick).squeeze(-1)
    seg_lo = lo.gather(-1, pick).squeeze(-1)
    seg_hi = hi.gather(-1, pick).squeeze(-1)
    horizontal = best < 2
    segment = torch.stack(
        [
            torch.where(horizontal, seg_lo, wall),
            torch.where(horizontal, wall, seg_lo),
            torch.where(horizontal, seg_hi, wall),
            torch.where(horizontal, wall, seg_hi),
        ],
        dim=-1,
    )
    score = torch.sigmoid((tol - gap) / temperature) * torch.sigmoid((overlap - min_overlap) / temperature)
    soft = score.amax(dim=-1) * off_diag.to(score.dtype)
    return Adjacency(adjacent=adjacent, soft=soft, edge=edge, segment=segment)


def door_boxes_from_edges(
    segment: Tensor, edge: Tensor, along: Tensor, size: Tensor, across: Tensor | None = None
) -> Tensor:
    """Square door boxes centred on shared edge segments.

    Args:
        segment: ``[..., 4]`` shared edge segments of :class:`Adjacency`.
        edge: ``long [...]`` edge pair codes (``-1`` is treated as horizontal).
        along: ``[...]`` position of the door centre along the segment in ``[0, 1]``: 0 puts the door's
            side flush with the segment's start, 1 with its end (the centre runs over ``[start + s/2,
            end - s/2]``; a segment shorter than the door puts it at the segment's middle).
        size: ``[...]`` door side ``s`` (normalised; square in pixels on a square crop).
        across: optional ``[...]`` shift of the door centre across the wall (normalised), which lets a
            door sit where the wall is when the predicted room edges are a little off.

    Returns:
        ``[..., 4]`` door boxes ``(x0, y0, x1, y1)`` straddling the wall.
    """
    horizontal = edge < 2
    s_lo = torch.where(horizontal, segment[..., 0], segment[..., 1])
    s_hi = torch.where(horizontal, segment[..., 2], segment[..., 3])
    wall = torch.where(horizontal, segment[..., 1], segment[..., 0])
    if across is not None:
        wall = wall + across
    lo, hi = s_lo + 0.5 * size, s_hi - 0.5 * size
    c_along = torch.where(hi > lo, lo + along * (hi - lo), 0.5 * (s_lo + s_hi))
    cx = torch.where(horizontal, c_along, wall)
    cy = torch.where(horizontal, wall, c_along)
    return torch.stack([cx - 0.5 * size, cy - 0.5 * size, cx + 0.5 * size, cy + 0.5 * size], dim=-1)


def upper_pairs(t: Tensor, n: int | None = None) -> Tensor:
    """Entries ``(i, j), i < j`` of a pair tensor ``[B, N, N, ...]`` -> ``[B, N(N-1)/2, ...]`` (row-major)."""
    n = t.shape[1] if n is None else n
    iu = torch.triu_indices(n, n, offset=1, device=t.device)
    return t[:, iu[0], iu[1]]
