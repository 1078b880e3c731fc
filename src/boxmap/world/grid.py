"""Grid frames: the one place that converts between world metres and pixels.

Convention (image convention, docs/design.md): x grows with the column, y grows with the row. Pixel
``(row i, col j)`` covers ``x in [ox + j*res, ox + (j+1)*res)`` and ``y in [oy + i*res, oy + (i+1)*res)``
where ``(ox, oy)`` is :attr:`GridSpec.origin`, the world position of pixel (0, 0)'s corner.

*Continuous pixel coordinates* ``(u, v) = ((x - ox)/res, (y - oy)/res)`` put pixel ``(i, j)``'s centre at
``(j + 0.5, i + 0.5)``; the analytic box TSDF and the crops are written in them.

Occupancy codes (:data:`UNKNOWN`, :data:`FREE`, :data:`OCCUPIED`) are stored as ``uint8``; the network
sees them as float channels with free = +1, occupied = -1, unknown = 0 (:func:`occupancy_to_channel`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

UNKNOWN: int = 0
FREE: int = 1
OCCUPIED: int = 2

DEFAULT_RESOLUTION: float = 0.14
"""Metres per pixel used by the paper (and by default everywhere)."""

CROP_SIZE: int = 128
"""Side of the robot-centred crops fed to the network, in pixels (9 m range = 64 px at 0.14 m/px)."""


@dataclass(frozen=True)
class GridSpec:
    """Shape, resolution and origin of a grid.

    Attributes:
        shape: ``(rows, cols)``.
        resolution: metres per pixel.
        origin: world ``(x, y)`` of the corner of pixel (0, 0), in metres.
    """

    shape: tuple[int, int]
    resolution: float = DEFAULT_RESOLUTION
    origin: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        rows, cols = self.shape
        if rows <= 0 or cols <= 0:
            raise ValueError(f"grid shape must be positive, got {self.shape}")
        if not (self.resolution > 0 and np.isfinite(self.resolution)):
            raise ValueError(f"grid resolution must be a positive number of metres, got {self.resolution}")
        object.__setattr__(self, "shape", (int(rows), int(cols)))
        object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))

    # --- world <-> continuous pixel coordinates -------------------------------------------------------
    def world_to_pixel(self, xy) -> np.ndarray:
        """World ``[..., (x, y)]`` in metres -> continuous pixel ``[..., (u, v)]`` (u along columns)."""
        xy = np.asarray(xy, dtype=np.float64)
        return (xy - np.asarray(self.origin)) / self.resolution

    def pixel_to_world(self, uv) -> np.ndarray:
        """Continuous pixel ``[..., (u, v)]`` -> world ``[..., (x, y)]`` in metres."""
        uv = np.asarray(uv, dtype=np.float64)
        return uv * self.resolution + np.asarray(self.origin)

    def world_to_cell(self, xy) -> np.ndarray:
        """World ``[..., (x, y)]`` -> integer cell ``[..., (row, col)]`` containing it."""
        uv = np.floor(self.world_to_pixel(xy)).astype(np.int64)
        return uv[..., ::-1].copy()

    def cell_to_world(self, rc) -> np.ndarray:
        """Integer cell ``[..., (row, col)]`` -> world ``[..., (x, y)]`` of its centre."""
        rc = np.asarray(rc, dtype=np.float64)
        return self.pixel_to_world(rc[..., ::-1] + 0.5)

    def box_to_pixel(self, box) -> np.ndarray:
        """World box ``(x0, y0, x1, y1)`` -> continuous pixel box ``(u0, v0, u1, v1)``."""
        b = np.asarray(box, dtype=np.float64).reshape(-1, 4)
        out = np.concatenate([self.world_to_pixel(b[:, :2]), self.world_to_pixel(b[:, 2:])], axis=1)
        return out.reshape(np.shape(box))

    def box_to_world(self, box) -> np.ndarray:
        """Continuous pixel box ``(u0, v0, u1, v1)`` -> world box ``(x0, y0, x1, y1)``; the inverse of
        :meth:`box_to_pixel`."""
        b = np.asarray(box, dtype=np.float64).reshape(-1, 4)
        out = np.concatenate([self.pixel_to_world(b[:, :2]), self.pixel_to_world(b[:, 2:])], axis=1)
        return out.reshape(np.shape(box))

    def contains_cell(self, rc) -> bool:
        r, c = int(rc[0]), int(rc[1])
        return 0 <= r < self.shape[0] and 0 <= c < self.shape[1]

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """World ``(x0, y0, x1, y1)`` covered by the grid."""
        ox, oy = self.origin
        return (ox, oy, ox + self.shape[1] * self.resolution, oy + self.shape[0] * self.resolution)


def occupancy_to_channel(grid: np.ndarray) -> np.ndarray:
    """uint8 occupancy codes -> float32 network channel: free +1, occupied -1, unknown 0."""
    grid = np.asarray(grid)
    out = np.zeros(grid.shape, dtype=np.float32)
    out[grid == FREE] = 1.0
    out[grid == OCCUPIED] = -1.0
    return out


def crop_centered(grid: np.ndarray, center_rc, size: int = CROP_SIZE, fill=UNKNOWN) -> np.ndarray:
    """Axis-aligned ``size x size`` crop with cell ``center_rc`` at crop cell ``(size//2, size//2)``.

    Cells outside ``grid`` are ``fill``. Works for any trailing-2-D array (``[..., H, W]``).
    """
    grid = np.asarray(grid)
    r, c = int(center_rc[0]), int(center_rc[1])
    h, w = grid.shape[-2:]
    half = size // 2
    out = np.full(grid.shape[:-2] + (size, size), fill, dtype=grid.dtype)
    r0, c0 = r - half, c - half
    sr0, sr1 = max(r0, 0), min(r0 + size, h)
    sc0, sc1 = max(c0, 0), min(c0 + size, w)
    if sr0 < sr1 and sc0 < sc1:
        out[..., sr0 - r0 : sr1 - r0, sc0 - c0 : sc1 - c0] = grid[..., sr0:sr1, sc0:sc1]
    return out


def crop_to_world(boxes_norm: np.ndarray, pose_rc, size: int = CROP_SIZE) -> np.ndarray:
    """Normalised crop boxes ``[N, 4]`` predicted at robot cell ``pose_rc`` -> world pixel boxes."""
    r0, c0 = pose_rc[0] - size // 2, pose_rc[1] - size // 2
    b = np.asarray(boxes_norm, dtype=np.float64).reshape(-1, 4) * size
    return b + np.array([c0, r0, c0, r0], dtype=np.float64)


def world_to_crop(boxes_px: np.ndarray, pose_rc, size: int = CROP_SIZE) -> np.ndarray:
    """World pixel boxes -> normalised crop boxes (not clipped); the inverse of :func:`crop_to_world`."""
    r0, c0 = pose_rc[0] - size // 2, pose_rc[1] - size // 2
    b = np.asarray(boxes_px, dtype=np.float64).reshape(-1, 4) - np.array([c0, r0, c0, r0], dtype=np.float64)
    return b / size


def crop_boxes(boxes_px: np.ndarray, pose_rc, size: int = CROP_SIZE,
               min_visible: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """World pixel boxes -> (normalised boxes clipped to the crop at ``pose_rc``, kept mask): a box is kept
    when at least ``min_visible`` of its area, and 2 px of each side, lie inside the crop."""
    r0, c0 = pose_rc[0] - size // 2, pose_rc[1] - size // 2
    b = np.asarray(boxes_px, dtype=np.float64).reshape(-1, 4) - np.array([c0, r0, c0, r0], dtype=np.float64)
    clipped = np.clip(b, 0.0, size)
    w, h = clipped[:, 2] - clipped[:, 0], clipped[:, 3] - clipped[:, 1]
    area = (b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])
    keep = (w >= 2) & (h >= 2) & (w * h >= min_visible * area)
    return (clipped / size).astype(np.float32), keep
