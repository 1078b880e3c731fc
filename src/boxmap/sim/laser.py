"""A 2-D laser range finder on an occupancy grid: exact grid traversal (Amanatides & Woo) in numba.

Frames (:mod:`boxmap.world.grid`): the pose is a point ``(u, v)`` in *continuous pixel coordinates* (u
along columns, v along rows; pixel ``(i, j)`` has its centre at ``(j + 0.5, i + 0.5)``). Beam ``k`` points
at angle ``theta_k = k * fov / beams``: ``theta = 0`` along +u (columns, +x), ``theta = pi/2`` along +v
(rows, +y). The scan is axis-aligned with the map (the paper's robot knows the map alignment).

Ray semantics (shared with :func:`boxmap.sim.reference.reference_scan`, which checks them):

* A ray walks the cells it passes through, in order (exact traversal, no sampling). Only
  :data:`~boxmap.world.grid.OCCUPIED` cells stop it; FREE and UNKNOWN cells let it through. A cell outside
  the grid stops it too (the grid's boundary is a wall): a *boundary hit*, with ``hit=True`` and a hit
  cell outside the grid. The grid must hold the codes 0 / 1 / 2 only.
* When the ray passes exactly through a cell corner (the two crossing parameters agree within
  :data:`CORNER_EPS` pixels) it touches both side neighbours; if either is occupied (or outside the grid)
  the beam hits there. So no ray slips through a 1-pixel-thick diagonal wall (an 8-connected chain of
  occupied cells). When both side neighbours block, the reported hit cell is the one across the column
  line (``(i, j + step_u)``); the local map marks both.
* The range is the Euclidean distance, in metres, from the pose to the point where the ray enters the hit
  cell. A ray entering no blocking cell within ``max_range`` has range ``max_range`` and ``hit=False``.
* Local map (:meth:`Laser.scan_map`, :meth:`Laser.scan_world`): FREE on the robot's cell and on every cell
  a beam enters before its hit, at a distance ``<= max_range``; OCCUPIED at hit cells inside the grid;
  UNKNOWN elsewhere. A cell that one beam sees free and another hits is OCCUPIED. Side cells a beam only
  grazes at a corner are not marked free.
* Noise (``noise_std > 0``): ``N(0, noise_std)`` metres is added to the range of every *hit* beam, which
  is then clipped to ``[0, max_range]``. The map marks FREE the cells the ray enters at a distance up to
  the noisy range, but never the true hit cell or anything behind it (so noise never opens a wall), and
  OCCUPIED the true hit cell when the error is under half a cell, else the cell that holds the noisy end
  point (when it is inside the grid), but never the robot's own cell (a reading that short is below any
  laser's minimum range). The raster's walls lie on cell boundaries, so without the half-cell
  rule any negative error, however small, would put the end point in the free cell before the wall: half
  the beams of a 1 cm noise would draw a wall one cell into the room. One normal is drawn per beam (hit
  or not), so the same generator state gives the same scan.
* Missed returns (``miss_prob > 0``): each beam independently gives no return with probability
  ``miss_prob`` (drawn after the range noise): range ``max_range``, ``hit=False``, and it marks nothing in
  the local map (a mapper drops a beam without a return). The robot's cell stays FREE.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from boxmap.errors import PoseError
from boxmap.sim.raycast import scan_kernel
from boxmap.world.grid import CROP_SIZE, DEFAULT_RESOLUTION, OCCUPIED

CORNER_EPS: float = 1e-9
"""Two crossing parameters closer than this (in pixels along the ray) count as one exact corner crossing."""


@dataclass(frozen=True, eq=False)
class Scan:
    """One laser scan.

    Attributes:
        ranges: ``float32 [beams]`` metres, in ``[0, max_range]`` (``max_range`` where no hit).
        hits: ``bool [beams]``: the beam stopped on an occupied cell or on the grid's boundary.
        angles: ``float32 [beams]`` radians, ``theta_k = k * fov / beams`` (read-only, shared by scans).
        origin: the pose ``(u, v)`` in continuous pixel coordinates.
        hit_cells: ``int32 [beams, 2]`` ``(row, col)`` of the cell each beam hit (outside the grid for a
            boundary hit); meaningless where ``hits`` is False.
        resolution: metres per pixel of the grid the scan was taken on.
    """

    ranges: np.ndarray
    hits: np.ndarray
    angles: np.ndarray
    origin: tuple[float, float]
    hit_cells: np.ndarray | None = None
    resolution: float = DEFAULT_RESOLUTION

    @property
    def beams(self) -> int:
        return int(self.ranges.shape[0])

    def endpoints(self) -> np.ndarray:
        """``float64 [beams, 2]`` end points ``(u, v)`` of the beams in continuous pixel coordinates."""
        r = self.ranges.astype(np.float64) / self.resolution
        a = self.angles.astype(np.float64)
        return np.stack([self.origin[0] + r * np.cos(a), self.origin[1] + r * np.sin(a)], axis=1)


def as_occupancy(occupancy) -> np.ndarray:
    """``occupancy`` as a C-contiguous ``uint8 [H, W]`` array of occupancy codes (no copy when it is one)."""
    occ = occupancy
    if not (isinstance(occ, np.ndarray) and occ.dtype == np.uint8 and occ.flags.c_contiguous):
        occ = np.ascontiguousarray(occ)
        if occ.dtype == np.bool_:
            raise ValueError("occupancy must hold uint8 codes UNKNOWN=0 / FREE=1 / OCCUPIED=2, not booleans")
        occ = occ.astype(np.uint8, copy=False)
    if occ.ndim != 2 or occ.shape[0] == 0 or occ.shape[1] == 0:
        raise ValueError(f"occupancy must be a non-empty 2-D grid, got shape {occ.shape}")
    return occ


def check_pose(occupancy: np.ndarray, pose) -> tuple[float, float]:
    """Validate a continuous-pixel pose ``(u, v)``; return it as floats.

    Raises:
        PoseError: the pose is not finite, lies outside the grid, or lies in an OCCUPIED cell.
    """
    try:
        u, v = float(pose[0]), float(pose[1])
    except (TypeError, IndexError, ValueError) as e:
        raise PoseError(f"a pose is a pair (u, v) of continuous pixel coordinates, got {pose!r}") from e
    h, w = occupancy.shape
    if not (math.isfinite(u) and math.isfinite(v)):
        raise PoseError(f"pose (u={u}, v={v}) is not finite")
    if not (0.0 <= u < w and 0.0 <= v < h):
        raise PoseError(f"pose (u={u:g}, v={v:g}) lies outside the {h}x{w} map (0 <= u < {w}, 0 <= v < {h})")
    i, j = int(math.floor(v)), int(math.floor(u))
    if occupancy[i, j] == OCCUPIED:
        raise PoseError(f"pose (u={u:g}, v={v:g}) lies inside a wall (cell row {i}, col {j} is OCCUPIED)")
    return u, v


@dataclass(frozen=True, kw_only=True)
class Laser:
    """A 2-D laser scanner (paper: 360 degree field of view, 9 m range, 0.14 m/px).

    Args:
        beams: number of beams per scan.
        max_range: range in metres.
        fov: angular field of view in radians; beam ``k`` is at ``k * fov / beams``.
        noise_std: standard deviation of the Gaussian range noise in metres (0: exact).
        miss_prob: probability that a beam gives no return (0: every beam returns).
        resolution: metres per pixel of the grids it scans.
    """

    beams: int = 360
    max_range: float = 9.0
    fov: float = 2.0 * math.pi
    noise_std: float = 0.0
    resolution: float = DEFAULT_RESOLUTION
    miss_prob: float = 0.0
    _angles: np.ndarray = field(init=False, repr=False, compare=False)
    _cos: np.ndarray = field(init=False, repr=False, compare=False)
    _sin: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if int(self.beams) != self.beams or self.beams < 1:
            raise ValueError(f"beams must be a positive integer, got {self.beams}")
        if not (self.max_range > 0 and math.isfinite(self.max_range)):
            raise ValueError(f"max_range must be a positive number of metres, got {self.max_range}")
        if not (0 < self.fov <= 2.0 * math.pi + 1e-12):
            raise ValueError(f"fov must be in (0, 2*pi] radians, got {self.fov}")
        if not (self.noise_std >= 0 and math.isfinite(self.noise_std)):
            raise ValueError(f"noise_std must be a non-negative number of metres, got {self.noise_std}")
        if not (0.0 <= self.miss_prob < 1.0):
            raise ValueError(f"miss_prob must be a probability in [0, 1), got {self.miss_prob}")
        if not (self.resolution > 0 and math.isfinite(self.resolution)):
            raise ValueError(
                f"resolution must be a positive number of metres per pixel, got {self.resolution}"
            )
        object.__setattr__(self, "beams", int(self.beams))
        theta = [k * self.fov / self.beams for k in range(self.beams)]
        ang = np.array(theta, dtype=np.float32)
        ang.setflags(write=False)
        object.__setattr__(self, "_angles", ang)
        object.__setattr__(self, "_cos", np.array([math.cos(t) for t in theta], dtype=np.float64))
        object.__setattr__(self, "_sin", np.array([math.sin(t) for t in theta], dtype=np.float64))

    @property
    def range_px(self) -> float:
        """Range in pixels."""
        return self.max_range / self.resolution

    @property
    def angles(self) -> np.ndarray:
        return self._angles

    # --- scans --------------------------------------------------------------------------------------
    def scan(self, occupancy, pose, rng: np.random.Generator | None = None) -> Scan:
        """Ranges only. ``pose`` is ``(u, v)`` in continuous pixel coordinates (see module docstring)."""
        occ = as_occupancy(occupancy)
        return self._run(occ, pose, rng, _DUMMY, 0, 0, False)

    def scan_map(
        self,
        occupancy,
        pose,
        rng: np.random.Generator | None = None,
        size: int = CROP_SIZE,
        out: np.ndarray | None = None,
    ) -> tuple[Scan, np.ndarray]:
        """Scan and its robot-centred local map ``uint8 [size, size]``.

        The robot's cell ``(floor(v), floor(u))`` sits at ``(size//2, size//2)``; the map is axis-aligned
        and equals ``crop_centered(scan_world(...)[1], robot_cell, size)``. ``out`` (``uint8 [size, size]``,
        C-contiguous) is reused when given: it is cleared and returned.
        """
        occ = as_occupancy(occupancy)
        u, v = check_pose(occ, pose)
        local = _prepare_out(out, (size, size))
        half = size // 2
        oi = half - int(math.floor(v))
        oj = half - int(math.floor(u))
        return self._run(occ, (u, v), rng, local, oi, oj, True, checked=True), local

    def scan_world(
        self, occupancy, pose, rng: np.random.Generator | None = None, out: np.ndarray | None = None
    ) -> tuple[Scan, np.ndarray]:
        """Scan and its local map in the world frame: ``uint8`` of the shape of ``occupancy``."""
        occ = as_occupancy(occupancy)
        local = _prepare_out(out, occ.shape)
        return self._run(occ, pose, rng, local, 0, 0, True), local

    def _run(self, occ, pose, rng, out, oi, oj, mark, checked=False) -> Scan:
        u, v = (float(pose[0]), float(pose[1])) if checked else check_pose(occ, pose)
        n = self.beams
        if self.noise_std > 0:
            if rng is None:
                raise ValueError("a numpy.random.Generator (rng) is required when noise_std > 0")
            noise = rng.normal(0.0, self.noise_std / self.resolution, size=n)
            use_noise = True
        else:
            noise = _NO_NOISE
            use_noise = False
        cos_a, sin_a, keep = self._cos, self._sin, None
        if self.miss_prob > 0:
            if rng is None:
                raise ValueError("a numpy.random.Generator (rng) is required when miss_prob > 0")
            keep = rng.random(n) >= self.miss_prob
            cos_a, sin_a = cos_a[keep], sin_a[keep]
            noise = noise[keep] if use_noise else noise
            n = int(keep.sum())
        ranges = np.empty(n, dtype=np.float32)
        hits = np.empty(n, dtype=np.bool_)
        hit_rc = np.empty((n, 2), dtype=np.int32)
        scan_kernel(
            occ,
            u,
            v,
            cos_a,
            sin_a,
            self.max_range / self.resolution,
            self.resolution,
            float(self.max_range),
            noise,
            use_noise,
            out,
            oi,
            oj,
            mark,
            ranges,
            hits,
            hit_rc,
        )
        if keep is not None:  # the missed beams: no return
            ranges = _scatter(keep, ranges, float(self.max_range))
            hits, hit_rc = _scatter(keep, hits, False), _scatter(keep, hit_rc, -1)
        return Scan(ranges, hits, self._angles, (u, v), hit_rc, self.resolution)


_DUMMY = np.zeros((1, 1), dtype=np.uint8)
_NO_NOISE = np.zeros(0, dtype=np.float64)


def _scatter(keep: np.ndarray, values: np.ndarray, fill) -> np.ndarray:
    """``values`` of the kept beams in a full-length array, ``fill`` at the others."""
    out = np.full((keep.shape[0], *values.shape[1:]), fill, dtype=values.dtype)
    out[keep] = values
    return out


def _prepare_out(out, shape) -> np.ndarray:
    if out is None:
        return np.zeros(shape, dtype=np.uint8)
    if not (
        isinstance(out, np.ndarray)
        and out.dtype == np.uint8
        and out.shape == tuple(shape)
        and out.flags.c_contiguous
        and out.flags.writeable
    ):
        raise ValueError(f"out must be a writeable C-contiguous uint8 array of shape {tuple(shape)}")
    out.fill(0)
    return out
