"""The topological strategies (paper §V.B): BoxMap Greedy (C1), BoxMap RH (C2) and Hybrid (C5).

At each measurement :meth:`TopoStrategy.decide`:

1. builds the network input at the robot cell: channel 0 is the rendering of Ĝ_{t-1}
   (:meth:`boxmap.mapping.topo.TopoGraph.render`) cropped at the robot (``input_mode="graph"``: BoxMap), or
   the accumulated occupancy map before this scan (``input_mode="occupancy"``: Hybrid C5); channel 1 is
   the scan's local map; free +1, occupied -1, unknown 0;
2. predicts the crop's rooms and doors, refines them on the measured crop (``refine``: room edges onto
   measured walls, doors onto measured openings, :mod:`boxmap.mapping.refine`; never for the ground-truth
   oracle) and merges them into Ĝ^topo (world frame; door check on the accumulated map, which includes
   this scan);
3. builds Ĝ^nav (:func:`boxmap.mapping.nav.build_nav`, room positions ``c + alpha (d - c)``) and orders the
   unvisited rooms: ``planner="greedy"`` by nav distance (C1), ``"rh"`` by the exact shortest tour over all
   unvisited rooms (Held-Karp, C2; first room of the tour first);
4. turns the first room into a goal cell reachable on the accumulated map (robot inflation,
   :func:`boxmap.pathing.dijkstra_costs`): the one nearest to the room position among the cells inside the
   room's boxes; when none is reachable yet, a cell in the last reachable door on the Ĝ^nav path to the
   room that leads to an unvisited room (the measurement there shows what is behind it), else the reachable
   frontier cell within ``frontier_near_px`` of the room's boxes nearest to the position; a room with two
   boxes left is measured where they cross when it can be (``junction_goals``); cells within
   ``revisit_px`` of a past measurement never count, a door is approached once, the frontier fallback
   ``max_frontier_tries`` times per room. Otherwise the room is unreachable now and the next one is tried
   (:mod:`.room_goals`);
5. (``tour_frontiers``) goes to the nearest *open* frontier instead when it is nearer than that goal: a
   frontier the graph does not explain (:func:`.graph_frontiers.open_frontiers`: not inside a room
   measured whole, not inside a room box known for ``finish_known_share``, not at a room still to visit).

Which rooms are visited (a measurement inside each box, ``exact_visited``, ``seen_share``) is
:mod:`.room_visits`. The goal of a partly visited room is in its unvisited boxes. A room whose options are
all spent (cells near past measurements, doors and frontier approaches already tried) is abandoned. With
no room left, the open frontiers are looked at (``finish_frontiers``) before the strategy stops: ``done``
when no unvisited room remains, ``unreachable`` when only unreachable ones do, ``exhausted`` when only
abandoned ones do.

The final map (M2, M3) is :meth:`TopoStrategy.final_graph` rendered: Ĝ^topo checked once against the
whole accumulated map (``final_refine``, :meth:`boxmap.mapping.topo.TopoGraph.consolidated`).

Which map each of these steps reads is the strategy's ``mode`` (:mod:`.views`): the accumulated map
everywhere (``"grid"``, what is written above), or M̂_topo ⊕ M_laser for everything but A* (``"paper"``:
refinement on the scan's crop, door check on the rendered Ĝ_{t-1} with the scan over it, visited by a
measurement inside (or exact), no open frontiers, the graph as the final map less the rooms sealed off at
the stop, ``drop_unreachable``), or for A* too
(``"compact"``: the goal's path is planned on the rendering of Ĝ_t with the scan over it and handed to the
episode as :attr:`~boxmap.explore.episode.Decision.path`). Hybrid's network input is the accumulated map in
every mode; its mode sets the rest.

The predictor is anything with ``predict(inputs [2, S, S], pose_rc) -> CropPrediction``
(:mod:`boxmap.mapping.predictors`); ``predictor="oracle"`` uses the ground-truth boxes of each crop.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from boxmap.explore.episode import BEYOND_HOME_CANVAS_M2, Decision, EpisodeState
from boxmap.explore.strategies.decision_info import decision_info, door_position
from boxmap.explore.strategies.frontier_memory import FrontierMemory
from boxmap.explore.strategies.room_goals import Goal, first_room, goal_cell, room_reach_costs
from boxmap.explore.strategies.room_visits import RoomsLeft, VisitLog, rooms_left
from boxmap.explore.strategies.topo_frontiers import GraphFrontiers
from boxmap.explore.strategies.views import CHECK_VIEWS, MODES, DecisionViews, decision_views, update_views
from boxmap.geometry.pixel_boxes import box_cells
from boxmap.mapping.inputs import network_input
from boxmap.mapping.nav import build_nav
from boxmap.mapping.predictors import OraclePredictor
from boxmap.mapping.step import graph_step
from boxmap.mapping.topo import TopoGraph
from boxmap.pathing import DEFAULT_MIN_FRONTIER, astar_mask, dijkstra_costs, traversable_mask


@dataclass
class TopoStrategy(GraphFrontiers):
    predictor: object = None
    """``predict(inputs, pose_rc) -> CropPrediction``, or ``"oracle"`` (ground truth)."""
    planner: str = "greedy"
    input_mode: str = "graph"
    alpha: float = 0.8
    """Room position between the room centroid (0) and its entry door (1): a convex room is seen whole from
    anywhere inside it; going deep costs the way in and out."""
    max_frontier_tries: int = 2
    revisit_px: float = 2.0
    max_exact: int = 12
    seen_share: float = 0.8
    """A box of an entered multi-box room counts visited once this share of it is known free."""
    topo_kwargs: dict = field(default_factory=dict)
    """Keywords of :class:`~boxmap.mapping.topo.TopoGraph` (its thresholds; ``conf/mapping/``)."""
    refine: bool = True
    """Snap the network's rooms and doors onto the measured map
    (:func:`boxmap.mapping.refine.refine_prediction`)."""
    refine_kwargs: dict = field(default_factory=dict)
    """Keywords of :func:`boxmap.mapping.refine.refine_prediction` (``conf/refine/``)."""
    exact_visited: bool = True
    """Rooms measured whole (exact) count as visited without a measurement inside them."""
    exact_scan_share: float | None = 0.5
    """``paper``/``compact``: a room becomes exact (measured whole) only when this share of its box is free
    in the scan itself: refined on the rendered graph, every room of the graph looks closed, and the graph
    would confirm its own hypotheses (None: as the refinement says)."""
    exact_ring_share: float = 0.7
    """``paper``/``compact`` (with ``exact_scan_share``): a room not entered yet becomes exact only when this
    share of the one-pixel ring around its box is measured in the scan (0: no such test;
    :func:`boxmap.mapping.step.graph_step`)."""
    keep_seen_doors: bool = True
    """``paper``/``compact``: a stored door stays when a crop sees it and the new prediction does not
    repeat it (unless its rooms go): the rendered graph is the only memory of the openings measured."""
    junction_goals: bool = True
    """A room with two or more boxes left is measured where they cross when that is reachable: one
    measurement inside both."""
    frontier_near_px: float | None = 8.0
    """The frontier fallback of a room only takes frontier cells within this distance of its boxes (None:
    any frontier cell): a frontier across the building does not show the room."""
    reach_near_px: float | None = None
    """The last fallback of a room no cell of which A* reaches, when Ĝ^nav connects it to the robot: the
    reachable cell within this distance of its boxes nearest to its position (None: none; the room is
    unreachable for now). In ``paper`` mode the graph can draw free space that A*'s accumulated map has not
    measured (a corridor's far end)."""
    finish_frontiers: bool = True
    """When no room is left to visit but frontiers are, look there (:meth:`_finish`) instead of stopping."""
    frontier_reach_px: int = 0
    """Such a frontier none of whose cells A*'s map reaches is looked at from the reachable cell this near
    it (0: not at all). In ``paper`` mode a door the graph draws into unknown space ends in a frontier the
    accumulated map has not measured."""
    tour_frontiers: bool = True
    """Open frontiers (:meth:`open_frontiers`) compete with the rooms during the tour: the robot looks
    at one when it is nearer (path length x ``tour_frontier_weight``) than the next room's goal, rather
    than coming back for it when the graph is exhausted."""
    tour_frontier_weight: float = 1.0
    finish_min_frontier: int = DEFAULT_MIN_FRONTIER
    """Frontier length (cells) that counts: a doorway (6-7 px), not a shadowed corner."""
    finish_lam: float = 0.05
    """Information-gain weight of the finishing frontiers' reward (C3's ``lam``)."""
    finish_known_share: float = 0.95
    """A room box not measured whole hides the frontiers inside it only once this share of it is known
    (exact rooms always): a box the network drew over unseen space does not end the exploration."""
    known_on_scan: bool = True
    """``paper``/``compact``: a room box the robot stands in hides the scan's frontiers inside it only once
    the scan knows ``finish_known_share`` of it: the grid mode's rule on the one measurement the protocol
    keeps (on M̂_topo ⊕ M_laser every box is known, because it is drawn)."""
    finish_edge_px: float = 0.0
    """Frontiers this far inside the edge of a room box not measured whole still count."""
    finish_fringe_px: float = 0.0
    """A frontier within this many pixels of a room box measured from inside, every cell of it within
    range of a pose in that box, is explained: the free strip between a curved or slanted wall and the
    box's edge, which the next scan forgets (0: off; docs/own_maps_exploration.md, "Not met")."""
    final_refine: bool = True
    """The final map is the graph checked once against the whole accumulated map
    (:meth:`boxmap.mapping.topo.TopoGraph.consolidated`): rooms seen whole become exact, measured openings
    doors. False: the graph as the last crop prediction left it."""
    final_kwargs: dict = field(default_factory=dict)
    """Keywords of :meth:`~boxmap.mapping.topo.TopoGraph.consolidated` (e.g. ``max_boxes``, ``coverage``)."""
    drop_unreachable: bool = True
    """``paper`` mode: when the episode stops because the rooms left cannot be reached (no cell in
    them, no door towards them, no frontier near them on A*'s map), their unvisited boxes that measured walls
    seal off from the robot (no path on A*'s map even with every unknown cell free) leave the final map: a
    hypothesis the measurements rule out, such as a room beyond the outer wall. Not in ``compact`` mode,
    where A*'s map is the rendered graph and its walls are the graph's own hypotheses."""
    memory: str = "graph"
    """``"grid"``: the strategy keeps the accumulated map whatever its mode (Hybrid's network input), and M1
    counts it."""
    mode: str = "grid"
    """Which map each step reads (:mod:`.views`): ``"grid"`` (the accumulated map everywhere), ``"paper"``
    (M̂_topo ⊕ M_laser for the decisions and graph updates, A* on the accumulated map) or ``"compact"``
    (M̂_topo ⊕ M_laser for planning too). ``eval.mode`` sets it for every graph strategy."""
    check_view: str = "merged"
    """``paper``/``compact``: the door check of the update reads the rendering of Ĝ_{t-1} with the scan over
    it (``"merged"``) or the scan alone (``"scan"``)."""
    refine_view: str = "merged"
    """``paper``/``compact``: the prediction is refined on the crop of the scan (``"scan"``) or of the
    rendering of Ĝ_{t-1} with the scan over it (``"merged"``)."""
    local_frontiers: bool = True
    """``paper``/``compact``: the frontier fallback goal of a room takes the frontier cells of M̂_topo ⊕
    M_laser (False: no frontier fallback)."""
    graph_frontiers: bool = True
    """``paper``/``compact``: the open, tour and finishing frontiers are those of M̂_topo ⊕ M_laser (free
    space of the scan that no room of the graph explains); False: none, the paper's stop rule."""
    open_drawn_walls: bool = False
    """``paper``/``compact`` with ``graph_frontiers``: a wall the rendered graph draws where the scan saw
    free space reach a box's edge and no wall (:func:`.views.drawn_walls_at_scan`) leaves the scan's
    frontier there open, and a known box does not hide that frontier: a doorway seen at a grazing angle
    under a box the network drew over it."""
    frontier_memory: bool | str = True
    """``paper``/``compact`` with ``graph_frontiers``: open frontiers seen earlier are kept until a later
    measurement explains them (:mod:`.frontier_memory`), so a frontier left behind is come back for
    (M1 counts their cells). ``"beyond_home"``: only on maps whose canvas exceeds
    :data:`~boxmap.explore.episode.BEYOND_HOME_CANVAS_M2` (the strategy never sees the plan's free space)."""
    remember_hypothesised: bool = True
    """With ``frontier_memory``: also the scan's frontiers inside a room box not entered yet, which only the
    network's hypothesis explains (:func:`.frontier_memory.hypothesis_frontiers`): if a later prediction
    drops the room, they are open again."""
    name: str = "greedy"

    def __post_init__(self) -> None:
        if self.planner not in ("greedy", "rh"):
            raise ValueError(f"planner must be 'greedy' or 'rh', got {self.planner!r}")
        if self.input_mode not in ("graph", "occupancy"):
            raise ValueError(f"input_mode must be 'graph' or 'occupancy', got {self.input_mode!r}")
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if self.frontier_memory not in (True, False, "beyond_home"):
            raise ValueError("frontier_memory must be true, false or 'beyond_home', "
                             f"got {self.frontier_memory!r}")
        for k in ("check_view", "refine_view"):
            if getattr(self, k) not in CHECK_VIEWS:
                raise ValueError(f"{k} must be one of {', '.join(CHECK_VIEWS)}, got {getattr(self, k)!r}")
        self._pred = None
        self._memory = FrontierMemory()
        self._unreachable: list[int] = []  # box ids of the rooms the last decision found out of reach
        self._seen = None

    # --- episode hooks ---------------------------------------------------------------------------------
    @property
    def uses_ground_truth(self) -> bool:
        """With ``predictor="oracle"`` (``greedy_gt``, ``rh_gt``) the ground-truth boxes stand in for the
        network: the episode hands it the plan (:meth:`see_ground_truth`)."""
        return isinstance(self.predictor, str)

    def see_ground_truth(self, world, true_pose=None) -> None:
        """The plan (and the true cell, ``true_pose()``), for the ground-truth predictor only
        (:class:`~boxmap.mapping.predictors.OraclePredictor`, the upper bound of a perfect network)."""
        self._pred = OraclePredictor(world, true_pose=true_pose)

    def reset(self, spec, rng, start=None) -> None:
        """A new episode on a map of ``spec`` (:class:`~boxmap.world.grid.GridSpec`: size, resolution)."""
        if self.predictor is None:
            raise ValueError(f"strategy {self.name}: no predictor (pass a model predictor or 'oracle')")
        if isinstance(self.predictor, str):
            if self.predictor != "oracle":
                raise ValueError(f"unknown predictor {self.predictor!r}")
            self._pred = None  # handed over by see_ground_truth
        else:
            self._pred = self.predictor
        self._resolution = float(spec.resolution)
        topo_kw = dict(self.topo_kwargs)
        if self.mode != "grid" and self.keep_seen_doors:
            topo_kw["door_forget_visible"] = float("inf")
        self.topo = TopoGraph(tuple(spec.shape), **topo_kw)
        occ = self.input_mode == "occupancy"
        self._prev_grid = np.zeros(spec.shape, np.uint8) if occ else None
        self._log = VisitLog()
        self._grid_bytes = int(spec.shape[0] * spec.shape[1])
        self._grid = None
        self._memory = FrontierMemory()
        self._unreachable = []
        # sealed from the plan: the map's canvas says how large the world is, not its free space
        canvas = float(spec.shape[0] * spec.shape[1]) * self._resolution ** 2
        self._remembers = self.frontier_memory is True or (self.frontier_memory == "beyond_home"
                                                           and canvas > BEYOND_HOME_CANVAS_M2)

    def keeps_grid(self) -> bool:
        """Whether the accumulated map is kept from step to step (``grid`` mode, or Hybrid's input)."""
        return self.mode == "grid" or self.memory == "grid"

    def graph_bytes(self) -> int:
        """Bytes of Ĝ^topo as it stands (:meth:`boxmap.mapping.topo.TopoGraph.to_bytes`)."""
        return self.topo.memory_bytes

    def memory_bytes(self) -> int:
        """M1: the graph's bytes, plus the accumulated map's when it is kept (:meth:`keeps_grid`)."""
        return self.graph_bytes() + (self._grid_bytes if self.keeps_grid() else 0) + self._memory.nbytes()

    def final_graph(self) -> TopoGraph:
        """Ĝ^topo at the end of the episode: in ``grid`` mode consolidated on the accumulated map with
        ``final_refine``; in ``paper`` mode without the rooms sealed off at the stop
        (``drop_unreachable``); else the graph as it stands."""
        if self.mode == "grid" and self.final_refine and self._grid is not None:
            return self.topo.consolidated(self._grid, **self.final_kwargs)
        if self._unreachable:  # only ever set in paper mode with drop_unreachable (_visit_next)
            return self.topo.without_rooms(self._unreachable)
        return self.topo

    def map_estimate(self) -> np.ndarray:
        """The final map this method can reconstruct: the rendering of :meth:`final_graph`."""
        return self.final_graph().render()

    # --- the step --------------------------------------------------------------------------------------
    def model_input(self, state: EpisodeState, prev_render: np.ndarray | None = None) -> np.ndarray:
        if self.input_mode == "graph":
            base = self.topo.render() if prev_render is None else prev_render
        else:
            base = self._prev_grid
        return network_input(base, state.last_local, state.robot.cell)

    def decide(self, state: EpisodeState) -> Decision:
        """Steps 1-5 of the module docstring, on the maps of :mod:`.views` for ``mode``."""
        pose = state.robot.cell
        self._unreachable = []
        self._seen = None  # this decision's scan frontiers (:meth:`_scan_frontiers`)
        prev_render = self.topo.render() if self.input_mode == "graph" or self.mode != "grid" else None
        inputs = self.model_input(state, prev_render)
        refine = self.refine and not isinstance(self.predictor, str)  # ground truth is never refined
        grid = state.map.grid if self.mode == "grid" else None
        up = update_views(self.mode, grid, state.last_local, prev_render, self.check_view, self.refine_view)
        scan_says = self.mode != "grid" and self.exact_scan_share is not None
        pred = graph_step(self.topo, self._pred, inputs, pose, up.refine, refine, self.refine_kwargs,
                          check_map=up.check, exact_evidence=state.last_local if scan_says else None,
                          exact_share=self.exact_scan_share or 0.0, exact_ring=self.exact_ring_share,
                          poses=state.visited)
        if self.input_mode == "occupancy":  # Hybrid's input: the accumulated map, in every mode
            self._prev_grid = state.map.grid.copy()
        self._grid = grid
        render = self.topo.render()  # Ĝ_t: the decision's views and the progression's record
        views = decision_views(self.mode, grid, state.last_local, render, self.local_frontiers,
                               self.graph_frontiers, self.open_drawn_walls)
        if self._remembers and self.mode != "grid" and views.frontiers is not None:
            self._remember(state, views)
        nav = build_nav(self.topo, (pose[1] + 0.5, pose[0] + 0.5), alpha=self.alpha)
        rooms = rooms_left(self.topo, nav, state.visited, views.visit, self.seen_share, self.exact_visited)
        n = len(nav.groups)
        cand = [g for g in range(n) if not rooms.visited[g] and not self._log.is_abandoned(rooms.boxes[g])]
        info = decision_info(self.topo, inputs, pred, nav, rooms.visited, render)
        if not cand:
            n_ab = sum(1 for g in range(n) if not rooms.visited[g])
            return self._finish(state, views, Decision(None, "exhausted" if n_ab else "done", info=info))
        return self._visit_next(state, views, nav, rooms, cand, info)

    def _reach(self, state: EpisodeState, plan_map: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """``(mask, costs)``: where the robot may go on ``plan_map`` (robot inflation) and the path lengths
        from it; ``plan_map`` None (``paper`` mode): the accumulated map, as the paper's A*."""
        pose = state.robot.cell
        mask = traversable_mask(
            state.map.grid if plan_map is None else plan_map,
            unknown_traversable=state.config.unknown_traversable,
            inflation_px=state.inflation_px, release_rc=(pose,),
        )
        mask[pose] = True
        return mask, dijkstra_costs(mask, pose)

    def _visit_next(self, state: EpisodeState, views: DecisionViews, nav, rooms: RoomsLeft, cand: list[int],
                    info: dict) -> Decision:
        """The goal of the first candidate room that has one (:mod:`.room_goals`), or the nearest open
        frontier when it is nearer (``tour_frontiers``); a room with only spent options is abandoned."""
        pose = state.robot.cell
        uv = (pose[1] + 0.5, pose[0] + 0.5)
        mask, costs = self._reach(state, views.plan)
        targets = {g: nav.group_target(g, rooms.left[g]) for g in cand}
        past = np.array(state.visited, dtype=float).reshape(-1, 2)
        visited_groups = {g for g in range(len(nav.groups)) if rooms.visited[g]}
        unreachable: list[int] = []
        reach_cost = room_reach_costs(cand, rooms.boxes, costs)
        tour_f = self._tour_frontier(state, views, costs, past,
                                     [b for g in cand for b in rooms.boxes[g]]) \
            if self.tour_frontiers and views.frontiers is not None else None
        while cand:
            g = first_room(cand, targets, nav, uv, self.planner, self.max_exact, reach_cost)
            box, _ = targets[g]
            goal = goal_cell(nav, self.topo, self._log, box, rooms.boxes[g], costs, past, views.fallback,
                             visited_groups, revisit_px=self.revisit_px, junction_goals=self.junction_goals,
                             max_frontier_tries=self.max_frontier_tries,
                             frontier_near_px=self.frontier_near_px,
                             reach_near_px=self.reach_near_px if np.isfinite(targets[g][1]) else None)
            if goal.cell is not None and tour_f is not None and \
                    tour_f[1] * self.tour_frontier_weight < costs[goal.cell]:
                info.update(goal_kind="frontier (on the way)")
                path = astar_mask(mask, pose, tour_f[0]).cells if self.mode == "compact" else None
                return Decision(tour_f[0], info=info, path=path)
            if goal.cell is not None:
                path = astar_mask(mask, pose, goal.cell).cells if self.mode == "compact" else None
                return self._go(goal, g, box, nav, targets, rooms, info, path)
            if goal.kind == "measured":  # only places already measured from: one more changes nothing
                self._log.abandoned.extend(rooms.boxes[g])
            else:
                unreachable.extend(rooms.left[g])
            cand.remove(g)
        reason = "unreachable" if unreachable else "exhausted"
        stop = self._finish(state, views, Decision(None, reason, info=info), (mask, costs))
        if stop.goal is None and unreachable and self.drop_unreachable and self.mode == "paper":
            self._unreachable = self._sealed_off(state, views.plan, unreachable)
        return stop

    def _sealed_off(self, state: EpisodeState, plan_map: np.ndarray | None, ids: list[int]) -> list[int]:
        """The room boxes of ``ids`` the robot could not reach on A*'s map (``plan_map``; None: the
        accumulated map) even if every unknown cell were free: sealed off by measured walls, not only
        unseen."""
        grid = state.map.grid if plan_map is None else plan_map
        pose = state.robot.cell
        open_ = traversable_mask(grid, unknown_traversable=True, inflation_px=state.inflation_px,
                                 release_rc=(pose,))
        open_[pose] = True
        reach = np.isfinite(dijkstra_costs(open_, pose))  # A*'s own moves
        return [k for k in ids if not reach[box_cells(self.topo.rooms[k].box, grid.shape)].any()]

    def _go(self, goal: Goal, g: int, box: int, nav, targets: dict, rooms: RoomsLeft, info: dict,
            path: np.ndarray | None = None) -> Decision:
        """The decision for ``goal`` in room ``g``; door and frontier goals are logged (tried once / a few
        times)."""
        if goal.kind in ("frontier", "nearest reachable"):  # counted per room (its first box stands for it)
            self._log.tries.append((rooms.boxes[g][0], "frontier"))
        elif goal.kind == "door":
            self._log.tries.append((goal.door, goal.kind))
        info.update(goal_room=g, goal_box=box, target=nav.pos[("box", box)],
                    door=door_position(nav, box), goal_kind=goal.kind)
        cands = [nav.pos[("box", targets[c][0])][::-1] for c in targets]
        return Decision(goal.cell, candidates=cands, info=info, path=path)
