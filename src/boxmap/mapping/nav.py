"""The planning graph Ĝ^nav (paper §V.A) built from Ĝ^topo and the robot position.

Nodes (positions in world continuous pixels ``(u, v)``):

* ``("door", k)`` for every open door, at the door box centre, joined to the two room boxes it connects
  (step 1 of §V.A);
* doors of the same room (same multi-box group) are joined to each other (step 2);
* ``("box", i)`` for every room box, at the point interpolated between the box centroid ``c`` and its
  associated door ``d``: ``c + alpha * (d - c)`` (step 3). The associated door of a box is the one of its
  doors the robot reaches first (shortest path on the door subgraph), i.e. the door it would enter by;
  a box without a door sits at its centroid. ``alpha = 0`` is the centroid, ``alpha = 1`` the door;
* boxes of one multi-box room are joined to each other (the edges without door of Ĝ^topo);
* ``"robot"``, joined to the box(es) it stands in, to the doors of its room and to the neighbouring boxes
  through those doors (the extended Ĝ^nav of Fig. 5c). A robot inside no box (a doorway, a box the network
  missed) is joined to the door it stands in, else to the nearest box.

Edge weights are Euclidean lengths in pixels (robot-neighbour edges: robot -> door -> box), so shortest
paths on Ĝ^nav estimate travel lengths through doors.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from boxmap.geometry.pixel_boxes import box_center, point_box_distance, point_in_box
from boxmap.mapping.topo import TopoGraph

ROBOT = "robot"


def _d(a, b) -> float:
    return float(np.hypot(a[0] - b[0], a[1] - b[1]))


@dataclass
class NavGraph:
    """Ĝ^nav and what the strategies read from it."""

    graph: nx.Graph
    pos: dict
    groups: list[list[int]]
    group_of: dict[int, int]
    robot_groups: set[int]
    entry_door: dict[int, int | None] = field(default_factory=dict)
    _dist: dict | None = None

    def dist_from_robot(self) -> dict:
        if self._dist is None:
            self._dist = nx.single_source_dijkstra_path_length(self.graph, ROBOT, weight="weight")
        return self._dist

    def path_from_robot(self, node) -> list:
        """The shortest Ĝ^nav path from the robot to ``node``; a robot -> box edge through a door of the
        robot's room is spelled out (robot, door, box), so the door it passes is on the path."""
        try:
            path = nx.dijkstra_path(self.graph, ROBOT, node, weight="weight")
        except nx.NetworkXNoPath:
            return []
        via = self.graph.edges[path[0], path[1]].get("via") if len(path) > 1 else None
        return path[:1] + [via] + path[1:] if via is not None else path

    def group_target(self, gi: int, boxes=None) -> tuple[int, float]:
        """``(box id, nav distance)`` of the box of room ``gi`` (among ``boxes``, default all) nearest to the
        robot (inf: unreachable)."""
        dist = self.dist_from_robot()
        boxes = list(boxes) if boxes else self.groups[gi]
        best, bd = boxes[0], np.inf
        for k in boxes:
            v = dist.get(("box", k), np.inf)
            if v < bd:
                best, bd = k, v
        return best, float(bd)

    def distance_matrix(self, boxes: list[int]) -> np.ndarray:
        """Shortest nav lengths between ``("box", i)`` nodes ``[n, n]`` (inf where disconnected)."""
        n = len(boxes)
        out = np.full((n, n), np.inf)
        for a, ka in enumerate(boxes):
            d = nx.single_source_dijkstra_path_length(self.graph, ("box", ka), weight="weight")
            for b, kb in enumerate(boxes):
                out[a, b] = d.get(("box", kb), np.inf)
        return out

    def nearest_door(self, box: int):
        """The door a path from the robot to ``box`` passes last (the door it enters by), or None."""
        path = self.path_from_robot(("box", box))
        doors = [n[1] for n in path if isinstance(n, tuple) and n[0] == "door"]
        if doors:
            return doors[-1]
        return self.entry_door.get(box)


@dataclass
class _Layout:
    """What every step of :func:`build_nav` reads: the robot, the boxes, the open doors and their rooms."""

    robot_uv: tuple[float, float]
    groups: list[list[int]]
    group_of: dict[int, int]
    boxes: dict[int, np.ndarray]
    doors: dict
    dpos: dict
    door_groups: dict[int, set[int]]
    inside: list[int]
    """Boxes the robot stands in (the nearest box when it is in no box and no door)."""
    in_door: list[int]
    robot_groups: set[int]

    def robot_door(self, k: int) -> bool:
        """Whether door ``k`` is one of the robot's room or the one it stands in."""
        return bool(self.door_groups[k] & self.robot_groups or k in self.in_door)

    def door_door_edges(self):
        """Pairs of doors of one room (step 2), in a fixed order."""
        dk = sorted(self.doors)
        for i, a in enumerate(dk):
            for b in dk[i + 1:]:
                if self.door_groups[a] & self.door_groups[b]:
                    yield a, b


def build_nav(topo: TopoGraph, robot_uv, alpha: float = 0.5, robot_margin_px: float = 1.0) -> NavGraph:
    """Ĝ^nav of ``topo`` with the robot at continuous pixel ``robot_uv`` (see the module docstring)."""
    lay = _layout(topo, robot_uv, robot_margin_px)
    pos, entry = _positions(lay, _door_distances(lay), alpha)
    g = nx.Graph()
    for n, p in pos.items():
        g.add_node(n, pos=p)
    for k, d in lay.doors.items():
        for r in d.rooms:
            g.add_edge(("door", k), ("box", r), weight=_d(pos[("door", k)], pos[("box", r)]))
    for a, b in lay.door_door_edges():
        g.add_edge(("door", a), ("door", b), weight=_d(lay.dpos[a], lay.dpos[b]))
    for a, b in topo.same_room_edges():
        g.add_edge(("box", a), ("box", b), weight=_d(pos[("box", a)], pos[("box", b)]))
    _join_robot(g, lay, pos)
    return NavGraph(g, pos, lay.groups, lay.group_of, lay.robot_groups, entry)


def _layout(topo: TopoGraph, robot_uv, robot_margin_px: float) -> _Layout:
    """The open doors between stored boxes, the rooms they join, and where the robot is."""
    robot_uv = (float(robot_uv[0]), float(robot_uv[1]))
    groups = topo.room_groups()
    group_of = {k: gi for gi, grp in enumerate(groups) for k in grp}
    boxes = {k: r.box for k, r in topo.rooms.items()}
    doors = {k: d for k, d in topo.doors.items() if d.open and d.rooms[0] in boxes and d.rooms[1] in boxes}
    dpos = {k: box_center(d.box) for k, d in doors.items()}
    door_groups = {k: {group_of[d.rooms[0]], group_of[d.rooms[1]]} for k, d in doors.items()}
    inside = [k for k, b in boxes.items() if point_in_box(robot_uv, b, robot_margin_px)]
    in_door = [k for k, d in doors.items() if point_in_box(robot_uv, d.box, robot_margin_px)]
    if not inside and not in_door and boxes:
        inside = [min(boxes, key=lambda k: point_box_distance(robot_uv, boxes[k]))]
    robot_groups = {group_of[k] for k in inside}
    return _Layout(robot_uv, groups, group_of, boxes, doors, dpos, door_groups, inside, in_door, robot_groups)


def _door_distances(lay: _Layout) -> dict:
    """Shortest lengths from the robot to each door on the door subgraph: which door it reaches first."""
    ga = nx.Graph()
    ga.add_node(ROBOT)
    for k in lay.doors:
        ga.add_node(k)
        if lay.robot_door(k):
            ga.add_edge(ROBOT, k, weight=_d(lay.robot_uv, lay.dpos[k]))
    for a, b in lay.door_door_edges():
        ga.add_edge(a, b, weight=_d(lay.dpos[a], lay.dpos[b]))
    return nx.single_source_dijkstra_path_length(ga, ROBOT, weight="weight")


def _positions(lay: _Layout, dist_a: dict, alpha: float) -> tuple[dict, dict[int, int | None]]:
    """Node positions (step 3: a box at ``c + alpha (d - c)`` towards its entry door ``d``, at its centroid
    without one or in the robot's room) and each box's entry door."""
    pos: dict = {ROBOT: lay.robot_uv}
    entry: dict[int, int | None] = {}
    for k, b in lay.boxes.items():
        c = box_center(b)
        own = [d for d, door in lay.doors.items() if k in door.rooms]
        if not own or lay.group_of[k] in lay.robot_groups:
            entry[k] = None
            pos[("box", k)] = (float(c[0]), float(c[1]))
            continue
        e = min(own, key=lambda d: (dist_a.get(d, np.inf), _d(lay.robot_uv, lay.dpos[d])))
        entry[k] = e
        p = c + alpha * (lay.dpos[e] - c)
        pos[("box", k)] = (float(p[0]), float(p[1]))
    for k in lay.doors:
        pos[("door", k)] = (float(lay.dpos[k][0]), float(lay.dpos[k][1]))
    return pos, entry


def _join_robot(g: nx.Graph, lay: _Layout, pos: dict) -> None:
    """The robot node's edges: to the boxes it stands in, to the doors of its room (or the one it stands
    in) and, through them, to the boxes beyond (robot -> door -> box)."""
    for k in lay.inside:
        g.add_edge(ROBOT, ("box", k), weight=_d(lay.robot_uv, pos[("box", k)]))
    for k in lay.doors:
        if lay.robot_door(k):
            w = _d(lay.robot_uv, lay.dpos[k])
            g.add_edge(ROBOT, ("door", k), weight=w)
            for r in lay.doors[k].rooms:
                if lay.group_of[r] not in lay.robot_groups:
                    w2 = w + _d(lay.dpos[k], pos[("box", r)])
                    if not g.has_edge(ROBOT, ("box", r)) or g.edges[ROBOT, ("box", r)]["weight"] > w2:
                        g.add_edge(ROBOT, ("box", r), weight=w2, via=("door", k))
