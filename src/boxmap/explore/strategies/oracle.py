"""Oracle: the shortest measurement tour given the ground-truth room graph, a lower bound for room visits.

The oracle knows the plan (:class:`~boxmap.world.raster.Raster`): its rooms, doors and free space. A room
counts as visited once a measurement is taken inside it (the room of the start cell is visited by the first
measurement), as for BoxMap. Candidate measurement cells of a room are, for each of its doors, the room
cell nearest to the door centre (the cheapest place to be "inside" when entering by that door), plus the
room cell nearest to the room's centre; only cells reachable from the start with the robot's inflation
count. The tour is the exact shortest open path from the start that takes one candidate of every room
(a generalised TSP solved by dynamic programming over (visited rooms, last candidate); greedy
nearest-neighbour beyond ``max_exact`` rooms), with shortest-path lengths on the ground-truth grid.
The robot follows A* paths on the ground-truth grid (``Decision.path``), not on its partial map: nothing a
real explorer could do is shorter, which makes it a lower bound for the room-visiting strategies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from boxmap.explore.episode import Decision, EpisodeState
from boxmap.mapping.topo import TopoGraph
from boxmap.pathing import astar, dijkstra_costs, traversable_mask


def gtsp_tour(d0: np.ndarray, d: np.ndarray, labels: np.ndarray, n_groups: int, start_mask: int = 0):
    """Shortest open tour from a start through one node of every group.

    Args:
        d0: ``[C]`` start -> candidate lengths; d: ``[C, C]`` candidate -> candidate lengths.
        labels: ``[C]`` group of each candidate (``0..n_groups-1``).
        start_mask: bitmask of the groups already visited at the start.

    Returns:
        ``(candidate indices in visiting order, length)``; ``([], 0)`` when nothing is left to visit,
        ``(None, inf)`` when some group cannot be reached.
    """
    full = (1 << n_groups) - 1
    if start_mask == full:
        return [], 0.0
    labels = np.asarray(labels, dtype=np.int64)
    c = len(labels)
    dp = np.full((full + 1, c), np.inf)
    par = np.full((full + 1, c), -1, dtype=np.int64)
    for k in range(c):
        if (start_mask >> labels[k]) & 1:
            continue
        m = start_mask | (1 << labels[k])
        if d0[k] < dp[m, k]:
            dp[m, k] = d0[k]
    for mask in range(full + 1):
        row = dp[mask]
        idx = np.flatnonzero(np.isfinite(row))
        if len(idx) == 0:
            continue
        cand = row[idx][:, None] + d[idx]
        bj = np.argmin(cand, axis=0)
        best = cand[bj, np.arange(c)]
        free = ((mask >> labels) & 1) == 0
        for k in np.flatnonzero(free & np.isfinite(best)):
            nm = mask | (1 << labels[k])
            if best[k] < dp[nm, k]:
                dp[nm, k] = best[k]
                par[nm, k] = idx[bj[k]]
    last = int(np.argmin(dp[full]))
    cost = float(dp[full, last])
    if not np.isfinite(cost):
        return None, np.inf
    order, mask = [], full
    while last >= 0:
        order.append(last)
        prev = int(par[mask, last])
        mask &= ~(1 << labels[last])
        last = prev
    return order[::-1], cost


def _greedy_gtsp(d0, d, labels, n_groups, start_mask):
    done = start_mask
    cur = None
    order, cost = [], 0.0
    while done != (1 << n_groups) - 1:
        dist = d0 if cur is None else d[cur]
        ok = [k for k in range(len(labels)) if not (done >> labels[k]) & 1 and np.isfinite(dist[k])]
        if not ok:
            return None, np.inf
        k = min(ok, key=lambda k: dist[k])
        order.append(k)
        cost += float(dist[k])
        done |= 1 << labels[k]
        cur = k
    return order, cost


@dataclass
class OracleStrategy:
    max_exact: int = 12
    name: str = "oracle"

    uses_ground_truth = True
    """The oracle is the lower bound of a robot that knows the plan: the episode hands it over."""

    def reset(self, spec, rng, start=None) -> None:
        self.world = None
        self._true_pose = None
        self._queue = None
        self.tour_cost = None

    def see_ground_truth(self, world, true_pose=None) -> None:
        """The plan (rooms, doors, free space) the tour is planned on, and the true cell (``true_pose()``)
        it is planned from: the oracle knows where it is, odometry drift or not."""
        self.world = world
        self._true_pose = true_pose

    def memory_bytes(self) -> int:

        w = self.world
        return TopoGraph.from_boxes(w.occupancy.shape, w.room_boxes).memory_bytes + 21 * len(w.door_boxes)

    def map_estimate(self) -> np.ndarray:
        return self.world.occupancy.copy()

    def plan_tour(self, pose, inflation_px: int) -> list[tuple[int, int]]:
        """Measurement cells of the shortest tour from ``pose`` (the module docstring)."""
        w = self.world
        occ = w.occupancy
        mask = traversable_mask(occ, inflation_px=inflation_px, release_rc=(pose,))
        mask[pose] = True
        reach = np.isfinite(dijkstra_costs(mask, pose))
        rooms = sorted(set(int(r) for r in w.room_box_room))
        index = {r: n for n, r in enumerate(rooms)}
        start_room = int(w.room_id[pose])
        start_mask = (1 << index[start_room]) if start_room in index else 0
        cells, labels = [], []
        for r in rooms:
            rr, cc = np.nonzero((w.room_id == r) & reach)
            if len(rr) == 0:
                continue
            points = [((b[0] + b[2]) / 2, (b[1] + b[3]) / 2)
                      for b, pr in zip(w.door_boxes, w.door_rooms, strict=True) if r in pr]
            boxes = w.room_boxes[w.room_box_room == r]
            area = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
            cu = float(((boxes[:, 0] + boxes[:, 2]) / 2 * area).sum() / area.sum())
            cv = float(((boxes[:, 1] + boxes[:, 3]) / 2 * area).sum() / area.sum())
            points.append((cu, cv))
            for u, v in points:
                k = int(np.argmin((rr + 0.5 - v) ** 2 + (cc + 0.5 - u) ** 2))
                cell = (int(rr[k]), int(cc[k]))
                if cell not in cells:
                    cells.append(cell)
                    labels.append(index[r])
        if not cells:
            return []
        d0 = dijkstra_costs(mask, pose)
        d0 = np.array([d0[c] for c in cells])
        d = np.empty((len(cells), len(cells)))
        for i, a in enumerate(cells):
            da = dijkstra_costs(mask, a)
            d[i] = [da[b] for b in cells]
        solve = gtsp_tour if len(rooms) <= self.max_exact else _greedy_gtsp
        order, cost = solve(d0, d, np.array(labels), len(rooms), start_mask)
        if order is None:  # some room unreachable: visit the others
            order, cost = _greedy_gtsp(d0, d, np.array(labels), len(rooms), start_mask)
        self.tour_cost = cost
        return [cells[k] for k in (order or [])]

    def decide(self, state: EpisodeState) -> Decision:
        pose = state.robot.cell if self._true_pose is None else self._true_pose()
        if self._queue is None:
            self._queue = self.plan_tour(pose, state.inflation_px)
        while self._queue:
            goal = self._queue.pop(0)
            if goal == pose:
                continue
            path = astar(self.world.occupancy, pose, goal, inflation_px=state.inflation_px)
            if path is None:
                continue
            return Decision(goal, candidates=[(float(r), float(c)) for r, c in self._queue], path=path.cells)
        return Decision(None, "done")
