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
   (:meth:`TopoStrategy._goal_cell`);
5. (``tour_frontiers``) goes to the nearest *open* frontier instead when it is nearer than that goal: a
   frontier the graph does not explain (:meth:`TopoStrategy._open_frontiers`: not inside a room measured
   whole, not inside a room box known for ``finish_known_share``, not at a room still to visit).

A room (a group of boxes joined without door) is *visited* when each of its boxes is: a box is visited
when a measurement was taken with the robot inside it, when it is exact (measured whole, seen through a
door: ``exact_visited``), or, once another box of its room is, when ``seen_share`` of it is known free on
the accumulated map (one look along an L-shaped room may show the other arm, or not). The goal of a partly
visited room is in its unvisited boxes. A room whose options are all spent (cells near past measurements,
doors and frontier approaches already tried) is abandoned. With no room left, the open frontiers are
looked at (``finish_frontiers``) before the strategy stops: ``done`` when no unvisited room remains,
``unreachable`` when only unreachable ones do, ``exhausted`` when only abandoned ones do.

The final map (M2, M3) is :meth:`TopoStrategy.final_graph` rendered: Ĝ^topo checked once against the
whole accumulated map (``final_refine``, :meth:`boxmap.mapping.topo.TopoGraph.consolidated`).

The predictor is anything with ``predict(inputs [2, S, S], pose_rc) -> CropPrediction``
(:mod:`boxmap.mapping.predictors`); ``predictor="oracle"`` uses the ground-truth boxes of each crop.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from boxmap.explore.episode import Decision, EpisodeState
from boxmap.explore.strategies.frontier import _reachable_cell, choose_frontier
from boxmap.explore.strategies.tours import BIG, best_tour
from boxmap.mapping.inputs import network_input
from boxmap.mapping.nav import build_nav
from boxmap.mapping.predictors import OraclePredictor
from boxmap.mapping.step import graph_step
from boxmap.mapping.topo import TopoGraph, box_cells, iou_np, point_in_box
from boxmap.pathing import dijkstra_costs, find_frontiers, frontier_cells, frontier_rewards, traversable_mask
from boxmap.world.grid import FREE, UNKNOWN


@dataclass
class TopoStrategy:
    predictor: object = None
    """``predict(inputs, pose_rc) -> CropPrediction``, or ``"oracle"`` (ground truth)."""
    planner: str = "greedy"
    input_mode: str = "graph"
    alpha: float = 0.8
    """Room position between the room centroid (0) and its entry door (1). 0.8 on the validation plans
    (41 x 3, greedy): 129.4 steps at 0.5, 119.7 at 0.8, 122.3 at 1.0 (a convex room is seen whole from
    anywhere inside it; going deep costs the way in and out)."""
    max_frontier_tries: int = 2
    revisit_px: float = 2.0
    max_exact: int = 12
    seen_share: float = 0.8
    """A box of an entered multi-box room counts visited once this share of it is known free."""
    topo_kwargs: dict = field(default_factory=dict)
    refine: bool = True
    """Snap the network's rooms and doors onto the measured map (:func:`boxmap.mapping.refine.refine_prediction`)."""
    refine_kwargs: dict = field(default_factory=dict)
    """Keywords of :func:`boxmap.mapping.refine.refine_prediction` (e.g. ``keep_unmeasured``, ``mend``)."""
    exact_visited: bool = True
    """Rooms measured whole (exact) count as visited without a measurement inside them (validation
    plans: 125.0 -> 123.0 steps)."""
    junction_goals: bool = True
    """A room with two or more boxes left is measured where they cross when that is reachable: one
    measurement inside both (124.3 -> 123.0 steps)."""
    frontier_near_px: float | None = 8.0
    """The frontier fallback of a room only takes frontier cells within this distance of its boxes (None:
    any frontier cell): a frontier across the building does not show the room."""
    finish_frontiers: bool = True
    """When no room is left to visit but frontiers are, look there (:meth:`_finish`) instead of stopping."""
    tour_frontiers: bool = True
    """Open frontiers (:meth:`_open_frontiers`) compete with the rooms during the tour: the robot looks
    at one when it is nearer (path length x ``tour_frontier_weight``) than the next room's goal, rather
    than coming back for it when the graph is exhausted (128.0 -> 123.0 steps, same success)."""
    tour_frontier_weight: float = 1.0
    finish_min_frontier: int = 5
    """Frontier length (cells) that counts: a doorway (6-7 px), not a shadowed corner."""
    finish_lam: float = 0.05
    """Information-gain weight of the finishing frontiers' reward (C3's ``lam``)."""
    finish_known_share: float = 0.95
    """A room box not measured whole hides the frontiers inside it only once this share of it is known
    (exact rooms always): a box the network drew over unseen space does not end the exploration."""
    finish_edge_px: float = 0.0
    """Frontiers this far inside the edge of a room box not measured whole still count. Validation plans:
    0 px 123.0 steps at success 0.992, 1 px 130.6 at 0.997, 3 px 133.1 at 1.000."""
    final_refine: bool = True
    """The final map is the graph checked once against the whole accumulated map
    (:meth:`boxmap.mapping.topo.TopoGraph.consolidated`): rooms seen whole become exact, measured openings
    doors (validation: SSIM 0.941 -> 0.983, Hamming 3.3% -> 0.9%). False: the graph as the last crop
    prediction left it."""
    final_kwargs: dict = field(default_factory=dict)
    """Keywords of :meth:`~boxmap.mapping.topo.TopoGraph.consolidated` (e.g. ``max_boxes``, ``coverage``)."""
    memory: str = "graph"
    """What M1 counts: ``"graph"`` (Ĝ^topo bytes) or ``"grid"`` (the accumulated map, Hybrid)."""
    name: str = "greedy"

    def __post_init__(self) -> None:
        if self.planner not in ("greedy", "rh"):
            raise ValueError(f"planner must be 'greedy' or 'rh', got {self.planner!r}")
        if self.input_mode not in ("graph", "occupancy"):
            raise ValueError(f"input_mode must be 'graph' or 'occupancy', got {self.input_mode!r}")
        self._pred = None

    # --- episode hooks ---------------------------------------------------------------------------------
    def reset(self, world, rng) -> None:
        if self.predictor is None:
            raise ValueError(f"strategy {self.name}: no predictor (pass a model predictor or 'oracle')")
        if isinstance(self.predictor, str):
            if self.predictor != "oracle":
                raise ValueError(f"unknown predictor {self.predictor!r}")

            self._pred = OraclePredictor(world)
        else:
            self._pred = self.predictor
        self.world = world
        self.topo = TopoGraph(tuple(world.occupancy.shape), **self.topo_kwargs)
        self._prev_grid = np.zeros(world.occupancy.shape, np.uint8)
        self._abandoned: list[np.ndarray] = []
        self._tries: list[tuple[np.ndarray, str]] = []
        self._grid_bytes = int(world.occupancy.size)
        self._grid = None

    def memory_bytes(self) -> int:
        return self._grid_bytes if self.memory == "grid" else self.topo.memory_bytes

    def final_graph(self) -> TopoGraph:
        """Ĝ^topo at the end of the episode (consolidated on the accumulated map with ``final_refine``)."""
        if self.final_refine and self._grid is not None:
            return self.topo.consolidated(self._grid, **self.final_kwargs)
        return self.topo

    def map_estimate(self) -> np.ndarray:
        """The final map this method can reconstruct: the rendering of :meth:`final_graph`."""
        return self.final_graph().render()

    # --- the step --------------------------------------------------------------------------------------
    def model_input(self, state: EpisodeState) -> np.ndarray:
        base = self.topo.render() if self.input_mode == "graph" else self._prev_grid
        return network_input(base, state.last_local, state.robot.cell)

    def boxes_visited(self, boxes: list[np.ndarray], poses, grid: np.ndarray | None = None) -> list[bool]:
        """Per box of one room: measured from inside it, or (the room entered) seen for ``seen_share``."""
        inside = [any(point_in_box((c + 0.5, r + 0.5), b) for (r, c) in poses) for b in boxes]
        if not any(inside) or grid is None or self.seen_share >= 1:
            return inside
        out = []
        for b, v in zip(boxes, inside, strict=True):
            if not v:
                cells = grid[box_cells(b, grid.shape)]
                v = cells.size > 0 and float((cells == FREE).mean()) >= self.seen_share
            out.append(bool(v))
        return out

    def _is_abandoned(self, boxes) -> bool:
        if not self._abandoned:
            return False
        ab = np.array(self._abandoned)
        return any((iou_np(b, ab)[0] >= 0.5).any() for b in boxes)

    def decide(self, state: EpisodeState) -> Decision:
        pose = state.robot.cell
        inputs = self.model_input(state)
        refine = self.refine and not isinstance(self.predictor, str)  # ground truth is never refined
        pred = graph_step(self.topo, self._pred, inputs, pose, state.map.grid, refine, self.refine_kwargs)
        self._prev_grid = state.map.grid.copy()
        self._grid = state.map.grid
        uv = (pose[1] + 0.5, pose[0] + 0.5)
        nav = build_nav(self.topo, uv, alpha=self.alpha)
        box_seen = {}
        for grp in nav.groups:
            flags = self.boxes_visited([self.topo.rooms[k].box for k in grp], state.visited, state.map.grid)
            if self.exact_visited:  # measured whole: a measurement inside shows nothing new
                flags = [f or self.topo.rooms[k].exact for f, k in zip(flags, grp, strict=True)]
            box_seen.update(zip(grp, flags, strict=True))
        # what is left of each room: its boxes not visited yet
        left = [[k for k in grp if not box_seen[k]] for grp in nav.groups]
        boxes_of = [[self.topo.rooms[k].box for k in ks] for ks in left]
        visited = [not ks for ks in left]
        cand = [g for g in range(len(nav.groups)) if not visited[g] and not self._is_abandoned(boxes_of[g])]
        info = self._info(inputs, pred, pose, nav, visited)
        if not cand:
            n_ab = sum(1 for g in range(len(nav.groups)) if not visited[g])
            return self._finish(state, Decision(None, "exhausted" if n_ab else "done", info=info))
        mask = traversable_mask(
            state.map.grid, unknown_traversable=state.config.unknown_traversable,
            inflation_px=state.inflation_px, release_rc=(pose,),
        )
        mask[pose] = True
        costs = dijkstra_costs(mask, pose)
        targets = {g: nav.group_target(g, left[g]) for g in cand}
        past = np.array(state.visited, dtype=float).reshape(-1, 2)
        visited_groups = {g for g in range(len(nav.groups)) if visited[g]}
        unreachable = False
        reach_cost = self._reach_costs(cand, boxes_of, costs)
        tour_f = self._tour_frontier(state, costs, past, [b for g in cand for b in boxes_of[g]]) \
            if self.tour_frontiers else None
        while cand:
            g = self._first(cand, targets, nav, uv, reach_cost)
            box, _ = targets[g]
            goal, how = self._goal_cell(nav, box, boxes_of[g], costs, past, state.map.grid, visited_groups)
            if goal is not None and tour_f is not None and \
                    tour_f[1] * self.tour_frontier_weight < costs[goal]:
                info.update(goal_kind="frontier (on the way)")
                return Decision(tour_f[0], info=info)
            if goal is None:
                if how == "measured":  # only places already measured from: one more changes nothing
                    self._abandoned.extend(boxes_of[g])
                else:
                    unreachable = True
                cand.remove(g)
                continue
            if how == "frontier":  # counted per room (its first box stands for it)
                self._tries.append((boxes_of[g][0], how))
            elif how == "door":
                self._tries.append((self._door_goal, how))
            info.update(goal_room=g, goal_box=box, target=nav.pos[("box", box)],
                        door=self._door_pos(nav, box), goal_kind=how)
            cands = [nav.pos[("box", targets[c][0])][::-1] for c in targets]
            return Decision(goal, candidates=cands, info=info)
        return self._finish(state, Decision(None, "unreachable" if unreachable else "exhausted", info=info))

    def _finish(self, state: EpisodeState, stop: Decision) -> Decision:
        """With no room left to visit, ``finish_frontiers`` sends the robot to the best frontier at least
        ``finish_min_frontier`` cells long that lies outside every room box of the graph, or within
        ``finish_edge_px`` of a box's edge (C3's reward and rules, :func:`.frontier.choose_frontier`): a
        room the network has not predicted is found by looking, and the next prediction puts it in the
        graph. The stop stands when no such frontier is left (or reachable)."""
        if not self.finish_frontiers:
            return stop

        grid = state.map.grid
        frontiers = self._open_frontiers(grid, (), state.visited, self._range_px(state))
        if not frontiers:
            return stop
        rewards = frontier_rewards(grid, frontiers, state.robot.cell, lam=self.finish_lam, radius_px=64.0)
        d = choose_frontier(state, frontiers, rewards, self.revisit_px, info=dict(stop.info or {}))
        if d.goal is None:
            return stop
        d.info.update(goal_kind="frontier (graph exhausted)")
        return d

    def _range_px(self, state) -> float:
        return float(state.config.max_range) / float(self.world.spec.resolution)

    def _tour_frontier(self, state, costs: np.ndarray, past: np.ndarray, unvisited) -> tuple | None:
        """``(cell, path length)`` of the nearest reachable open frontier (:meth:`_open_frontiers`, rooms
        still to visit hiding theirs) not measured from yet, or None."""

        best = None
        for f in self._open_frontiers(state.map.grid, unvisited, state.visited, self._range_px(state)):
            cell = _reachable_cell(f.cells, f.goal, costs)
            if cell is None:
                continue
            if len(past) and np.hypot(*(past - np.array(cell)).T).min() <= self.revisit_px:
                continue
            c = float(costs[cell])
            if best is None or c < best[1]:
                best = (cell, c)
        return best

    def _open_frontiers(self, grid: np.ndarray, unvisited=(), poses=(),
                        range_px: float | None = None) -> list:
        """Frontiers of at least ``finish_min_frontier`` cells that the graph does not explain: not inside
        an exact room, not deeper than ``finish_edge_px`` inside a room box known for
        ``finish_known_share`` (a shadow in a room already seen; new rooms lie beyond the rooms' walls, and
        a doorway not yet seen through is a frontier on a room's edge), and not within ``finish_edge_px``
        of a box in ``unvisited`` (visiting that room will show it). A frontier where the laser ran out of
        range (within 3 px of ``range_px`` from every pose of ``poses``) is open space, whatever the boxes
        say, unless a room measured whole holds it."""

        frontiers = find_frontiers(grid, min_size=self.finish_min_frontier)
        m = self.finish_edge_px
        rooms = list(self.topo.rooms.values())
        known = [float((grid[box_cells(r.box, grid.shape)] != UNKNOWN).mean()) if not r.exact else 1.0
                 for r in rooms]
        pending = [np.asarray(b, dtype=np.float64) + np.array([-m, -m, m, m]) for b in unvisited]
        far = np.array(poses, dtype=np.float64).reshape(-1, 2)

        def out_of_range(f) -> bool:
            if range_px is None or not len(far):
                return False
            d = np.hypot(*(f.cells[:, None, :].astype(np.float64) - far[None]).transpose(2, 0, 1))
            return bool((d.min(axis=1) >= range_px - 3.0).any())

        def hidden(f) -> bool:
            uv = (f.goal[1] + 0.5, f.goal[0] + 0.5)
            if any(point_in_box(uv, b) for b in pending):
                return True
            if any(r.exact and point_in_box(uv, r.box) for r in rooms):
                return True
            if out_of_range(f):
                return False
            for r, kn in zip(rooms, known, strict=True):
                if not r.exact and point_in_box(uv, r.box + np.array([m, m, -m, -m])):
                    if kn >= self.finish_known_share:
                        return True
            return False

        return [f for f in frontiers if not hidden(f)]

    @staticmethod
    def _reach_costs(cand, boxes_of, costs: np.ndarray) -> dict[int, float]:
        """Per candidate room: the path length on the accumulated map to its nearest reachable cell (inf)."""
        out = {}
        for g in cand:
            m = np.full(costs.shape, np.inf)
            for b in boxes_of[g]:
                sl = box_cells(b, costs.shape)
                m[sl] = costs[sl]
            out[g] = float(m.min()) if m.size else np.inf
        return out

    def _first(self, cand, targets, nav, uv, reach_cost=None) -> int:
        """The next room: nav distances (C1) or the first room of the best tour (C2). A room that Ĝ^nav
        does not connect (a door the network missed) costs its path length on the accumulated map when
        it can be reached there, else ``BIG`` plus its straight-line distance (tried last)."""
        reach_cost = reach_cost or {}

        def cost(g):
            box, d = targets[g]
            if np.isfinite(d):
                return d
            if np.isfinite(reach_cost.get(g, np.inf)):
                return reach_cost[g]
            p = nav.pos[("box", box)]
            return BIG + float(np.hypot(p[0] - uv[0], p[1] - uv[1]))

        if self.planner == "greedy" or len(cand) == 1:
            return min(cand, key=lambda g: (cost(g), g))
        boxes = [targets[g][0] for g in cand]
        d = np.zeros((len(cand) + 1, len(cand) + 1))
        d[0, 1:] = [cost(g) for g in cand]
        d[1:, 0] = d[0, 1:]
        d[1:, 1:] = nav.distance_matrix(boxes)
        order, _ = best_tour(d, self.max_exact)
        return cand[order[0] - 1]

    def _goal_cell(self, nav, box: int, boxes, costs: np.ndarray, past: np.ndarray, grid: np.ndarray,
                   visited_groups: set[int]):
        """``(cell, kind)``: where to measure next for the unvisited ``boxes`` of a room (target: the position
        of ``box`` on Ĝ^nav).

        In order: the reachable cell inside the boxes nearest to the target (``"room"``); the reachable cell
        in a door box on the Ĝ^nav path to the room that leads to a room not visited yet, the last such door
        on the path first (``"door"``: the measurement there shows what lies behind it); the reachable
        frontier cell (free, next to unknown) nearest to the target (``"frontier"``). Cells within
        ``revisit_px`` of a past measurement are skipped, a door is approached once, the frontier fallback
        ``max_frontier_tries`` times per room. ``(None, "measured")`` when only such spent options were
        found, ``(None, "unreachable")`` when nothing is reachable.
        """
        h, w = costs.shape
        reach = np.isfinite(costs)
        fresh = np.ones((h, w), bool)
        if len(past):
            rr, cc = np.mgrid[0:h, 0:w]
            for r, c in past:
                fresh &= (rr - r) ** 2 + (cc - c) ** 2 > self.revisit_px**2
        target = nav.pos[("box", box)]
        tr, tc = float(target[1]) - 0.5, float(target[0]) - 0.5
        spent = False

        def nearest(mask):
            nonlocal spent
            ok = mask & reach
            if not ok.any():
                return None
            if not (ok & fresh).any():
                spent = True
                return None
            rr_, cc_ = np.nonzero(ok & fresh)
            k = int(np.argmin((rr_ - tr) ** 2 + (cc_ - tc) ** 2))
            return (int(rr_[k]), int(cc_[k]))

        cell = None
        if self.junction_goals and len(boxes) >= 2:
            # two unvisited boxes of one room (an L or T): a measurement where they cross is inside both
            both = np.zeros((h, w), bool)
            for i in range(len(boxes)):
                for j in range(i + 1, len(boxes)):
                    a, b = boxes[i], boxes[j]
                    inter = (max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3]))
                    if inter[2] > inter[0] and inter[3] > inter[1]:
                        both[box_cells(inter, (h, w))] = True
            was_spent = spent
            cell = nearest(both)
            spent = was_spent
        inside = np.zeros((h, w), bool)
        for b in boxes:
            inside[box_cells(b, (h, w))] = True
        if cell is None:
            cell = nearest(inside)
        if cell is not None:
            return cell, "room"
        for node in reversed(nav.path_from_robot(("box", box))):
            if not (isinstance(node, tuple) and node[0] == "door"):
                continue
            door = self.topo.doors[node[1]]
            if all(nav.group_of[r] in visited_groups for r in door.rooms):
                continue  # both sides already visited: nothing new behind it
            if self._n_tries([door.box], "door"):
                spent = True
                continue
            m = np.zeros((h, w), bool)
            db = door.box
            m[box_cells((db[0] - 1, db[1] - 1, db[2] + 1, db[3] + 1), (h, w))] = True
            cell = nearest(m)
            if cell is not None:
                self._door_goal = db
                return cell, "door"
        if self._n_tries(boxes, "frontier") >= self.max_frontier_tries:
            return None, "measured"
        fr = frontier_cells(grid)
        if self.frontier_near_px is not None:  # a frontier far from the room does not show it
            e = float(self.frontier_near_px)
            near = np.zeros((h, w), bool)
            for b in boxes:
                near[box_cells((b[0] - e, b[1] - e, b[2] + e, b[3] + e), (h, w))] = True
            fr &= near
        cell = nearest(fr)
        if cell is not None:
            return cell, "frontier"
        return None, "measured" if spent else "unreachable"

    def _n_tries(self, boxes, kind: str) -> int:
        """How many ``kind`` goals were issued for this room ("frontier") or door ("door"), matched by IoU."""
        prev = [b for b, k in self._tries if k == kind]
        if not prev:
            return 0
        prev = np.array(prev)
        return int(max((iou_np(b, prev)[0] >= 0.4).sum() for b in boxes))

    def _door_pos(self, nav, box):
        d = nav.nearest_door(box)
        return nav.pos.get(("door", d)) if d is not None else None

    def _info(self, inputs, pred, pose, nav, visited) -> dict:
        """What the Fig. 4-like progression draws (the graph is copied: it changes at every step)."""
        t = self.topo
        return {
            "kind": "topo",
            "inputs": inputs,
            "pred_rooms": np.asarray(pred.room_boxes, np.float32).copy(),
            "pred_doors": np.asarray(pred.door_boxes, np.float32).copy(),
            "rooms": {k: r.box.copy() for k, r in t.rooms.items()},
            "doors": {k: (d.box.copy(), d.rooms, d.open) for k, d in t.doors.items()},
            "groups": nav.groups,
            "visited": visited,
            "nav_pos": dict(nav.pos),
            "nav_edges": list(nav.graph.edges()),
            "render": t.render(),
        }
