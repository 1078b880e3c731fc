"""The frontier side of the graph strategies (:class:`~.boxmap_base.TopoStrategy`): the open frontiers
the graph does not explain, the remembered ones, and the finishing and tour goals they give.

A mixin: it reads the strategy's settings (``finish_*``, ``known_on_scan``, ``remember_hypothesised``,
``revisit_px``, ``mode``) and its state (``topo``, ``_memory``, ``_seen``, ``_resolution``) and calls its
``_reach``.
"""

from __future__ import annotations

import numpy as np

from boxmap.explore.episode import Decision, EpisodeState
from boxmap.explore.strategies.frontier_memory import hypothesis_frontiers, scan_range_frontiers
from boxmap.explore.strategies.graph_frontiers import (
    finishing_frontier,
    nearest_frontier,
    open_frontiers,
    unseen_where_standing,
)
from boxmap.explore.strategies.views import DecisionViews
from boxmap.pathing import astar_mask, find_frontiers


class GraphFrontiers:
    """Frontier methods of :class:`~.boxmap_base.TopoStrategy`."""

    def open_frontiers(self, grid: np.ndarray, unvisited=(), poses=(), range_px: float | None = None,
                       found=None, facing=()) -> list:
        """The frontiers the graph does not explain, by this strategy's ``finish_*`` settings
        (:func:`.graph_frontiers.open_frontiers`; ``found``: ``grid``'s frontiers, when already searched;
        ``facing``: :meth:`.views.DecisionViews.facing_frontiers`)."""
        return open_frontiers(self.topo, grid, min_size=self.finish_min_frontier, edge_px=self.finish_edge_px,
                              known_share=self.finish_known_share, unvisited=unvisited, poses=poses,
                              range_px=range_px, extra=self._memory.remembered, found=found,
                              fringe_px=self.finish_fringe_px, facing=facing)

    def _open_in(self, views: DecisionViews, state: EpisodeState, unvisited=()) -> list:
        """:meth:`open_frontiers` of this decision's frontier view, its frontiers searched once; in
        ``paper``/``compact`` mode with ``known_on_scan``, also the scan's frontiers inside a box the robot
        stands in that the scan sees too little of (:func:`.graph_frontiers.unseen_where_standing`)."""
        facing = views.facing_frontiers(self.finish_min_frontier)
        out = self.open_frontiers(views.frontiers, unvisited, state.visited, self._range_px(state),
                                  views.found_frontiers(self.finish_min_frontier), facing)
        if self.mode == "grid" or not self.known_on_scan:
            return out
        boxes = [r.box for r in self.topo.rooms.values()]
        here = unseen_where_standing(self._scan_frontiers(state), boxes, state.robot.cell, state.last_local,
                                     self.finish_known_share)
        return out + here

    def _scan_frontiers(self, state: EpisodeState) -> list:
        """The frontiers of this decision's scan (``finish_min_frontier`` cells or more), searched once."""
        if self._seen is None:
            self._seen = find_frontiers(state.last_local, min_size=self.finish_min_frontier)
        return self._seen

    def _finish(self, state: EpisodeState, views: DecisionViews, stop: Decision,
                reach: tuple[np.ndarray, np.ndarray] | None = None) -> Decision:
        """With no room left to visit, ``finish_frontiers`` sends the robot to the best open frontier
        (:func:`.graph_frontiers.finishing_frontier`); else, or with none left (or no frontiers in this
        mode), ``stop`` stands. ``reach``: this decision's :meth:`_reach`, when already computed."""
        if not self.finish_frontiers or views.frontiers is None:
            return stop
        frontiers = self._open_in(views, state)
        if not frontiers:
            return stop
        # A*'s map of the mode; the gain on the frontiers' own
        mask, costs = reach if reach is not None else self._reach(state, views.plan)
        d = finishing_frontier(state, frontiers, stop, self.finish_lam, self.revisit_px, views.frontiers,
                               costs, int(self.frontier_reach_px))
        if self.mode == "compact" and d.goal is not None:
            d.path = astar_mask(mask, state.robot.cell, d.goal).cells
        return d

    def _remember(self, state: EpisodeState, views: DecisionViews) -> None:
        """Update the remembered frontiers (:mod:`.frontier_memory`) with this decision's open ones: those
        of ``views.frontiers`` and those where the scan ran out of range (on that view the ring the
        rendering draws around a box can close them)."""
        rng, view = self._range_px(state), views.frontiers
        seen = self._scan_frontiers(state)
        self._memory.remembered = scan_range_frontiers(state.last_local, state.robot.cell, rng,
                                                       self.finish_min_frontier, frontiers=seen)
        scan = {id(f) for f in self._memory.remembered}
        now = self._open_in(views, state)
        hyp = hypothesis_frontiers(seen, [r.box for r in self.topo.rooms.values()], state.visited) \
            if self.remember_hypothesised else []
        self._memory.update(now + hyp, state.last_local, view, state.visited, self.revisit_px)
        self._memory.remembered += [f for f in now if id(f) in scan]  # not the view's: none would find them

    def _range_px(self, state) -> float:
        return float(state.config.max_range) / self._resolution

    def _tour_frontier(self, state, views: DecisionViews, costs: np.ndarray, past: np.ndarray,
                       unvisited) -> tuple | None:
        """``(cell, path length)`` of the nearest reachable open frontier of ``views.frontiers`` (rooms still
        to visit hiding theirs) not measured from yet, or None."""
        frontiers = self._open_in(views, state, unvisited)
        return nearest_frontier(frontiers, costs, past, self.revisit_px)
