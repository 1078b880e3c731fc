"""The numba kernels of :class:`boxmap.sim.laser.Laser`: exact grid traversal of one ray (Amanatides & Woo)
and all beams of one scan. Ray semantics: :mod:`boxmap.sim.laser`.

A scan works on a window of the grid around the robot, ``rows [wr0, wr1) x cols [wc0, wc1)``, one cell
wider than the range on every side and clipped to the grid plus a one-cell frame. The window is copied
into a flat buffer in which the frame (outside the grid) holds the sentinel 3, so the inner loop needs no
bounds check: a ray stops on a value >= 2 (OCCUPIED, or the grid's boundary) or at ``tmax``, always
before it leaves the window. The free cells go into a flat buffer of the same layout (one linear index
for both), which is then copied into the requested output frame.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False, nogil=True, inline="always")
def _axis(d, cell, p0, step):
    """Traversal along one axis of direction component ``d``: ``(step, t per cell, t to the first line)``."""
    if d > 0.0:
        td = 1.0 / d
        return step, td, (cell + 1 - p0) * td
    if d < 0.0:
        td = -1.0 / d
        return -step, td, (p0 - cell) * td
    return 0, np.inf, np.inf


@njit(cache=True, fastmath=False, nogil=True)
def _walk(win, lwin, stride, lin, u0, v0, i, j, dx, dy, tmax, mark):
    """Walk one ray from cell ``(i, j)`` (linear window index ``lin``) holding ``(u0, v0)``.

    Returns ``(t, hit, lin_hit, lin_hit2)`` with ``t`` in pixels (``tmax`` when nothing is hit). ``lin_hit2``
    is the second blocking side cell of a corner hit whose two side cells both block (else ``lin_hit``).
    With ``mark``, writes FREE into ``lwin`` at every cell entered (at ``t <= tmax``) before the hit; those
    cells are never OCCUPIED, and the caller writes OCCUPIED cells after all beams, so OCCUPIED wins.
    """
    eps = 1e-9
    sx, tdx, tmx = _axis(dx, j, u0, 1)
    sy, tdy, tmy = _axis(dy, i, v0, stride)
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
def _window(occ, i0, j0, half):
    """The flat window around cell ``(i0, j0)`` (frame cells = 3) and its bounds ``wr0, wr1, wc0, wc1``."""
    H = occ.shape[0]
    W = occ.shape[1]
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
    return win, wr0, wr1, wc0, wc1


@njit(cache=True, fastmath=False, nogil=True)
def _noisy_beam(win, lwin, stride, lin0, u0, v0, i0, j0, dx, dy, tmax, noise, mark, wr0, wr1, wc0, wc1):
    """One beam with range noise ``noise`` (pixels): ``(t, hit, lin_hit, lin_hit2, occ1, occ2)``, the
    noisy range, the true hit cells, and the window cells to mark OCCUPIED (``-1``: none)."""
    t, hit, l1, l2 = _walk(win, lwin, stride, lin0, u0, v0, i0, j0, dx, dy, tmax, False)
    if hit:
        t = t + noise
        if t < 0.0:
            t = 0.0
        if t > tmax:
            t = tmax
    e1 = l1
    e2 = l2
    if mark:
        _walk(win, lwin, stride, lin0, u0, v0, i0, j0, dx, dy, t, True)
        # an error under half a cell: the grid cannot tell, the wall cell stays the hit cell
        if not (hit and abs(noise) < 0.5):
            ei = int(math.floor(v0 + t * dy))
            ej = int(math.floor(u0 + t * dx))
            e1 = -1
            if ei >= wr0 and ei < wr1 and ej >= wc0 and ej < wc1:
                e1 = (ei - wr0) * stride + (ej - wc0)
            e2 = e1
    return t, hit, l1, l2, e1, e2


@njit(cache=True, fastmath=False, nogil=True)
def _mark_hits(lwin, win, occ_lin, hits, lin0):
    """The robot's cell FREE, then every hit beam's OCCUPIED cells inside the grid (never the robot's)."""
    lwin[lin0] = 1
    for k in range(hits.shape[0]):
        if hits[k]:
            for q in range(2):
                e = occ_lin[k, q]
                if e >= 0 and e != lin0 and win[e] != 3:  # the robot stands on its cell: never a wall
                    lwin[e] = 2


@njit(cache=True, fastmath=False, nogil=True)
def _copy_out(lwin, out, oi, oj, wr0, wr1, wc0, wc1, H, W):
    """Copy the window (inside the grid) into ``out``, grid cell ``(i, j)`` at ``(i + oi, j + oj)``."""
    stride = wc1 - wc0
    ca = max(max(wc0, 0), -oj)
    cb = min(min(wc1, W), out.shape[1] - oj)
    if ca >= cb:
        return
    for r in range(max(max(wr0, 0), -oi), min(min(wr1, H), out.shape[0] - oi)):
        base = (r - wr0) * stride - wc0
        out[r + oi, ca + oj : cb + oj] = lwin[base + ca : base + cb]


@njit(cache=True, fastmath=False, nogil=True)
def scan_kernel(
    occ, u0, v0, cos_a, sin_a, tmax, res, max_range, noise_px, use_noise, out, oi, oj, mark,
    ranges, hits, hit_rc,
):
    """All beams of one scan: fills ``ranges`` (metres), ``hits``, ``hit_rc`` and, if ``mark``, ``out``.

    ``out[i + oi, j + oj]`` receives grid cell ``(i, j)`` of the local map (``out`` must be zeroed).
    """
    n = cos_a.shape[0]
    i0 = int(math.floor(v0))
    j0 = int(math.floor(u0))
    win, wr0, wr1, wc0, wc1 = _window(occ, i0, j0, int(math.ceil(tmax)) + 2)
    stride = wc1 - wc0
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
            t, hit, l1, l2, e1, e2 = _noisy_beam(
                win, lwin, stride, lin0, u0, v0, i0, j0, dx, dy, tmax, noise_px[k], mark, wr0, wr1, wc0, wc1
            )
            occ_lin[k, 0] = e1
            occ_lin[k, 1] = e2
        r = t * res
        if r > max_range:
            r = max_range
        ranges[k] = r
        hits[k] = hit
        hit_rc[k, 0] = l1 // stride + wr0
        hit_rc[k, 1] = l1 % stride + wc0
    if mark:
        _mark_hits(lwin, win, occ_lin, hits, lin0)
        _copy_out(lwin, out, oi, oj, wr0, wr1, wc0, wc1, occ.shape[0], occ.shape[1])
