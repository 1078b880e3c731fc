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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from boxmap.errors import PoseError
from boxmap.world.grid import CROP_SIZE, DEFAULT_RESOLUTION, OCCUPIED

CORNER_EPS: float = 1e-9
"""Two crossing parameters closer than this (in pixels along the ray) count as one exact corner crossing."""


# ------------------------------------------------------------------------------------------------------
# numba kernels
#
# A scan works on a window of the grid around the robot, ``rows [wr0, wr1) x cols [wc0, wc1)``, one cell
# wider than the range on every side and clipped to the grid plus a one-cell frame. The window is copied
# into a flat buffer in which the frame (outside the grid) holds the sentinel 3, so the inner loop needs no
# bounds check: a ray stops on a value >= 2 (OCCUPIED, or the grid's boundary) or at ``tmax``, always
# before it leaves the window. The free cells go into a flat buffer of the same layout (one linear index
# for both), which is then copied into the requested output frame.
# ------------------------------------------------------------------------------------------------------
@njit(cache=True, fastmath=False, nogil=True)
def _walk(win, lwin, stride, lin, u0, v0, i, j, dx, dy, tmax, mark):
    """Walk one ray from cell ``(i, j)`` (linear window index ``lin``) holding ``(u0, v0)``.

    Returns ``(t, hit, lin_hit, lin_hit2)`` with ``t`` in pixels (``tmax`` when nothing is hit). ``lin_hit2``
    is the second blocking side cell of a corner hit whose two side cells both block (else ``lin_hit``).
    With ``mark``, writes FREE into ``lwin`` at every cell entered (at ``t <= tmax``) before the hit; those
    cells are never OCCUPIED, and the caller writes OCCUPIED cells after all beams, so OCCUPIED wins.
    """
    eps = 1e-9
    if dx > 0.0:
        sx = 1
        tdx = 1.0 / dx
        tmx = (j + 1 - u0) * tdx
    elif dx < 0.0:
        sx = -1
        tdx = -1.0 / dx
        tmx = (u0 - j) * tdx
    else:
        sx = 0
        tdx = np.inf
        tmx = np.inf
    if dy > 0.0:
        sy = stride
        tdy = 1.0 / dy
        tmy = (i + 1 - v0) * tdy
    elif dy < 0.0:
        sy = -stride
        tdy = -1.0 / dy
        tmy = (v0 - i) * tdy
    else:
        sy = 0
        tdy = np.inf
        tmy = np.inf
    while True:
        if tmx < tmy - eps:
            t = tmx
            lin += sx
            tmx += tdx
        elif tmy < tmx - eps:
            t = tmy
            lin += sy
            tmy += tdy
        else:
            # exact corner: the ray touches the two side cells before entering the diagonal one
            t = tmx if tmx < tmy else tmy
            if t > tmax:
                return tmax, False, lin, lin
            xb = win[lin + sx] >= 2
            yb = win[lin + sy] >= 2
            if xb and yb:
                return t, True, lin + sx, lin + sy
            if xb:
                return t, True, lin + sx, lin + sx
            if yb:
                return t, True, lin + sy, lin + sy
            lin += sx + sy
            tmx += tdx
            tmy += tdy
        if t > tmax:
            return tmax, False, lin, lin
        if win[lin] >= 2:
            return t, True, lin, lin
        if mark:
            lwin[lin] = 1


@njit(cache=True, fastmath=False, nogil=True)
def _scan_kernel(
    occ,
    u0,
    v0,
    cos_a,
    sin_a,
    tmax,
    res,
    max_range,
    noise_px,
    use_noise,
    out,
    oi,
    oj,
    mark,
    ranges,
    hits,
    hit_rc,
):
    """All beams of one scan: fills ``ranges`` (metres), ``hits``, ``hit_rc`` and, if ``mark``, ``out``.

    ``out[i + oi, j + oj]`` receives grid cell ``(i, j)`` of the local map (``out`` must be zeroed).
    """
    n = cos_a.shape[0]
    H = occ.shape[0]
    W = occ.shape[1]
    i0 = int(math.floor(v0))
    j0 = int(math.floor(u0))
    half = int(math.ceil(tmax)) + 2
    wr0 = max(i0 - half, -1)
    wr1 = min(i0 + half + 1, H + 1)
    wc0 = max(j0 - half, -1)
    wc1 = min(j0 + half + 1, W + 1)
    stride = wc1 - wc0
    win = np.full((wr1 - wr0) * stride, 3, dtype=np.uint8)
    ga = max(wc0, 0)
    gb = min(wc1, W)
    for r in range(max(wr0, 0), min(wr1, H)):
        base = (r - wr0) * stride - wc0
        win[base + ga : base + gb] = occ[r, ga:gb]
    if mark:
        lwin = np.zeros_like(win)
    else:
        lwin = win[:0]
    lin0 = (i0 - wr0) * stride + (j0 - wc0)
    occ_lin = np.empty((n, 2), dtype=np.int64)  # cells to mark OCCUPIED once every beam marked its FREE cells
    for k in range(n):
        dx = cos_a[k]
        dy = sin_a[k]
        if not use_noise:
            t, hit, l1, l2 = _walk(win, lwin, stride, lin0, u0, v0, i0, j0, dx, dy, tmax, mark)
            occ_lin[k, 0] = l1
            occ_lin[k, 1] = l2
        else:
            t, hit, l1, l2 = _walk(win, lwin, stride, lin0, u0, v0, i0, j0, dx, dy, tmax, False)
            if hit:
                t = t + noise_px[k]
                if t < 0.0:
                    t = 0.0
                if t > tmax:
                    t = tmax
            if mark:
                _walk(win, lwin, stride, lin0, u0, v0, i0, j0, dx, dy, t, True)
                if hit and abs(noise_px[k]) < 0.5:
                    # an error under half a cell: the grid cannot tell, the wall cell stays the hit cell
                    occ_lin[k, 0] = l1
                    occ_lin[k, 1] = l2
                else:
                    ei = int(math.floor(v0 + t * dy))
                    ej = int(math.floor(u0 + t * dx))
                    e = -1
                    if ei >= wr0 and ei < wr1 and ej >= wc0 and ej < wc1:
                        e = (ei - wr0) * stride + (ej - wc0)
                    occ_lin[k, 0] = e
                    occ_lin[k, 1] = e
        r = t * res
        if r > max_range:
            r = max_range
        ranges[k] = r
        hits[k] = hit
        hit_rc[k, 0] = l1 // stride + wr0
        hit_rc[k, 1] = l1 % stride + wc0
    if not mark:
        return
    lwin[lin0] = 1
    for k in range(n):
        if hits[k]:
            for q in range(2):
                e = occ_lin[k, q]
                if e >= 0 and e != lin0 and win[e] != 3:  # the robot stands on its cell: never a wall
                    lwin[e] = 2
    # copy the window (inside the grid) into the output frame
    OH = out.shape[0]
    OW = out.shape[1]
    ca = max(max(wc0, 0), -oj)
    cb = min(min(wc1, W), OW - oj)
    if ca >= cb:
        return
    for r in range(max(max(wr0, 0), -oi), min(min(wr1, H), OH - oi)):
        base = (r - wr0) * stride - wc0
        out[r + oi, ca + oj : cb + oj] = lwin[base + ca : base + cb]


# ------------------------------------------------------------------------------------------------------
# Python API
# ------------------------------------------------------------------------------------------------------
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
        resolution: metres per pixel of the grids it scans.
    """

    beams: int = 360
    max_range: float = 9.0
    fov: float = 2.0 * math.pi
    noise_std: float = 0.0
    resolution: float = DEFAULT_RESOLUTION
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
        ranges = np.empty(n, dtype=np.float32)
        hits = np.empty(n, dtype=np.bool_)
        hit_rc = np.empty((n, 2), dtype=np.int32)
        _scan_kernel(
            occ,
            u,
            v,
            self._cos,
            self._sin,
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
        return Scan(ranges, hits, self._angles, (u, v), hit_rc, self.resolution)


_DUMMY = np.zeros((1, 1), dtype=np.uint8)
_NO_NOISE = np.zeros(0, dtype=np.float64)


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
