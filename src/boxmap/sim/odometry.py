"""Wheel odometry that drifts: the pose the robot believes it has, and the frame its map is built in.

The robot moves on the ground truth; what it knows of its pose is the integral of noisy odometry. Every
motion between two measurements (one followed path, a *motion segment* of the odometry motion model of
Thrun, Burgard and Fox, *Probabilistic Robotics* §5.4) adds a translation and a heading error whose
standard deviations grow with the segment's length and turn. With ``k = noise`` (a fraction of the
distance: 0.01 is 1 %), ``D`` the length of the path the robot followed, ``Δ`` its net displacement (true
frame) and ``δ_rot`` the turn between this segment's net direction and the previous one's (radians, in
``[0, π]``; 0 for the first segment):

* heading: ``ε_θ ~ N(0, σ_θ²)``, ``σ_θ = k · (δ_rot + D / L_θ)`` with ``L_θ`` = :data:`HEADING_LENGTH_M`
  (10 m): 1 % of each turn, and at 1 % 0.001 rad (0.057°) per metre driven. ``L_θ`` makes the two
  position errors of a 20 m segment equal: the lateral error of the heading's ``σ_θ D / 2`` and the
  translation's ``k D``;
* translation: ``e ~ N(0, σ_t² I₂)``, ``σ_t = k · D`` per axis;
* belief update (midpoint heading): ``b' = b + R(φ + ε_θ / 2) Δ + e``, ``φ' = φ + ε_θ``,

where ``b`` is the believed position (continuous pixel coordinates, :mod:`boxmap.world.grid`) and ``φ``
the heading error (believed minus true heading; the true heading is the map's axes). Both start exact.

Frames. A point ``p`` the laser sees from the true position ``t`` is put by the robot at
``b + R(φ) (p - t)`` (:meth:`Odometry.to_belief`: the local map of the scan rotated by ``φ`` about the
robot and moved to ``b``, nearest-neighbour). A path the robot plans in its believed frame from its
believed cell ``c_0`` is driven as the same motion relative to the true pose, turned by its heading error:
cells ``floor(t + R(-φ) (c_i - c_0))``, joined into an 8-connected path up to the grid's edge
(:meth:`Odometry.true_path`); the episode cuts it at the first wall of the ground truth. With
``noise = 0`` every method is the identity and nothing is drawn from the generator.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from skimage.draw import line

from boxmap.world.grid import FREE

HEADING_LENGTH_M: float = 10.0
"""Metres of driving over which the heading error's standard deviation grows by ``noise`` radians."""


def rotation(phi: float) -> np.ndarray:
    """``R(φ)`` acting on ``(u, v)`` (u along columns, v along rows)."""
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def connect(cells: np.ndarray) -> np.ndarray:
    """``int [N, 2]`` cells joined into an 8-connected path (straight lines between gaps, repeats dropped)."""
    out = [cells[0]]
    for a, b in zip(cells[:-1], cells[1:], strict=True):
        if (a == b).all():
            continue
        if np.abs(b - a).max() > 1:
            rr, cc = line(int(a[0]), int(a[1]), int(b[0]), int(b[1]))
            out.extend(np.stack([rr[1:], cc[1:]], axis=1))
        else:
            out.append(b)
    return np.asarray(out, dtype=np.int64).reshape(-1, 2)


class Odometry:
    """The believed pose of a robot started at ``cell`` on a grid of ``shape`` (see the module docstring).

    Args:
        cell: the start ``(row, col)``; the belief starts exact, at its centre.
        shape: ``(rows, cols)`` of the map (the believed cell is clipped to it).
        noise: ``k``, the translation error's standard deviation as a fraction of the distance driven.
        resolution: metres per pixel.
        rng: the episode's generator (drawn from only when ``noise > 0``).
    """

    def __init__(self, cell, shape, noise: float, resolution: float, rng: np.random.Generator | None):
        if not (noise >= 0 and math.isfinite(noise)):
            raise ValueError(f"odometry noise must be a non-negative fraction of the distance, got {noise}")
        if noise > 0 and rng is None:
            raise ValueError("a numpy.random.Generator (rng) is required when the odometry noise is > 0")
        self.noise, self.resolution, self.rng = float(noise), float(resolution), rng
        self.shape = (int(shape[0]), int(shape[1]))
        self.uv = np.array([cell[1] + 0.5, cell[0] + 0.5])
        """Believed position ``b`` in continuous pixel coordinates."""
        self.heading = 0.0
        """Heading error ``φ`` in radians (believed minus true)."""
        self._last_dir: float | None = None

    @property
    def drifts(self) -> bool:
        return self.noise > 0

    @property
    def cell(self) -> tuple[int, int]:
        """The believed cell ``(row, col)``: the cell holding :attr:`uv`, clipped to the map."""
        r = min(max(int(math.floor(self.uv[1])), 0), self.shape[0] - 1)
        c = min(max(int(math.floor(self.uv[0])), 0), self.shape[1] - 1)
        return r, c

    def error_px(self, true_cell) -> float:
        """Distance in pixels from the believed position to the centre of ``true_cell``."""
        return float(math.hypot(self.uv[0] - true_cell[1] - 0.5, self.uv[1] - true_cell[0] - 0.5))

    def true_path(self, planned: np.ndarray, true_cell) -> np.ndarray:
        """The cells the robot drives from ``true_cell`` when it follows ``planned`` (believed frame, from its
        believed cell): the same motion turned by ``-φ``, 8-connected."""
        planned = np.asarray(planned, dtype=np.int64)
        if not self.drifts:
            return planned
        d = (planned - planned[0])[:, ::-1].astype(np.float64)  # (du, dv)
        uv = np.array([true_cell[1] + 0.5, true_cell[0] + 0.5]) + d @ rotation(-self.heading).T
        cells = connect(np.floor(uv[:, ::-1]).astype(np.int64))
        rows, cols = self.shape
        outside = (cells[:, 0] < 0) | (cells[:, 0] >= rows) | (cells[:, 1] < 0) | (cells[:, 1] >= cols)
        return cells[: int(np.argmax(outside))] if outside.any() else cells  # the grid's edge is a wall

    def moved(self, true_cells: np.ndarray, distance_m: float) -> None:
        """Integrate the segment the robot drove (``true_cells``, ``distance_m`` long) with its noise."""
        p = np.asarray(true_cells, dtype=np.float64)
        delta = (p[-1] - p[0])[::-1]  # (du, dv)
        if not self.drifts:
            self.uv = self.uv + delta
            return
        d_px = float(distance_m) / self.resolution
        turn = 0.0
        if np.any(delta):
            direction = math.atan2(delta[1], delta[0])
            if self._last_dir is not None:
                turn = abs((direction - self._last_dir + math.pi) % (2 * math.pi) - math.pi)
            self._last_dir = direction
        k = self.noise
        eps = self.rng.normal(0.0, k * (turn + float(distance_m) / HEADING_LENGTH_M))
        e = self.rng.normal(0.0, k * d_px, size=2)
        self.uv = self.uv + rotation(self.heading + eps / 2) @ delta + e
        self.heading += float(eps)

    def to_belief(self, local: np.ndarray, true_cell) -> np.ndarray:
        """The local map of a scan taken at ``true_cell`` (true frame, map-sized) in the believed frame:
        rotated by ``φ`` about the robot and moved to its believed position; the believed cell is FREE."""
        if not self.drifts:
            return local
        rot = rotation(self.heading)
        t = np.array([true_cell[1] + 0.5, true_cell[0] + 0.5])
        half = np.array([0.5, 0.5])  # OpenCV puts pixel centres on integers
        m = np.hstack([rot, (self.uv - rot @ (t - half) - half)[:, None]])
        rows, cols = local.shape
        out = cv2.warpAffine(local, m, (cols, rows), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT,
                             borderValue=0)
        out[self.cell] = FREE
        return out
