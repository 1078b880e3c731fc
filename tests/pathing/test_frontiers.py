"""Frontier cells and segments, information gain and frontier rewards."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boxmap.pathing import (
    DEFAULT_SENSOR_RADIUS_PX,
    find_frontiers,
    frontier_cells,
    frontier_rewards,
    information_gain,
)
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN

HYP = settings(max_examples=40, deadline=None)


def random_occupancy(h, w, seed, p=(0.35, 0.45, 0.2)):
    rng = np.random.default_rng(seed)
    occ = rng.choice(np.array([UNKNOWN, FREE, OCCUPIED], dtype=np.uint8), size=(h, w), p=list(p))
    return occ, rng


def brute_frontier(occ):
    h, w = occ.shape
    out = np.zeros((h, w), dtype=bool)
    for r in range(h):
        for c in range(w):
            if occ[r, c] != FREE:
                continue
            for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                vr, vc = r + dr, c + dc
                if 0 <= vr < h and 0 <= vc < w and occ[vr, vc] == UNKNOWN:
                    out[r, c] = True
    return out


def room_map():
    """A known room (rows 1..8, cols 1..10) walled in, with three openings onto unknown space."""
    occ = np.full((10, 12), OCCUPIED, dtype=np.uint8)
    occ[1:9, 1:11] = FREE
    occ[0, 3:6] = UNKNOWN  # top opening: frontier (1, 3..5)
    occ[2:8, 11] = UNKNOWN  # right opening: frontier (2..7, 10)
    occ[9, 8] = UNKNOWN  # a one-cell hole at the bottom: frontier (8, 8)
    return occ


def test_hand_made_map_segments():
    occ = room_map()
    fc = frontier_cells(occ)
    expected = {(1, 3), (1, 4), (1, 5), (8, 8)} | {(r, 10) for r in range(2, 8)}
    assert set(map(tuple, np.argwhere(fc))) == expected
    assert not fc[1, 2]  # diagonal to an unknown cell only

    fr = find_frontiers(occ, min_size=3)
    assert [f.size for f in fr] == [3, 6]
    top, right = fr
    assert top.cells.tolist() == [[1, 3], [1, 4], [1, 5]]
    assert top.centroid == pytest.approx((1.0, 4.0)) and top.goal == (1, 4)
    assert right.cells.tolist() == [[r, 10] for r in range(2, 8)]
    assert right.centroid == pytest.approx((4.5, 10.0))
    assert right.goal == (4, 10)  # tie between rows 4 and 5: first in row-major order
    assert all(isinstance(v, int) for v in right.goal)
    assert right.cells.dtype == np.int64

    # min_size filter
    assert [f.size for f in find_frontiers(occ, min_size=1)] == [3, 6, 1]
    assert [f.size for f in find_frontiers(occ, min_size=4)] == [6]
    assert find_frontiers(occ, min_size=7) == []


def test_connectivity_4_vs_8():
    occ = np.full((5, 5), UNKNOWN, dtype=np.uint8)
    occ[1, 1] = FREE
    occ[2, 2] = FREE  # diagonal neighbours, both frontier cells
    assert [f.size for f in find_frontiers(occ, min_size=1, connectivity=8)] == [2]
    assert [f.size for f in find_frontiers(occ, min_size=1, connectivity=4)] == [1, 1]
    with pytest.raises(ValueError):
        find_frontiers(occ, connectivity=6)


def test_no_frontiers():
    assert find_frontiers(np.full((6, 6), FREE, dtype=np.uint8)) == []
    assert find_frontiers(np.full((6, 6), UNKNOWN, dtype=np.uint8)) == []
    assert not frontier_cells(np.full((6, 6), OCCUPIED, dtype=np.uint8)).any()


@HYP
@given(st.integers(1, 16), st.integers(1, 16), st.integers(0, 2**32 - 1), st.sampled_from([4, 8]))
def test_frontiers_match_brute_force(h, w, seed, connectivity):
    occ, _ = random_occupancy(h, w, seed)
    fc = frontier_cells(occ)
    np.testing.assert_array_equal(fc, brute_frontier(occ))
    # segments are the connected components of the frontier cells
    G = nx.Graph()
    cells = [tuple(map(int, rc)) for rc in np.argwhere(fc)]
    G.add_nodes_from(cells)
    steps = [(0, 1), (1, 0)] + ([(1, 1), (1, -1)] if connectivity == 8 else [])
    for r, c in cells:
        for dr, dc in steps:
            if (r + dr, c + dc) in G:
                G.add_edge((r, c), (r + dr, c + dc))
    comps = {frozenset(cc) for cc in nx.connected_components(G)}
    for min_size in (1, 3):
        fr = find_frontiers(occ, min_size=min_size, connectivity=connectivity)
        got = {frozenset(map(tuple, f.cells.tolist())) for f in fr}
        assert got == {cc for cc in comps if len(cc) >= min_size}
        for f in fr:
            assert f.size == len(f.cells)
            assert f.centroid == pytest.approx(tuple(f.cells.mean(axis=0)))
            assert f.goal in set(map(tuple, f.cells.tolist()))
            assert occ[f.goal] == FREE
            d = np.hypot(*(f.cells - np.asarray(f.centroid)).T)
            assert math.dist(f.goal, f.centroid) == pytest.approx(d.min())


def brute_gain(occ, p, r):
    h, w = occ.shape
    rr, cc = np.mgrid[0:h, 0:w]
    inside = (rr - p[0]) ** 2 + (cc - p[1]) ** 2 <= r * r
    return int((inside & (occ == UNKNOWN)).sum())


@HYP
@given(
    st.integers(1, 30),
    st.integers(1, 30),
    st.integers(0, 2**32 - 1),
    st.one_of(st.integers(0, 20).map(float), st.floats(0.0, 20.0)),
)
def test_information_gain_matches_brute_force(h, w, seed, radius):
    occ, rng = random_occupancy(h, w, seed)
    pts = np.stack([rng.integers(0, h, 12), rng.integers(0, w, 12)], axis=1)
    pts[0] = (0, 0)
    pts[1] = (h - 1, w - 1)
    got = information_gain(occ, pts, radius)
    assert got.dtype == np.int64 and got.shape == (12,)
    assert got.tolist() == [brute_gain(occ, p, radius) for p in pts]


def test_information_gain_default_radius_and_edge_cases():
    assert DEFAULT_SENSOR_RADIUS_PX == 64
    occ = np.full((200, 200), UNKNOWN, dtype=np.uint8)
    g = information_gain(occ, [(100, 100), (0, 0)])
    assert g[0] == brute_gain(occ, (100, 100), 64) and g[1] == brute_gain(occ, (0, 0), 64)
    assert information_gain(occ, np.zeros((0, 2), dtype=int)).shape == (0,)
    assert information_gain(occ, [(5, 5)], radius_px=0).tolist() == [1]
    assert information_gain(np.full((9, 9), FREE, dtype=np.uint8), [(4, 4)], 3).tolist() == [0]
    with pytest.raises(ValueError, match=r"\(200, 3\)"):
        information_gain(occ, [(200, 3)])
    with pytest.raises(ValueError):
        information_gain(occ, [(1, 1)], radius_px=-1)


def test_frontier_rewards():
    occ = room_map()
    fr = find_frontiers(occ)
    robot = (6, 2)
    lam = 0.5
    rewards = frontier_rewards(occ, fr, robot, lam=lam, radius_px=3)
    expected = [lam * brute_gain(occ, f.goal, 3) - math.dist(f.goal, robot) for f in fr]
    np.testing.assert_allclose(rewards, expected)
    assert frontier_rewards(occ, [], robot, lam=lam).shape == (0,)
