"""Rasterise a :class:`~boxmap.world.floorplan.Floorplan`: occupancy grid, ground-truth TSDF, boxes in pixels.

* Occupancy: a pixel is :data:`FREE` when its centre lies in a room box or a door box, else
  :data:`OCCUPIED` (walls and the outside are the same to a laser and to a planner).
* TSDF (docs/design.md): signed L-infinity (chessboard) distance from a pixel centre to the nearest boundary
  between free and occupied space, in pixels, positive in free space and negative in walls, truncated at
  ``±gamma`` and divided by ``gamma``. With :func:`cv2.distanceTransform` (``DIST_C``) giving the
  chessboard distance ``d`` from a pixel to the nearest pixel of the other class, the boundary lies half a
  pixel before that pixel, so ``tsdf = ±(d - 0.5)``. That half pixel makes the analytic ReLU TSDF of a box
  (paper eq. 2-3, evaluated at pixel centres ``(j + 0.5, i + 0.5)``) equal the ground truth exactly for a
  lone rectangular room.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from boxmap.geometry.conventions import GAMMA_PX
from boxmap.world.floorplan import Box, Floorplan
from boxmap.world.grid import DEFAULT_RESOLUTION, FREE, OCCUPIED, GridSpec

"""Default TSDF truncation, in pixels."""


@dataclass(frozen=True)
class Raster:
    """A rasterised floorplan.

    Attributes:
        spec: the grid frame.
        occupancy: ``uint8 [H, W]`` codes (FREE / OCCUPIED).
        room_id: ``int16 [H, W]``: index of the room whose box holds the pixel centre, ``-1`` elsewhere
            (doors and walls).
        room_boxes: ``float64 [B, 4]`` continuous pixel boxes ``(u0, v0, u1, v1)`` of every room box.
        room_box_room: ``int64 [B]`` room index of each row of ``room_boxes``.
        door_boxes: ``float64 [D, 4]`` continuous pixel boxes of the doors.
        door_rooms: ``int64 [D, 2]`` the two rooms of each door.
        unknown: ``bool [H, W]`` cells an occupancy map does not know (stored OCCUPIED in ``occupancy``:
            a wall to the laser; metrics may leave them out), or None (floorplans know every cell).
        meta: provenance of a world built from a map (``name``, ``path``, ``source``, ...); empty for
            floorplans.
    """

    spec: GridSpec
    occupancy: np.ndarray
    room_id: np.ndarray
    room_boxes: np.ndarray
    room_box_room: np.ndarray
    door_boxes: np.ndarray
    door_rooms: np.ndarray
    unknown: np.ndarray | None = None
    meta: dict = field(default_factory=dict, compare=False)

    def tsdf(self, gamma: float = GAMMA_PX) -> np.ndarray:
        return tsdf_from_occupancy(self.occupancy, gamma)

    @property
    def free_mask(self) -> np.ndarray:
        return self.occupancy == FREE


def grid_for(plan: Floorplan, resolution: float = DEFAULT_RESOLUTION, margin: int = 4) -> GridSpec:
    """The smallest grid holding ``plan`` with ``margin`` wall pixels around it, origin on the lattice."""
    bb = plan.bbox
    ox = np.floor(bb.x0 / resolution + 1e-9) * resolution - margin * resolution
    oy = np.floor(bb.y0 / resolution + 1e-9) * resolution - margin * resolution
    cols = int(np.ceil((bb.x1 - ox) / resolution - 1e-9)) + margin
    rows = int(np.ceil((bb.y1 - oy) / resolution - 1e-9)) + margin
    return GridSpec((rows, cols), resolution, (float(ox), float(oy)))


def box_cells(spec: GridSpec, box: Box) -> tuple[slice, slice]:
    """Row and column slices of the pixels whose centres lie in ``box`` (clipped to the grid)."""
    u0, v0, u1, v1 = spec.box_to_pixel(box.as_tuple())
    # pixel j is inside when u0 <= j + 0.5 < u1
    c0, c1 = int(np.ceil(u0 - 0.5 - 1e-9)), int(np.ceil(u1 - 0.5 - 1e-9))
    r0, r1 = int(np.ceil(v0 - 0.5 - 1e-9)), int(np.ceil(v1 - 0.5 - 1e-9))
    rows, cols = spec.shape
    return slice(max(r0, 0), max(min(r1, rows), 0)), slice(max(c0, 0), max(min(c1, cols), 0))


def rasterize(
    plan: Floorplan, spec: GridSpec | None = None, resolution: float = DEFAULT_RESOLUTION
) -> Raster:
    """Occupancy grid, room ids and pixel boxes of ``plan`` on ``spec`` (default :func:`grid_for`)."""
    spec = spec or grid_for(plan, resolution)
    occ = np.full(spec.shape, OCCUPIED, dtype=np.uint8)
    room_id = np.full(spec.shape, -1, dtype=np.int16)
    for i, b in plan.boxes:
        rs, cs = box_cells(spec, b)
        occ[rs, cs] = FREE
        room_id[rs, cs] = i
    for d in plan.doors:
        rs, cs = box_cells(spec, d.box)
        occ[rs, cs] = FREE
    rb = [spec.box_to_pixel(b.as_tuple()) for _, b in plan.boxes]
    db = [spec.box_to_pixel(d.box.as_tuple()) for d in plan.doors]
    return Raster(
        spec=spec,
        occupancy=occ,
        room_id=room_id,
        room_boxes=np.array(rb, dtype=np.float64).reshape(-1, 4),
        room_box_room=np.array([i for i, _ in plan.boxes], dtype=np.int64),
        door_boxes=np.array(db, dtype=np.float64).reshape(-1, 4),
        door_rooms=np.array([d.rooms for d in plan.doors], dtype=np.int64).reshape(-1, 2),
    )


def signed_distance(occupancy: np.ndarray, clip: float = 64.0) -> np.ndarray:
    """Signed L-infinity distance ``float32 [H, W]`` in pixels to the free/wall boundary, within ``±clip``.

    Positive in free space, negative elsewhere (see the module docstring). Only :data:`FREE` pixels count
    as free space; everything else (occupied, unknown) is wall, and so is everything beyond the border.
    """
    if clip <= 0:
        raise ValueError(f"clip must be positive, got {clip}")
    free = np.asarray(occupancy) == FREE
    pad = int(np.ceil(clip)) + 1
    free_p = np.pad(free, pad, constant_values=False).astype(np.uint8)
    # distance of each free pixel to the nearest non-free pixel and vice versa (zeros are the targets)
    d_free = cv2.distanceTransform(free_p, cv2.DIST_C, 3)
    d_wall = cv2.distanceTransform(1 - free_p, cv2.DIST_C, 3)
    sdf = np.where(free_p > 0, d_free - 0.5, -(d_wall - 0.5))[pad:-pad, pad:-pad]
    return np.clip(sdf, -clip, clip).astype(np.float32)


def tsdf_from_occupancy(occupancy: np.ndarray, gamma: float = GAMMA_PX) -> np.ndarray:
    """Ground-truth TSDF ``float32 [H, W]`` in ``[-1, 1]``: :func:`signed_distance` cut at ±gamma, / gamma."""
    if gamma <= 0:
        raise ValueError(f"gamma must be positive, got {gamma}")
    return (signed_distance(occupancy, gamma) / np.float32(gamma)).astype(np.float32)
