"""Tours over a distance matrix: exact Held-Karp dynamic programming and the greedy nearest-neighbour tour.

Node 0 is the start (the robot); the tour is an open path from it visiting every other node once (the
robot does not return). Infinite distances are replaced by ``BIG + finite part`` so a tour always exists
and disconnected nodes come last.
"""

from __future__ import annotations

import numpy as np

BIG = 1e6


def _finite(d: np.ndarray) -> np.ndarray:
    d = np.asarray(d, dtype=np.float64).copy()
    bad = ~np.isfinite(d)
    d[bad] = BIG
    return d


def tour_cost(d: np.ndarray, order) -> float:
    """Length of the open path ``0 -> order[0] -> order[1] ...`` on ``d``."""
    d = np.asarray(d, dtype=np.float64)
    path = [0, *[int(k) for k in order]]
    return float(sum(d[a, b] for a, b in zip(path, path[1:], strict=False)))


def greedy_tour(d: np.ndarray) -> tuple[list[int], float]:
    """Nearest-neighbour open tour from node 0: ``(order of nodes 1..n, cost)``."""
    dd = _finite(d)
    n = dd.shape[0]
    left = set(range(1, n))
    cur, order = 0, []
    while left:
        nxt = min(left, key=lambda k: (dd[cur, k], k))
        order.append(nxt)
        left.remove(nxt)
        cur = nxt
    return order, tour_cost(dd, order)


def held_karp(d: np.ndarray) -> tuple[list[int], float]:
    """Exact shortest open tour from node 0 through nodes ``1..n`` (``O(2^n n^2)``; fine up to n ~ 13)."""
    dd = _finite(d)
    n = dd.shape[0] - 1
    if n <= 0:
        return [], 0.0
    full = 1 << n
    dp = np.full((full, n), np.inf)
    parent = np.full((full, n), -1, dtype=np.int64)
    for j in range(n):
        dp[1 << j, j] = dd[0, j + 1]
    dm = dd[1:, 1:]
    bits = 1 << np.arange(n)
    for mask in range(1, full):
        row = dp[mask]
        if not np.isfinite(row).any():
            continue
        cand = row[:, None] + dm  # [from j, to k]
        bj = np.argmin(cand, axis=0)
        best = cand[bj, np.arange(n)]
        free = (mask & bits) == 0
        for k in np.flatnonzero(free):
            nm = mask | (1 << k)
            if best[k] < dp[nm, k]:
                dp[nm, k] = best[k]
                parent[nm, k] = bj[k]
    last = int(np.argmin(dp[full - 1]))
    cost = float(dp[full - 1, last])
    order, mask = [], full - 1
    while last >= 0:
        order.append(last + 1)
        prev = int(parent[mask, last])
        mask &= ~(1 << last)
        last = prev
    return order[::-1], cost


def best_tour(d: np.ndarray, max_exact: int = 12) -> tuple[list[int], float]:
    """Held-Karp up to ``max_exact`` nodes, else the nearest-neighbour tour."""
    if np.asarray(d).shape[0] - 1 <= max_exact:
        return held_karp(d)
    return greedy_tour(d)
