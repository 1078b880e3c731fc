"""Throughput of the laser: local-map scans per second on one thread, against the plain-Python reference."""

from __future__ import annotations

import time

import numpy as np

from boxmap.sim.laser import Laser, as_occupancy
from boxmap.sim.reference import reference_scan
from boxmap.world.grid import CROP_SIZE, DEFAULT_RESOLUTION, OCCUPIED, crop_centered


def random_free_poses(occupancy: np.ndarray, n: int, seed: int = 0) -> np.ndarray:
    """``float64 [n, 2]`` poses ``(u, v)`` at the centres of random non-OCCUPIED cells (fixed seed)."""
    free = np.argwhere(np.asarray(occupancy) != OCCUPIED)
    if len(free) == 0:
        raise ValueError("the grid has no free cell to put a pose on")
    rc = free[np.random.default_rng(seed).integers(0, len(free), size=n)]
    return np.stack([rc[:, 1] + 0.5, rc[:, 0] + 0.5], axis=1).astype(np.float64)


def bench_sim(
    occupancy,
    poses=None,
    beams: int = 360,
    max_range: float = 9.0,
    resolution: float = DEFAULT_RESOLUTION,
    seconds: float = 2.0,
    n_poses: int = 256,
    seed: int = 0,
    size: int = CROP_SIZE,
) -> dict:
    """Time :meth:`Laser.scan_map` (``size x size`` local map, noise-free) on one thread.

    Args:
        occupancy: ``uint8 [H, W]`` ground truth.
        poses: ``[N, 2]`` poses ``(u, v)`` in continuous pixel coordinates, or None for ``n_poses``
            random free cell centres drawn with ``seed``.
        seconds: wall time spent on the numba laser; the reference gets a quarter of it (at least 2 scans).

    Rates are per second of this process's CPU time (one thread: numba runs the kernel serially), so
    other load on a shared machine does not lower them; ``wall_scans_per_s`` is the wall-clock rate.

    Returns:
        ``scans_per_s``, ``rays_per_s`` (numba, public call including its Python overhead), ``beams``,
        ``range_px``, ``reference_scans_per_s``, ``speedup`` (numba / reference, same poses),
        ``wall_scans_per_s``, ``scans``, ``reference_scans``, ``mean_range_px`` and ``hit_fraction``
        of the timed scans.
    """
    occ = as_occupancy(occupancy)
    laser = Laser(beams=beams, max_range=max_range, resolution=resolution)
    poses = random_free_poses(occ, n_poses, seed) if poses is None else np.asarray(poses, dtype=np.float64)
    pose_list = [(float(u), float(v)) for u, v in poses.reshape(-1, 2)]
    if not pose_list:
        raise ValueError("no poses to time")
    for p in pose_list:  # compile (or load the cache) and validate every pose outside the timed loop
        laser.scan(occ, p)
    ours = _time_laser(laser, occ, pose_list, seconds, size)
    m, ref_per_s = _time_reference(occ, pose_list, beams, max_range, resolution, seconds / 4.0, size)
    n, n_stats = ours["scans"], min(ours["scans"], len(pose_list))
    return {
        "scans_per_s": ours["scans_per_s"],
        "rays_per_s": ours["scans_per_s"] * beams,
        "beams": beams,
        "range_px": max_range / resolution,
        "reference_scans_per_s": ref_per_s,
        "speedup": ours["scans_per_s"] / ref_per_s,
        "wall_scans_per_s": n / ours["wall"],
        "scans": n,
        "reference_scans": m,
        "mean_range_px": ours["range_sum"] / n_stats / resolution,
        "hit_fraction": ours["hit_sum"] / (n_stats * beams),
    }


def _time_laser(laser: Laser, occ: np.ndarray, pose_list: list, seconds: float, size: int) -> dict:
    """Whole passes of :meth:`Laser.scan_map` over the poses for ``seconds``: ``scans``, ``scans_per_s``
    (per CPU second), ``wall`` seconds, and the range sum and hit count of the first pass."""
    n = 0
    range_sum = 0.0
    hit_sum = 0
    t0 = time.perf_counter()
    c0 = time.process_time()
    deadline = t0 + seconds
    while True:
        for p in pose_list:
            s, _ = laser.scan_map(occ, p, size=size)
            n += 1
            if n <= len(pose_list):
                range_sum += float(s.ranges.mean())
                hit_sum += int(s.hits.sum())
        if time.perf_counter() >= deadline:
            break
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    return {"scans": n, "scans_per_s": n / cpu, "wall": wall, "range_sum": range_sum, "hit_sum": hit_sum}


def _time_reference(occ, pose_list, beams, max_range, resolution, seconds: float, size: int):
    """``(scans, scans per CPU second)`` of the plain-Python reference (map and crop), at least 2 scans."""
    m = 0
    t0 = time.perf_counter()
    c0 = time.process_time()
    ref_deadline = t0 + seconds
    while True:
        p = pose_list[m % len(pose_list)]
        _, world = reference_scan(occ, p, beams, max_range, resolution, return_map=True)
        crop_centered(world, (int(p[1]), int(p[0])), size)
        m += 1
        if m >= 2 and time.perf_counter() >= ref_deadline:
            break
    return m, m / (time.process_time() - c0)
