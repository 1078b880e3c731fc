"""Parametric TSDFs of boxes (paper eq. 2-4) and door diamonds, batched and differentiable in torch.

Conventions (docs/design.md):

* Boxes are ``(x0, y0, x1, y1)`` normalised to ``[0, 1]`` over the pixel grid (x along columns), so a box
  covers pixels ``u in [x0 * W, x1 * W)`` and ``v in [y0 * H, y1 * H)`` in continuous pixel coordinates.
* The TSDF is evaluated at pixel centres ``(j + 0.5, i + 0.5)`` (normalised: ``((j + 0.5) / W,
  (i + 0.5) / H)``) as a signed L-infinity distance in pixels, truncated at ``±gamma_px`` and divided by
  ``gamma_px``: values lie in ``[-1, 1]``, positive inside the box. For a lone rectangle whose edges lie on
  the pixel lattice this equals :func:`boxmap.world.raster.tsdf_from_occupancy` exactly.

Every function takes any number of leading batch dimensions ``[...]``.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor

__all__ = [
    "pixel_centers",
    "tsdf_1d",
    "box_tsdf",
    "composite_tsdf",
    "door_diamond",
    "composite_diamond",
    "render_boxmap",
]


def pixel_centers(height: int, width: int, *, device=None, dtype=torch.float32) -> tuple[Tensor, Tensor]:
    """Continuous pixel coordinates of the pixel centres: ``u [W] = j + 0.5`` and ``v [H] = i + 0.5``."""
    u = torch.arange(width, device=device, dtype=dtype) + 0.5
    v = torch.arange(height, device=device, dtype=dtype) + 0.5
    return u, v


def tsdf_1d(coord: Tensor, lo: Tensor, hi: Tensor, gamma: float) -> Tensor:
    """Paper eq. (3): truncated signed distance to the interval ``[lo, hi]`` along one axis.

    ``min(ReLU(c - lo + g) - ReLU(c - lo - g) - g, -ReLU(c - hi + g) + ReLU(c - hi - g) + g)``, i.e.
    ``min(clamp(c - lo, -g, g), clamp(hi - c, -g, g))``. All arguments share one unit (pixels here) and
    broadcast against each other; the result is not divided by ``gamma``.
    """
    a = F.relu(coord - lo + gamma) - F.relu(coord - lo - gamma) - gamma
    b = -F.relu(coord - hi + gamma) + F.relu(coord - hi - gamma) + gamma
    return torch.minimum(a, b)


def box_tsdf(boxes: Tensor, height: int, width: int, gamma_px: float) -> Tensor:
    """Paper eq. (2)-(3): TSDF of each box on an ``height x width`` pixel grid.

    Args:
        boxes: ``[..., N, 4]`` normalised ``(x0, y0, x1, y1)``.
        height, width: the pixel grid.
        gamma_px: truncation in pixels.

    Returns:
        ``[..., N, H, W]`` in ``[-1, 1]`` (signed L-infinity distance in pixels / ``gamma_px``).
    """
    if gamma_px <= 0:
        raise ValueError(f"gamma_px must be positive, got {gamma_px}")
    u, v = pixel_centers(height, width, device=boxes.device, dtype=boxes.dtype)
    x0, y0, x1, y1 = (boxes[..., k, None] for k in range(4))  # [..., N, 1]
    fx = tsdf_1d(u, x0 * width, x1 * width, gamma_px)  # [..., N, W]
    fy = tsdf_1d(v, y0 * height, y1 * height, gamma_px)  # [..., N, H]
    f = torch.minimum(fx.unsqueeze(-2), fy.unsqueeze(-1))  # [..., N, H, W]
    return f / gamma_px


def composite_tsdf(boxes: Tensor, gates: Tensor, height: int, width: int, gamma_px: float) -> Tensor:
    """Paper eq. (4), in ``/gamma`` units: ``max_i (q_i * (f_i + 1) - 1)``.

    Args:
        boxes: ``[..., N, 4]`` normalised boxes.
        gates: ``[..., N]`` existence probabilities ``q_i`` in ``[0, 1]``; a gate of 0 contributes ``-1``, the
            least value a TSDF takes, so the box changes nothing.
        height, width, gamma_px: as :func:`box_tsdf`.

    Returns:
        ``[..., H, W]`` in ``[-1, 1]``; ``-1`` everywhere when ``N == 0``.
    """
    if boxes.shape[-2] == 0:
        return boxes.new_full((*boxes.shape[:-2], height, width), -1.0)
    f = box_tsdf(boxes, height, width, gamma_px)
    g = gates[..., None, None].to(f.dtype)
    return (g * (f + 1.0) - 1.0).amax(dim=-3)


def door_diamond(boxes: Tensor, height: int, width: int, gamma_px: float) -> Tensor:
    """Door diamonds of paper eq. (5): ``ReLU(s/2 - ||p - c||_1)`` in pixels, divided by ``gamma_px``.

    ``c`` is the box centre and ``s`` its side in pixels (the mean of its pixel width and height; door boxes
    are squares).

    Args:
        boxes: ``[..., N, 4]`` normalised door boxes.

    Returns:
        ``[..., N, H, W]``, non-negative, peak ``s / (2 gamma_px)`` at the centre.
    """
    u, v = pixel_centers(height, width, device=boxes.device, dtype=boxes.dtype)
    cu = (boxes[..., 0, None] + boxes[..., 2, None]) * (0.5 * width)  # [..., N, 1]
    cv = (boxes[..., 1, None] + boxes[..., 3, None]) * (0.5 * height)
    side = 0.5 * ((boxes[..., 2] - boxes[..., 0]) * width + (boxes[..., 3] - boxes[..., 1]) * height)
    du = (u - cu).abs().unsqueeze(-2)  # [..., N, 1, W]
    dv = (v - cv).abs().unsqueeze(-1)  # [..., N, H, 1]
    return F.relu(side[..., None, None] / 2 - du - dv) / gamma_px


def composite_diamond(boxes: Tensor, probs: Tensor, height: int, width: int, gamma_px: float) -> Tensor:
    """``max_i p_i * diamond_i``: ``[..., H, W]`` (zeros when ``N == 0``); ``probs`` is ``[..., N]``."""
    if boxes.shape[-2] == 0:
        return boxes.new_zeros((*boxes.shape[:-2], height, width))
    d = door_diamond(boxes, height, width, gamma_px)
    return (probs[..., None, None].to(d.dtype) * d).amax(dim=-3)


def render_boxmap(
    room_boxes: Tensor,
    room_probs: Tensor,
    height: int,
    width: int,
    gamma_px: float,
    door_boxes: Tensor | None = None,
    door_probs: Tensor | None = None,
) -> Tensor:
    """Composite TSDF ``[..., H, W]`` of room boxes ``[..., N, 4]`` and optional door boxes ``[..., D, 4]``.

    Doors are boxes like rooms (paper Fig. 4b: a doorway merges a square box into the two rooms). Pass
    thresholded probabilities (0/1) for a hard map, probabilities for the differentiable one.
    """
    if door_boxes is not None:
        if door_probs is None:
            raise ValueError("door_probs is required with door_boxes")
        room_boxes = torch.cat([room_boxes, door_boxes.to(room_boxes.dtype)], dim=-2)
        room_probs = torch.cat([room_probs, door_probs.to(room_probs.dtype)], dim=-1)
    return composite_tsdf(room_boxes, room_probs, height, width, gamma_px)
