"""The numba core of :mod:`boxmap.pathing.astar`: A* / Dijkstra on a padded, flattened mask with an
array-based decrease-key binary heap, and a bucket-queue Dijkstra for the unit move lengths.

The mask is padded with a ring of False cells and flattened (row length ``Wp``), so neighbours need no
bounds checks; cells are linear indices into it. Moves, costs and the heuristic are those of
:mod:`boxmap.pathing.astar` (its module docstring).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

SQRT2: float = math.sqrt(2.0)

DR = np.array([-1, 1, 0, 0, -1, -1, 1, 1], dtype=np.int64)
"""Row offsets of the 8 moves: up, down, left, right, then up-left, up-right, down-left, down-right."""
DC = np.array([0, 0, -1, 1, -1, 1, -1, 1], dtype=np.int64)
"""Column offsets of the 8 moves."""
STEP = np.array([1.0, 1.0, 1.0, 1.0, SQRT2, SQRT2, SQRT2, SQRT2], dtype=np.float64)
"""Length of each move in pixels."""


# --- binary heap of (f, h, node), ordered by f then h ------------------------------------------------------
@nb.njit(cache=True, inline="always")
def _before(fa, ha, fb, hb):
    return fa < fb or (fa == fb and ha < hb)


@nb.njit(cache=True)
def _sift_up(hf, hh, hn, pos, i, f, h, node):
    while i > 0:
        p = (i - 1) >> 1
        if _before(f, h, hf[p], hh[p]):
            hf[i] = hf[p]
            hh[i] = hh[p]
            q = hn[p]
            hn[i] = q
            pos[q] = i
            i = p
        else:
            break
    hf[i] = f
    hh[i] = h
    hn[i] = node
    pos[node] = i


@nb.njit(cache=True)
def _sift_down(hf, hh, hn, pos, size, i, f, h, node):
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        right = child + 1
        if right < size and _before(hf[right], hh[right], hf[child], hh[child]):
            child = right
        if _before(hf[child], hh[child], f, h):
            hf[i] = hf[child]
            hh[i] = hh[child]
            q = hn[child]
            hn[i] = q
            pos[q] = i
            i = child
        else:
            break
    hf[i] = f
    hh[i] = h
    hn[i] = node
    pos[node] = i


# --- the search ----------------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def _octile(ar, ac, hscale):
    """Scaled octile distance of a cell offset ``(|dr|, |dc|)``."""
    return hscale * (max(ar, ac) + (SQRT2 - 1.0) * min(ar, ac))


@nb.njit(cache=True, inline="always")
def _may_step(fmask, v, k, ortho0, ortho1, ortho2, ortho3):
    """Move ``k`` into cell ``v`` is allowed: ``v`` traversable and, for a diagonal (``k >= 4``: up-left,
    up-right, down-left, down-right), both orthogonal neighbours too (no corner cutting)."""
    if not fmask[v]:
        return False
    if k < 4:
        return True
    vert = ortho0 if k < 6 else ortho1
    horz = ortho2 if (k == 4 or k == 6) else ortho3
    return vert and horz


@nb.njit(cache=True)
def search(fmask, Wp, s, goal, cost, use_cost, hscale, off_arr, dr_arr, dc_arr, step_arr):
    """A* on a padded flat mask from ``s`` to ``goal``; Dijkstra over the whole mask when ``goal < 0``.

    ``cost`` is the cost map padded the same way (unused unless ``use_cost``). Decrease-key binary heap
    ordered by ``f = g + h``, ties broken by smaller ``h``. Returns ``(g, parent, found)`` as flat padded
    arrays; ``fmask[s]`` must be True.

    Long because numba: the buffers, the heap pop and the relaxation of the 8 moves stay in this loop
    (helpers returning tuples such as the new heap size compile to measurably slower code).
    """
    n = fmask.shape[0]
    g = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    state = np.zeros(n, dtype=np.uint8)  # 0 new, 1 open, 2 closed
    pos = np.empty(n, dtype=np.int64)
    hf = np.empty(n, dtype=np.float64)
    hh = np.empty(n, dtype=np.float64)
    hn = np.empty(n, dtype=np.int64)
    has_goal = goal >= 0
    gr = goal // Wp
    gc = goal - gr * Wp
    g[s] = 0.0
    h0 = 0.0
    if has_goal:
        sr = s // Wp
        h0 = _octile(abs(sr - gr), abs(s - sr * Wp - gc), hscale)
    hf[0] = h0
    hh[0] = h0
    hn[0] = s
    pos[s] = 0
    state[s] = 1
    size = 1
    found = False
    while size > 0:
        u = hn[0]
        size -= 1
        if size > 0:
            _sift_down(hf, hh, hn, pos, size, 0, hf[size], hh[size], hn[size])
        state[u] = 2
        if u == goal:
            found = True
            break
        gu = g[u]
        ur = 0
        uc = 0
        if has_goal:
            ur = u // Wp
            uc = u - ur * Wp
        ortho0 = fmask[u + off_arr[0]]
        ortho1 = fmask[u + off_arr[1]]
        ortho2 = fmask[u + off_arr[2]]
        ortho3 = fmask[u + off_arr[3]]
        for k in range(8):
            v = u + off_arr[k]
            if not _may_step(fmask, v, k, ortho0, ortho1, ortho2, ortho3):
                continue
            st = state[v]
            if st == 2:
                continue
            if use_cost:
                w = step_arr[k] * 0.5 * (cost[u] + cost[v])
            else:
                w = step_arr[k]
            gv = gu + w
            if gv < g[v]:
                g[v] = gv
                parent[v] = u
                if st == 0:
                    hv = 0.0
                    if has_goal:
                        hv = _octile(abs(ur + dr_arr[k] - gr), abs(uc + dc_arr[k] - gc), hscale)
                    state[v] = 1
                    size += 1
                    _sift_up(hf, hh, hn, pos, size - 1, gv + hv, hv, v)
                else:
                    i = pos[v]
                    hv = hh[i]
                    _sift_up(hf, hh, hn, pos, i, gv + hv, hv, v)
    return g, parent, found


@nb.njit(cache=True)
def _push(buckets, sizes, b, v):
    """Append cell ``v`` to bucket ``b`` of ``buckets [3, cap]``, doubling the capacity when full."""
    if sizes[b] == buckets.shape[1]:
        grown = np.empty((3, 2 * buckets.shape[1]), dtype=np.int64)
        grown[:, : buckets.shape[1]] = buckets
        buckets = grown
    buckets[b, sizes[b]] = v
    sizes[b] += 1
    return buckets


@nb.njit(cache=True)
def unit_costs(fmask, Wp, s, off_arr, step_arr):
    """Dijkstra over the whole padded flat mask from ``s`` with the unit move lengths ``step_arr`` (1 and
    sqrt 2; ``fmask[s]`` True): ``g``, flat and padded, equal to :func:`search`'s with ``goal < 0``.

    A bucket queue instead of the heap (Dial's algorithm with buckets one pixel wide): every move is at
    least 1 long, so a cell whose cost lies in the lowest bucket ``[b, b + 1)`` cannot be improved by
    another cell of that bucket and is final when taken, in any order; a move is under 2 long, so three
    cyclic buckets hold every open cell. Each cost is the same minimum over the same sums as the heap's, so
    the result is identical, at O(1) per queue operation. Stale entries (a cell improved into an earlier
    bucket, or already final) are skipped.

    Long because numba: the buckets and the relaxation of the 8 moves stay in this loop, as in
    :func:`search`."""
    n = fmask.shape[0]
    g = np.full(n, np.inf)
    done = np.zeros(n, dtype=np.bool_)
    buckets = np.empty((3, 64 + n // 8), dtype=np.int64)
    sizes = np.zeros(3, dtype=np.int64)
    g[s] = 0.0
    buckets = _push(buckets, sizes, 0, s)
    b = 0
    idle = 0  # consecutive empty buckets: three end the search
    while idle < 3:
        i = b % 3
        if sizes[i] == 0:
            idle += 1
            b += 1
            continue
        idle = 0
        sizes[i] -= 1
        u = buckets[i, sizes[i]]
        if done[u] or int(math.floor(g[u])) != b:
            continue
        done[u] = True
        gu = g[u]
        ortho0 = fmask[u + off_arr[0]]
        ortho1 = fmask[u + off_arr[1]]
        ortho2 = fmask[u + off_arr[2]]
        ortho3 = fmask[u + off_arr[3]]
        for k in range(8):
            v = u + off_arr[k]
            if done[v] or not _may_step(fmask, v, k, ortho0, ortho1, ortho2, ortho3):
                continue
            gv = gu + step_arr[k]
            if gv < g[v]:
                g[v] = gv
                buckets = _push(buckets, sizes, int(math.floor(gv)) % 3, v)
    return g


@nb.njit(cache=True)
def _trace(parent, goal, Wp):
    """Cells ``int64 [N, 2]`` (unpadded ``(row, col)``) from the start to ``goal`` along ``parent``."""
    n = 0
    v = goal
    while v >= 0:
        n += 1
        v = parent[v]
    out = np.empty((n, 2), dtype=np.int64)
    v = goal
    i = n - 1
    while v >= 0:
        r = v // Wp
        out[i, 0] = r - 1
        out[i, 1] = v - r * Wp - 1
        i -= 1
        v = parent[v]
    return out


@nb.njit(cache=True)
def astar_core(fmask, Wp, s, goal, cost, use_cost, hscale, off_arr, dr_arr, dc_arr, step_arr):
    """:func:`search` to ``goal`` and its path: ``(cells, cost)``, or an empty path and ``inf``."""
    g, parent, found = search(fmask, Wp, s, goal, cost, use_cost, hscale, off_arr, dr_arr, dc_arr, step_arr)
    if not found:
        return np.empty((0, 2), dtype=np.int64), np.inf
    return _trace(parent, goal, Wp), g[goal]


def offsets(Wp: int) -> np.ndarray:
    """Linear offsets of the 8 moves in a flat padded mask of row length ``Wp``."""
    return (DR * Wp + DC).astype(np.int64)


def padded(mask: np.ndarray, cm: np.ndarray | None):
    """``(flat padded mask, Wp, flat padded cost map)``; the cost map is a dummy ``[1]`` without ``cm``."""
    H, W = mask.shape
    fm = np.zeros((H + 2, W + 2), dtype=np.bool_)
    fm[1:-1, 1:-1] = mask
    if cm is None:
        cost = np.ones(1, dtype=np.float64)
    else:
        cost = np.ones((H + 2, W + 2), dtype=np.float64)
        cost[1:-1, 1:-1] = cm
        cost = cost.ravel()
    return fm.ravel(), W + 2, cost
