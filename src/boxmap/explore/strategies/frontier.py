"""Paper baseline C3: frontier exploration with reward ``R(p_f) = lambda * I(p_f) - ||p_f - p_t||_2``.

Frontiers are segments between known free and unknown space (``boxmap.plan.find_frontiers``), each
represented by the frontier cell nearest its centroid; ``I(p_f)`` counts unknown pixels within sensor
range of it. The frontier with the highest reward among those reachable on the accumulated map wins.
Goals the robot already measured from (within ``revisit_px``) are skipped: a frontier that one measurement
from its own goal could not clear (a glancing view into a corner) would otherwise be chosen forever.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from boxmap.explore.episode import Decision, EpisodeState
from boxmap.plan import dijkstra_costs, find_frontiers, frontier_rewards, traversable_mask


@dataclass
class FrontierStrategy:
    lam: float = 0.05
    """Weight of the information gain (unknown pixels) against the distance (pixels)."""
    min_frontier: int = 3
    sensor_radius_px: float = 64.0
    revisit_px: float = 2.0
    name: str = "frontier"

    def reset(self, world, rng) -> None:
        pass

    def decide(self, state: EpisodeState) -> Decision:
        grid = state.map.grid
        pose = state.robot.cell
        frontiers = find_frontiers(grid, min_size=self.min_frontier)
        if not frontiers:
            return Decision(None, "done")
        cands = [f.centroid for f in frontiers]
        mask = traversable_mask(
            grid,
            unknown_traversable=state.config.unknown_traversable,
            inflation_px=state.inflation_px,
            release_rc=(pose,),
        )
        costs = dijkstra_costs(mask, pose)
        rewards = frontier_rewards(grid, frontiers, pose, lam=self.lam, radius_px=self.sensor_radius_px)
        visited = np.array(state.visited, dtype=float).reshape(-1, 2)
        n_unreachable = 0
        for k in np.argsort(-rewards, kind="stable"):
            goal = _reachable_cell(frontiers[k].cells, frontiers[k].goal, costs)
            if goal is None:
                n_unreachable += 1
                continue
            if len(visited) and np.hypot(*(visited - np.array(goal)).T).min() <= self.revisit_px:
                continue
            return Decision(goal, candidates=cands, info={"reward": float(rewards[k])})
        # frontiers remain, but none can be reached, or only ones already measured from
        return Decision(None, "unreachable" if n_unreachable else "exhausted", candidates=cands)


def _reachable_cell(cells: np.ndarray, preferred, costs: np.ndarray):
    """``preferred`` if reachable, else the reachable cell of the segment nearest to it, else None."""
    if np.isfinite(costs[preferred[0], preferred[1]]):
        return (int(preferred[0]), int(preferred[1]))
    ok = np.isfinite(costs[cells[:, 0], cells[:, 1]])
    if not ok.any():
        return None
    c = cells[ok]
    k = int(np.argmin(((c - np.asarray(preferred)) ** 2).sum(axis=1)))
    return (int(c[k, 0]), int(c[k, 1]))
