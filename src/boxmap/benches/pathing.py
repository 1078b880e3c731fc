"""Timing of :func:`boxmap.pathing.astar` against scikit-image's ``MCP_Geometric`` (and networkx) on a maze.

Run ``python -m boxmap.bench pathing`` (or ``plan``) to print the result as JSON.

The map is an apartment-like recursive-division maze (walls 2 px thick, one door per wall), so the
shortest path between the two far cells snakes through most rooms. The query goes from one end of the
map's longest shortest path to the other (a double Dijkstra sweep).

``MCP_Geometric`` (costs 1 on free cells, ``np.inf`` on walls) charges ``sqrt(2) * mean`` of the two cells'
costs per diagonal move, which equals our unit costs, but it *does* cut corners (a diagonal move next to a
wall cell is allowed); our A* does not, so its path can be slightly longer. Both costs are reported.
"""

from __future__ import annotations

import time

import numpy as np

from boxmap.pathing.astar import (
    SQRT2,
    astar,
    astar_mask,
    dijkstra_costs,
    octile_distance,
    traversable_mask,
)
from boxmap.world.grid import FREE, OCCUPIED

MOVES: tuple[tuple[int, int, float], ...] = (
    (-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0),
    (-1, -1, SQRT2), (-1, 1, SQRT2), (1, -1, SQRT2), (1, 1, SQRT2),
)
"""The 8-connected moves ``(d_row, d_col, cost)`` of the networkx reference graph, straight ones first: the
moves and costs of :func:`~boxmap.pathing.astar.astar`, which never cuts a wall corner diagonally."""


def maze_map(
    size: int = 256, seed: int = 0, *, wall: int = 2, door: int = 6, min_room: int = 18
) -> np.ndarray:
    """Deterministic apartment-like maze: ``uint8 [size, size]`` with ``FREE`` rooms and ``OCCUPIED`` walls.

    Recursive division: every region larger than ``2 * min_room`` along a side is split by a wall with one
    ``door``-wide gap. ``door > wall`` keeps every room connected.
    """
    if door <= wall:
        raise ValueError("door must be wider than the wall thickness")
    rng = np.random.default_rng(seed)
    occ = np.full((size, size), FREE, dtype=np.uint8)
    occ[:wall, :] = OCCUPIED
    occ[-wall:, :] = OCCUPIED
    occ[:, :wall] = OCCUPIED
    occ[:, -wall:] = OCCUPIED
    stack = [(wall, size - wall, wall, size - wall)]
    while stack:
        r0, r1, c0, c1 = stack.pop()
        h, w = r1 - r0, c1 - c0
        can_h = h >= 2 * min_room + wall
        can_v = w >= 2 * min_room + wall
        if not (can_h or can_v):
            continue
        horizontal = can_h and (not can_v or h > w or (h == w and rng.random() < 0.5))
        if horizontal:
            y = int(rng.integers(r0 + min_room, r1 - min_room - wall + 1))
            occ[y : y + wall, c0:c1] = OCCUPIED
            x = int(rng.integers(c0, c1 - door + 1))
            occ[y : y + wall, x : x + door] = FREE
            stack.append((r0, y, c0, c1))
            stack.append((y + wall, r1, c0, c1))
        else:
            x = int(rng.integers(c0 + min_room, c1 - min_room - wall + 1))
            occ[r0:r1, x : x + wall] = OCCUPIED
            y = int(rng.integers(r0, r1 - door + 1))
            occ[y : y + door, x : x + wall] = FREE
            stack.append((r0, r1, c0, x))
            stack.append((r0, r1, x + wall, c1))
    return occ


def far_pair(mask: np.ndarray) -> tuple[tuple[int, int], tuple[int, int]]:
    """Two ends of a longest shortest path of ``mask`` (double Dijkstra sweep from its first free cell)."""
    first = np.argwhere(mask)[0]
    d = dijkstra_costs(mask, tuple(first))
    a = np.unravel_index(np.argmax(np.where(np.isfinite(d), d, -1.0)), d.shape)
    d = dijkstra_costs(mask, a)
    b = np.unravel_index(np.argmax(np.where(np.isfinite(d), d, -1.0)), d.shape)
    return (int(a[0]), int(a[1])), (int(b[0]), int(b[1]))


def _median_ms(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times))


def networkx_graph(mask: np.ndarray):
    """The 8-connected graph of ``mask``'s free cells (:data:`MOVES`; no diagonal past a wall corner)."""
    import networkx as nx  # deferred: networkx is only the benchmark's second reference

    H, W = mask.shape
    G = nx.Graph()
    for r, c in zip(*np.nonzero(mask), strict=True):
        G.add_node((int(r), int(c)))
        for k, (dr, dc, step) in enumerate(MOVES):
            vr, vc = r + dr, c + dc
            if not (0 <= vr < H and 0 <= vc < W) or not mask[vr, vc]:
                continue
            if k >= 4 and not (mask[vr, c] and mask[r, vc]):
                continue
            G.add_edge((int(r), int(c)), (int(vr), int(vc)), weight=float(step))
    return G


def _time_networkx(mask: np.ndarray, start, goal) -> tuple[float, float]:
    """``(milliseconds, path cost)`` of one networkx A* run (octile heuristic; graph build excluded)."""
    import networkx as nx  # deferred: networkx is only the benchmark's second reference

    G = networkx_graph(mask)
    t0 = time.perf_counter()
    nx_path = nx.astar_path(G, start, goal, heuristic=octile_distance, weight="weight")
    nx_ms = 1e3 * (time.perf_counter() - t0)
    return nx_ms, float(nx.path_weight(G, nx_path, weight="weight"))


def _mcp_query(mask: np.ndarray, start, goal):
    """A function running one ``MCP_Geometric`` query: ``() -> (path, cost)``."""
    from skimage.graph import MCP_Geometric  # deferred: scikit-image is only the benchmark's reference

    costs = np.where(mask, 1.0, np.inf)

    def run_mcp():
        m = MCP_Geometric(costs, fully_connected=True)
        cum, _ = m.find_costs(starts=[start], ends=[goal])
        return m.traceback(goal), float(cum[goal])

    return run_mcp


def heap_dijkstra_costs(mask: np.ndarray, start) -> np.ndarray:
    """The whole-map costs from ``start`` by the heap search (:func:`boxmap.pathing.search.search` with no
    goal): the reference the bucket queue of :func:`dijkstra_costs` is timed and tested against."""
    from boxmap.pathing.search import DC, DR, STEP, offsets, padded, search

    fm, Wp, cost = padded(mask, None)
    s = (start[0] + 1) * Wp + start[1] + 1
    g, _, _ = search(fm, Wp, s, -1, cost, False, 0.0, offsets(Wp), DR, DC, STEP)
    return g.reshape(mask.shape[0] + 2, Wp)[1:-1, 1:-1]


def _time_whole_map(mask: np.ndarray, start, repeats: int) -> tuple[float, float]:
    """Median milliseconds of the whole-map costs from ``start``: :func:`dijkstra_costs` (bucket queue) and
    :func:`heap_dijkstra_costs`; raises when the two differ."""
    if not np.array_equal(heap_dijkstra_costs(mask, start), dijkstra_costs(mask, start)):  # pragma: no cover
        raise RuntimeError("bucket-queue and heap costs differ")
    return (_median_ms(lambda: dijkstra_costs(mask, start), repeats),
            _median_ms(lambda: heap_dijkstra_costs(mask, start), repeats))


def bench_plan(size: int = 256, seed: int = 0, repeats: int = 20, include_networkx: bool = True) -> dict:
    """Median wall time of one far query: our :func:`astar` vs ``MCP_Geometric`` (and networkx A*).

    Returns a dict with ``astar_ms`` (full :func:`astar` call on the occupancy grid), ``astar_mask_ms`` (the
    core on a prepared mask), ``mcp_geometric_ms`` (construction + ``find_costs`` + ``traceback``),
    ``ratio_mcp_over_astar``, ``dijkstra_costs_ms`` (the whole-map costs from the start: the bucket queue of
    :func:`dijkstra_costs`) beside ``dijkstra_heap_ms`` (the same costs from the heap search) and their
    ratio, both path costs and steps, ``networkx_ms`` (one run, graph build excluded; ``None`` when
    skipped), the query and the map size.
    """
    occ = maze_map(size, seed)
    mask = traversable_mask(occ)
    start, goal = far_pair(mask)

    # warm-up (numba compile or cache load)
    path = astar(occ, start, goal)
    astar_mask(mask, start, goal)
    if path is None:  # pragma: no cover - the maze is connected by construction
        raise RuntimeError("benchmark maze is disconnected")
    run_mcp = _mcp_query(mask, start, goal)
    mcp_path, mcp_cost = run_mcp()

    astar_ms = _median_ms(lambda: astar(occ, start, goal), repeats)
    astar_mask_ms = _median_ms(lambda: astar_mask(mask, start, goal), repeats)
    mcp_ms = _median_ms(run_mcp, repeats)
    whole_ms, heap_ms = _time_whole_map(mask, start, repeats)
    nx_ms, nx_cost = _time_networkx(mask, start, goal) if include_networkx else (None, None)

    return {
        "size": int(size),
        "seed": int(seed),
        "repeats": int(repeats),
        "start": start,
        "goal": goal,
        "free_cells": int(mask.sum()),
        "astar_ms": astar_ms,
        "astar_mask_ms": astar_mask_ms,
        "mcp_geometric_ms": mcp_ms,
        "ratio_mcp_over_astar": mcp_ms / astar_ms,
        "dijkstra_costs_ms": whole_ms,
        "dijkstra_heap_ms": heap_ms,
        "ratio_heap_over_bucket": heap_ms / whole_ms,
        "path_cost_astar": float(path.cost),
        "path_cost_mcp": mcp_cost,
        "path_steps_astar": path.steps,
        "path_steps_mcp": len(mcp_path) - 1,
        "networkx_ms": nx_ms,
        "path_cost_networkx": nx_cost,
    }
