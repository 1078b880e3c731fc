"""Ĝ^nav: door nodes on their room pair, doors of a room joined, interpolated positions, the robot node."""

import numpy as np
import pytest

from boxmap.geometry.pixel_boxes import box_center
from boxmap.mapping import ROBOT, build_nav
from boxmap.mapping.predictors import OraclePredictor
from boxmap.mapping.topo import TopoGraph


@pytest.fixture(scope="module")
def topo(world_of):
    w = world_of(1_100_000, 5)
    t = TopoGraph(w.occupancy.shape)
    t.update(OraclePredictor(w).predict(None, (40, 50)), (40, 50), check_map=w.occupancy)
    return w, t


def test_structure(topo):
    w, t = topo
    robot_uv = (50.5, 40.5)
    nav = build_nav(t, robot_uv, alpha=0.5)
    g = nav.graph
    groups = nav.group_of
    for k, d in t.doors.items():
        a, b = d.rooms
        assert g.has_edge(("door", k), ("box", a)) and g.has_edge(("door", k), ("box", b))
    # doors of one room are joined
    for k1, d1 in t.doors.items():
        for k2, d2 in t.doors.items():
            if k1 < k2 and {groups[r] for r in d1.rooms} & {groups[r] for r in d2.rooms}:
                assert g.has_edge(("door", k1), ("door", k2))
    # boxes of a multi-box room are joined without door
    for a, b in t.same_room_edges():
        assert g.has_edge(("box", a), ("box", b))
    # the robot is joined to the box it stands in
    inside = [k for k, r in t.rooms.items() if r.box[0] <= 50.5 < r.box[2] and r.box[1] <= 40.5 < r.box[3]]
    assert inside and all(g.has_edge(ROBOT, ("box", k)) for k in inside)
    # connected plan: every box reachable on the graph
    d = nav.dist_from_robot()
    assert all(np.isfinite(d[("box", k)]) for k in t.rooms)


def test_room_positions_interpolate_centroid_to_entry_door(topo):
    w, t = topo
    robot_uv = (50.5, 40.5)
    for alpha in (0.0, 0.5, 1.0):
        nav = build_nav(t, robot_uv, alpha=alpha)
        for k, e in nav.entry_door.items():
            c = box_center(t.rooms[k].box)
            p = np.array(nav.pos[("box", k)])
            if e is None:
                np.testing.assert_allclose(p, c)
            else:
                np.testing.assert_allclose(p, c + alpha * (box_center(t.doors[e].box) - c))
    nav = build_nav(t, robot_uv, alpha=0.5)
    assert any(e is not None for e in nav.entry_door.values())


def test_a_path_through_a_door_of_the_robots_room_names_the_door():
    """The robot's edge to a box beyond a door of its room stands for robot -> door -> box: the path says
    so, so a strategy looking for the door on the way finds it."""
    t = TopoGraph((60, 100))
    a = t.add_room((4, 4, 48, 56))
    b = t.add_room((50, 4, 96, 56))
    t.add_door((47, 20, 51, 28), (a, b))
    nav = build_nav(t, (44.5, 40.5), alpha=0.5)
    assert nav.graph.has_edge(ROBOT, ("box", b))  # the shortcut of the extended Ĝ^nav
    path = nav.path_from_robot(("box", b))
    assert [n for n in path if isinstance(n, tuple) and n[0] == "door"], path
    assert path[0] == ROBOT and path[-1] == ("box", b)
    assert nav.nearest_door(b) is not None
