"""bench_sim: a fast smoke run (the real numbers are measured by hand, not in the test suite)."""

from __future__ import annotations

import numpy as np

from boxmap.benches.sim import bench_sim, random_free_poses
from boxmap.world.grid import FREE, OCCUPIED


def test_bench_sim_smoke():
    occ = np.full((40, 40), FREE, dtype=np.uint8)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = OCCUPIED
    occ[20, :30] = OCCUPIED
    res = bench_sim(occ, None, beams=36, max_range=3.0, seconds=0.05, n_poses=8)
    for key in ["scans_per_s", "rays_per_s", "beams", "range_px", "reference_scans_per_s", "speedup"]:
        assert key in res
    assert res["scans_per_s"] > 0 and res["reference_scans_per_s"] > 0 and res["beams"] == 36
    assert res["rays_per_s"] == res["scans_per_s"] * 36
    assert res["range_px"] == 3.0 / 0.14
    poses = random_free_poses(occ, 5, seed=3)
    np.testing.assert_array_equal(poses, random_free_poses(occ, 5, seed=3))
    assert np.all(occ[poses[:, 1].astype(int), poses[:, 0].astype(int)] != OCCUPIED)
    res2 = bench_sim(occ, poses, beams=8, seconds=0.02)
    assert res2["scans"] > 0
