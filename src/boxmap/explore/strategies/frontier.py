"""Paper baseline C3: frontier exploration with reward ``R(p_f) = lambda * I(p_f) - ||p_f - p_t||_2``.

Frontiers are segments between known free and unknown space (``boxmap.pathing.find_frontiers``), each
represented by the frontier cell nearest its centroid; ``I(p_f)`` counts the unknown pixels within
sensor range of it that a ray from it reaches before a known wall (``gain="visible"``; ``"disk"``: every
unknown pixel within range, walls or not). The frontier with the highest reward among those reachable
on the accumulated map wins.
Goals the robot already measured from (within ``revisit_px``) are skipped: a frontier that one measurement
from its own goal could not clear (a glancing view into a corner) would otherwise be chosen forever.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from boxmap.explore.episode import Decision, EpisodeState
from boxmap.pathing import (
    DEFAULT_MIN_FRONTIER,
    dijkstra_costs,
    find_frontiers,
    frontier_rewards,
    traversable_mask,
)


@dataclass
class FrontierStrategy:
    lam: float = 0.0
    """Weight of the information gain (unknown pixels) against the distance (pixels)."""
    min_frontier: int = DEFAULT_MIN_FRONTIER
    sensor_radius_px: float = 64.0
    revisit_px: float = 2.0
    gain: str = "visible"
    """``visible`` (unknown pixels a ray reaches) or ``disk`` (every unknown pixel within range)."""
    name: str = "frontier"

    def reset(self, spec, rng, start=None) -> None:
        pass

    def decide(self, state: EpisodeState) -> Decision:
        grid = state.map.grid
        frontiers = find_frontiers(grid, min_size=self.min_frontier)
        if not frontiers:
            return Decision(None, "done")
        pose = state.robot.cell
        rewards = frontier_rewards(grid, frontiers, pose, lam=self.lam, radius_px=self.sensor_radius_px,
                                   gain=self.gain)
        return choose_frontier(state, frontiers, rewards, self.revisit_px)


def choose_frontier(state: EpisodeState, frontiers, rewards: np.ndarray, revisit_px: float,
                    info: dict | None = None, costs: np.ndarray | None = None, near_px: int = 0) -> Decision:
    """The reachable frontier with the highest reward, skipping goals already measured from.

    Reachability is on the accumulated map with the episode's inflation (one Dijkstra from the robot);
    a frontier whose preferred cell is unreachable goes to its nearest reachable cell. With none left the
    reason is ``unreachable`` (some could not be reached) or ``exhausted`` (only measured-from goals).
    ``costs``: path lengths from the robot computed elsewhere (another map), instead; ``near_px``: a
    frontier none of whose cells is reachable goes to the reachable cell this near it
    (:func:`reachable_cell`).
    """
    grid, pose = state.map.grid, state.robot.cell
    info = dict(info or {})
    cands = [f.centroid for f in frontiers]
    if costs is None:
        mask = traversable_mask(
            grid,
            unknown_traversable=state.config.unknown_traversable,
            inflation_px=state.inflation_px,
            release_rc=(pose,),
        )
        costs = dijkstra_costs(mask, pose)
    visited = np.array(state.visited, dtype=float).reshape(-1, 2)
    n_unreachable = 0
    for k in np.argsort(-np.asarray(rewards), kind="stable"):
        goal = reachable_cell(frontiers[k].cells, frontiers[k].goal, costs, near_px)
        if goal is None:
            n_unreachable += 1
            continue
        if len(visited) and np.hypot(*(visited - np.array(goal)).T).min() <= revisit_px:
            continue
        info.update(reward=float(rewards[k]), frontier=int(k))
        return Decision(goal, candidates=cands, info=info)
    return Decision(None, "unreachable" if n_unreachable else "exhausted", candidates=cands, info=info)


def reachable_cell(cells: np.ndarray, preferred, costs: np.ndarray, near_px: int = 0):
    """``preferred`` if reachable, else the reachable cell of the segment nearest to it, else (``near_px``
    > 0) the reachable cell within ``near_px`` of the segment nearest to ``preferred``, else None."""
    if np.isfinite(costs[preferred[0], preferred[1]]):
        return (int(preferred[0]), int(preferred[1]))
    ok = np.isfinite(costs[cells[:, 0], cells[:, 1]])
    if not ok.any():
        return _reachable_near(cells, preferred, costs, int(near_px)) if near_px > 0 else None
    c = cells[ok]
    k = int(np.argmin(((c - np.asarray(preferred)) ** 2).sum(axis=1)))
    return (int(c[k, 0]), int(c[k, 1]))


def _reachable_near(cells: np.ndarray, preferred, costs: np.ndarray, r: int):
    """The reachable cell within ``r`` cells (Chebyshev) of one of ``cells`` nearest to ``preferred``, or
    None."""
    h, w = costs.shape
    r0, c0 = max(int(cells[:, 0].min()) - r, 0), max(int(cells[:, 1].min()) - r, 0)
    r1, c1 = min(int(cells[:, 0].max()) + r + 1, h), min(int(cells[:, 1].max()) + r + 1, w)
    seg = np.zeros((r1 - r0, c1 - c0), np.uint8)  # the segment's window, its cells set
    seg[cells[:, 0] - r0, cells[:, 1] - c0] = 1
    near = cv2.dilate(seg, np.ones((2 * r + 1, 2 * r + 1), np.uint8), borderType=cv2.BORDER_CONSTANT,
                      borderValue=0).astype(bool)
    near &= np.isfinite(costs[r0:r1, c0:c1])
    if not near.any():
        return None
    rc = np.argwhere(near) + np.array([r0, c0])
    k = int(np.argmin(((rc - np.asarray(preferred)) ** 2).sum(axis=1)))
    return (int(rc[k, 0]), int(rc[k, 1]))
