"""A*, Dijkstra and inflation on occupancy grids, checked against networkx on small random grids."""

from __future__ import annotations

import math
import subprocess
import sys

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boxmap.benches.pathing import bench_plan, heap_dijkstra_costs, maze_map
from boxmap.pathing import (
    Path,
    astar,
    astar_mask,
    dijkstra_costs,
    disk_kernel,
    inflate,
    octile_distance,
    traversable_mask,
)
from boxmap.pathing.search import _push
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN

SQ2 = math.sqrt(2.0)
HYP = settings(max_examples=40, deadline=None)


# --- reference ------------------------------------------------------------------------------------------
def nx_graph(mask: np.ndarray, cost_map: np.ndarray | None = None) -> nx.Graph:
    """8-connected graph of the True cells, diagonal only if both orthogonal neighbours are True."""
    H, W = mask.shape
    G = nx.Graph()
    for r in range(H):
        for c in range(W):
            if not mask[r, c]:
                continue
            G.add_node((r, c))
            for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
                vr, vc = r + dr, c + dc
                if not (0 <= vr < H and 0 <= vc < W) or not mask[vr, vc]:
                    continue
                diag = dr != 0 and dc != 0
                if diag and not (mask[vr, c] and mask[r, vc]):
                    continue
                length = SQ2 if diag else 1.0
                w = length if cost_map is None else length * 0.5 * (cost_map[r, c] + cost_map[vr, vc])
                G.add_edge((r, c), (vr, vc), weight=w)
    return G


def check_path(path: Path, mask: np.ndarray, start, goal, cost_map=None) -> None:
    cells = path.cells
    assert cells.dtype == np.int64 and cells.ndim == 2 and cells.shape[1] == 2
    assert path.steps == len(cells) - 1
    assert tuple(cells[0]) == tuple(start) and tuple(cells[-1]) == tuple(goal)
    assert mask[cells[:, 0], cells[:, 1]].all()
    total = 0.0
    for a, b in zip(cells[:-1], cells[1:], strict=True):
        d = np.abs(b - a)
        assert d.max() == 1, "path must be 8-connected without repeats"
        if d.sum() == 2:  # diagonal: no corner cutting
            assert mask[b[0], a[1]] and mask[a[0], b[1]]
        length = SQ2 if d.sum() == 2 else 1.0
        total += length if cost_map is None else length * 0.5 * (cost_map[tuple(a)] + cost_map[tuple(b)])
    assert path.cost == pytest.approx(total, abs=1e-9)


grids = st.tuples(st.integers(1, 9), st.integers(1, 9), st.integers(0, 2**32 - 1), st.floats(0.0, 0.55))


def random_mask(h, w, seed, p):
    rng = np.random.default_rng(seed)
    return rng.random((h, w)) >= p, rng


def random_cell(rng, shape):
    return int(rng.integers(shape[0])), int(rng.integers(shape[1]))


# --- optimality ------------------------------------------------------------------------------------------
@HYP
@given(grids)
def test_astar_mask_matches_networkx(g):
    mask, rng = random_mask(*g)
    s, t = random_cell(rng, mask.shape), random_cell(rng, mask.shape)
    if rng.random() < 0.5:  # make the endpoints traversable most of the time
        mask[s] = mask[t] = True
    path = astar_mask(mask, s, t)
    if not (mask[s] and mask[t]):
        assert path is None
        return
    G = nx_graph(mask)
    if not nx.has_path(G, s, t):
        assert path is None
        return
    assert path is not None
    check_path(path, mask, s, t)
    assert path.cost == pytest.approx(nx.dijkstra_path_length(G, s, t), abs=1e-9)
    assert path.length == pytest.approx(path.cost, abs=1e-9)
    # the octile heuristic never overestimates
    assert octile_distance(s, t) <= path.cost + 1e-12


@HYP
@given(grids)
def test_astar_cost_map_matches_networkx(g):
    mask, rng = random_mask(*g)
    s, t = random_cell(rng, mask.shape), random_cell(rng, mask.shape)
    mask[s] = mask[t] = True
    cost_map = rng.uniform(0.5, 4.0, mask.shape)
    path = astar_mask(mask, s, t, cost_map=cost_map)
    G = nx_graph(mask, cost_map)
    if not nx.has_path(G, s, t):
        assert path is None
        return
    check_path(path, mask, s, t, cost_map)
    assert path.cost == pytest.approx(nx.dijkstra_path_length(G, s, t), abs=1e-9)


def test_cost_map_inf_blocks():
    mask = np.ones((3, 5), dtype=bool)
    cost_map = np.ones((3, 5))
    cost_map[:, 2] = np.inf
    assert astar_mask(mask, (1, 0), (1, 4), cost_map=cost_map) is None
    cost_map[0, 2] = 1.0
    path = astar_mask(mask, (1, 0), (1, 4), cost_map=cost_map)
    assert path is not None and (0, 2) in map(tuple, path.cells)
    with pytest.raises(ValueError, match="> 0"):
        astar_mask(mask, (1, 0), (1, 4), cost_map=np.zeros((3, 5)))
    with pytest.raises(ValueError, match="shape"):
        astar_mask(mask, (1, 0), (1, 4), cost_map=np.ones((2, 5)))


@HYP
@given(grids)
def test_dijkstra_costs_match_networkx(g):
    mask, rng = random_mask(*g)
    s = random_cell(rng, mask.shape)
    mask[s] = True
    costs = dijkstra_costs(mask, s)
    assert costs.shape == mask.shape
    ref = nx.single_source_dijkstra_path_length(nx_graph(mask), s)
    expected = np.full(mask.shape, np.inf)
    for (r, c), d in ref.items():
        expected[r, c] = d
    np.testing.assert_allclose(costs, expected, atol=1e-9)
    np.testing.assert_array_equal(costs, heap_dijkstra_costs(mask, s))  # the heap's costs, bit for bit
    # the goal cost of A* is the Dijkstra cost
    t = random_cell(rng, mask.shape)
    path = astar_mask(mask, s, t)
    assert (path is None) == (not np.isfinite(costs[t]))
    if path is not None:
        assert path.cost == pytest.approx(costs[t], abs=1e-9)


def test_dijkstra_bucket_queue_on_large_mazes_and_open_space():
    """Long paths (costs in the hundreds: many bucket cycles, the buffers grown) on the benchmark maze and
    an open square, where most cells are reached by several equal-cost moves."""
    for mask, s in ((maze_map(256, seed=1) == FREE, None), (np.ones((300, 300), bool), (150, 7))):
        s = s or tuple(np.argwhere(mask)[0])
        costs = dijkstra_costs(mask, s)
        assert np.isfinite(costs).sum() > 0.5 * mask.sum() and np.nanmax(costs[np.isfinite(costs)]) > 100
        np.testing.assert_array_equal(costs, heap_dijkstra_costs(mask, s))


def test_bucket_push_grows_the_buffer_and_keeps_every_entry():
    buckets, sizes = np.empty((3, 2), dtype=np.int64), np.zeros(3, dtype=np.int64)
    for v in range(7):
        buckets = _push(buckets, sizes, v % 2, v)
    assert buckets.shape[1] >= 4 and list(sizes) == [4, 3, 0]
    assert list(buckets[0, :4]) == [0, 2, 4, 6] and list(buckets[1, :3]) == [1, 3, 5]


def test_dijkstra_blocked_start_gives_inf():
    mask = np.ones((4, 4), dtype=bool)
    mask[0, 0] = False
    assert np.isinf(dijkstra_costs(mask, (0, 0))).all()


# --- heuristic -------------------------------------------------------------------------------------------
def test_octile_is_exact_on_empty_grid_and_consistent():
    mask = np.ones((13, 17), dtype=bool)
    for s in [(0, 0), (6, 8), (12, 3)]:
        costs = dijkstra_costs(mask, s)
        for r in range(13):
            for c in range(17):
                assert costs[r, c] == pytest.approx(octile_distance(s, (r, c)), abs=1e-9)
    rng = np.random.default_rng(3)
    for _ in range(200):
        a = rng.integers(-50, 50, 2)
        t = rng.integers(-50, 50, 2)
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                b = a + (dr, dc)
                step = math.hypot(dr, dc)
                assert octile_distance(a, t) <= step + octile_distance(b, t) + 1e-12


def test_no_corner_cutting():
    mask = np.array([[1, 0], [0, 1]], dtype=bool)
    assert astar_mask(mask, (0, 0), (1, 1)) is None
    mask = np.array([[1, 1], [0, 1]], dtype=bool)
    path = astar_mask(mask, (0, 0), (1, 1))
    assert path.steps == 2 and path.cost == pytest.approx(2.0)
    path = astar_mask(np.ones((2, 2), dtype=bool), (0, 0), (1, 1))
    assert path.steps == 1 and path.cost == pytest.approx(SQ2)


def test_start_equals_goal():
    path = astar_mask(np.ones((3, 3), dtype=bool), (1, 1), (1, 1))
    assert path.steps == 0 and path.cost == 0.0 and path.cells.tolist() == [[1, 1]]


# --- occupancy rules -------------------------------------------------------------------------------------
@HYP
@given(grids, st.booleans())
def test_astar_occupancy_unknown_rules(g, unknown_ok):
    h, w, seed, _ = g
    rng = np.random.default_rng(seed)
    occ = rng.choice(np.array([UNKNOWN, FREE, OCCUPIED], dtype=np.uint8), size=(h, w), p=[0.2, 0.6, 0.2])
    s, t = random_cell(rng, occ.shape), random_cell(rng, occ.shape)
    path = astar(occ, s, t, unknown_traversable=unknown_ok)
    if occ[s] == OCCUPIED or occ[t] == OCCUPIED:
        assert path is None
        return
    mask = (occ == FREE) | ((occ == UNKNOWN) if unknown_ok else False)
    mask[s] = True  # the start cell is always allowed unless occupied
    ref = astar_mask(mask, s, t)
    assert (path is None) == (ref is None)
    if path is not None:
        check_path(path, mask, s, t)
        assert path.cost == pytest.approx(ref.cost, abs=1e-9)
        assert not (occ[path.cells[:, 0], path.cells[:, 1]] == OCCUPIED).any()
        if not unknown_ok:
            assert not (occ[path.cells[1:, 0], path.cells[1:, 1]] == UNKNOWN).any()


def test_unknown_traversable_changes_reachability():
    occ = np.full((5, 9), FREE, dtype=np.uint8)
    occ[:, 4] = UNKNOWN
    assert astar(occ, (2, 0), (2, 8)) is None
    path = astar(occ, (2, 0), (2, 8), unknown_traversable=True)
    assert path is not None and path.cost == pytest.approx(8.0)
    occ[:, 4] = OCCUPIED
    assert astar(occ, (2, 0), (2, 8), unknown_traversable=True) is None
    # an unknown goal is unreachable unless unknown is traversable
    occ[:, 4] = FREE
    occ[2, 8] = UNKNOWN
    assert astar(occ, (2, 0), (2, 8)) is None
    assert astar(occ, (2, 0), (2, 8), unknown_traversable=True) is not None


def test_occupied_endpoints_give_none_and_outside_raises():
    occ = np.full((4, 4), FREE, dtype=np.uint8)
    occ[0, 0] = OCCUPIED
    assert astar(occ, (0, 0), (3, 3)) is None
    assert astar(occ, (3, 3), (0, 0)) is None
    with pytest.raises(ValueError, match=r"\(4, 1\)"):
        astar(occ, (4, 1), (3, 3))
    with pytest.raises(ValueError, match=r"goal cell \(-1, 0\)"):
        astar(occ, (3, 3), (-1, 0))
    with pytest.raises(ValueError, match=r"\(0, 9\)"):
        astar_mask(occ == FREE, (1, 1), (0, 9))
    with pytest.raises(ValueError):
        astar(np.zeros(5, dtype=np.uint8), (0, 0), (0, 1))
    with pytest.raises(ValueError):
        astar(np.full((3, 3), 7, dtype=np.uint8), (0, 0), (0, 1))


# --- inflation -------------------------------------------------------------------------------------------
@HYP
@given(st.integers(3, 14), st.integers(3, 14), st.integers(0, 2**32 - 1), st.floats(0.0, 4.0))
def test_inflate_matches_brute_force(h, w, seed, r):
    rng = np.random.default_rng(seed)
    occ = np.where(rng.random((h, w)) < 0.1, OCCUPIED, FREE).astype(np.uint8)
    got = inflate(occ, r)
    occ_cells = np.argwhere(occ == OCCUPIED)
    expected = np.zeros((h, w), dtype=bool)
    for i in range(h):
        for j in range(w):
            if len(occ_cells):
                expected[i, j] = (((occ_cells - (i, j)) ** 2).sum(axis=1) <= r * r).any()
    np.testing.assert_array_equal(got, expected)
    assert disk_kernel(r).sum() == sum(
        1 for a in range(-5, 6) for b in range(-5, 6) if a * a + b * b <= r * r
    )


def test_inflation_blocks_near_walls_but_start_and_goal_allowed():
    occ = np.full((20, 30), FREE, dtype=np.uint8)
    occ[:, 15] = OCCUPIED
    occ[8:12, 15] = FREE  # a 4-cell door
    # without inflation the door is used
    assert astar(occ, (10, 2), (10, 28)) is not None
    # radius 2 closes a 4-cell door (a cell must be > 2 px from both jambs)
    assert astar(occ, (10, 2), (10, 28), inflation_px=2) is None
    # radius 1 leaves the two middle cells
    path = astar(occ, (10, 2), (10, 28), inflation_px=1)
    assert path is not None
    mask = traversable_mask(occ, inflation_px=1)
    assert mask[path.cells[:, 0], path.cells[:, 1]].all()
    assert not mask[7, 14] and not mask[3, 14] and mask[3, 13]

    # a robot standing next to a wall can leave, and a goal next to a wall can be reached
    occ2 = np.full((20, 20), FREE, dtype=np.uint8)
    occ2[:, 0] = OCCUPIED
    start, goal = (5, 1), (15, 1)
    infl = inflate(occ2, 3)
    assert infl[start] and infl[goal]
    path = astar(occ2, start, goal, inflation_px=3)
    assert path is not None
    check_path(path, traversable_mask(occ2, inflation_px=3, release_rc=[start, goal]), start, goal)
    # away from the start and goal the path keeps its clearance
    far = [(r, c) for r, c in path.cells if math.dist((r, c), start) > 3 and math.dist((r, c), goal) > 3]
    assert far and all(not infl[r, c] for r, c in far)
    # path cost is at least the direct distance and longer than without inflation
    plain = astar(occ2, start, goal)
    assert path.cost > plain.cost


def test_traversable_mask_release_only_frees_inflated_cells():
    occ = np.full((9, 9), FREE, dtype=np.uint8)
    occ[4, 4] = OCCUPIED
    occ[0, 0] = UNKNOWN
    m = traversable_mask(occ, inflation_px=2)
    assert not m[4, 4] and not m[4, 6] and m[4, 7] and not m[0, 0]
    m2 = traversable_mask(occ, inflation_px=2, release_rc=[(4, 5)])
    assert not m2[4, 4] and m2[4, 6] and m2[4, 5] and not m2[0, 0]
    with pytest.raises(ValueError):
        traversable_mask(occ, inflation_px=-1)


# --- agreement with scikit-image and the benchmark -------------------------------------------------------
def test_agrees_with_mcp_geometric_on_open_grid():
    from skimage.graph import MCP_Geometric

    rng = np.random.default_rng(0)
    mask = np.ones((40, 50), dtype=bool)
    for _ in range(5):
        s, t = random_cell(rng, mask.shape), random_cell(rng, mask.shape)
        cum, _ = MCP_Geometric(np.ones(mask.shape), fully_connected=True).find_costs([s], [t])
        assert astar_mask(mask, s, t).cost == pytest.approx(cum[t], abs=1e-9)


def test_bench_plan_smoke():

    occ = maze_map(64, seed=1)
    assert occ.dtype == np.uint8 and set(np.unique(occ)) <= {FREE, OCCUPIED}
    np.testing.assert_array_equal(occ, maze_map(64, seed=1))
    out = bench_plan(size=64, seed=1, repeats=2, include_networkx=True)
    for key in ("astar_ms", "mcp_geometric_ms", "ratio_mcp_over_astar", "path_cost_astar", "path_cost_mcp"):
        assert np.isfinite(out[key])
    assert out["size"] == 64
    assert out["path_cost_astar"] == pytest.approx(out["path_cost_networkx"], abs=1e-9)
    # MCP cuts corners, so it can only be cheaper
    assert out["path_cost_mcp"] <= out["path_cost_astar"] + 1e-9


def test_plan_does_not_import_torch():
    code = "import sys, boxmap.pathing, boxmap.benches.pathing; sys.exit(int('torch' in sys.modules))"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
