"""The remembered frontiers of the paper protocol (:mod:`boxmap.explore.strategies.frontier_memory`): which
ones a room box explains, and which cells of a scan's frontier count as 'the laser ran out of range'."""

import numpy as np

from boxmap.explore.strategies.frontier_memory import hypothesis_frontiers, scan_range_frontiers
from boxmap.explore.strategies.graph_frontiers import open_frontiers, unseen_where_standing
from boxmap.mapping.topo import TopoGraph
from boxmap.pathing import Frontier, find_frontiers
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN


def _frontier(cells) -> Frontier:
    return Frontier.of_cells(np.array(cells))


def test_of_cells_matches_what_find_frontiers_builds():
    grid = np.full((30, 30), UNKNOWN, np.uint8)
    grid[5:20, 4:25] = FREE
    for f in find_frontiers(grid, min_size=1):
        g = Frontier.of_cells(f.cells)
        assert g.goal == f.goal and g.size == f.size and np.allclose(g.centroid, f.centroid)
        assert tuple(g.goal) in {tuple(c) for c in f.cells.tolist()}


def test_a_remembered_frontier_in_a_box_measured_near_it_is_explained_even_in_a_long_box():
    topo = TopoGraph((100, 120))
    topo.add_room([10, 10, 100, 40])  # 90 x 30 px: its diagonal (94.9) beyond a 60 px laser
    grid = np.full((100, 120), FREE, np.uint8)  # nothing open on the current view
    near = _frontier([[20, 30 + i] for i in range(6)])  # 10-25 px from the pose, inside the box
    far = _frontier([[20, 95 + i] for i in range(3)])  # 75+ px from the pose: the laser never got there

    def left(pose):
        fs = open_frontiers(topo, grid, min_size=3, edge_px=0.0, known_share=0.95, poses=[pose],
                            range_px=60.0, extra=[near, far])
        return sorted(int(f.goal[1]) for f in fs)

    assert left((25, 20)) == [96]  # measured from inside: the near one was in reach and seen, not the far one
    assert left((60, 20)) == [int(near.goal[1]), 96]  # a pose outside the box explains neither


def test_scan_range_frontiers_keep_only_the_cells_where_the_laser_ran_out():
    local = np.full((120, 120), UNKNOWN, np.uint8)
    pose = (60, 20)
    rr, cc = np.mgrid[:120, :120]
    d = np.hypot(rr - pose[0], cc - pose[1])
    local[(d <= 50) & (np.abs(rr - pose[0]) <= 8)] = FREE  # a corridor running on out of a 50 px range
    fs = scan_range_frontiers(local, pose, 50.0, min_size=3)
    assert len(fs) == 1
    f = fs[0]
    dist = np.hypot(*(f.cells - np.array(pose)).T)
    assert (dist >= 47.0).all()  # only the arc at the range, not the corridor's sides
    assert np.hypot(*(np.array(f.goal) - np.array(pose))) >= 47.0
    assert f.size >= 10  # the corridor's width
    local[(d > 30)] = UNKNOWN  # seen only 30 px far: nothing ran out of a 50 px laser
    assert scan_range_frontiers(local, pose, 50.0, min_size=3) == []


def test_frontiers_only_a_predicted_room_explains_are_remembered_and_open_once_it_goes():
    entered, predicted = [4, 4, 40, 40], [44, 4, 80, 40]
    in_entered = _frontier([[20, 10 + i] for i in range(5)])
    in_predicted = _frontier([[30, 50 + i] for i in range(5)])
    outside = _frontier([[60, 10 + i] for i in range(5)])
    poses = [(20, 20)]  # a measurement inside the first box only
    hyp = hypothesis_frontiers([in_entered, in_predicted, outside], [entered, predicted], poses)
    assert hyp == [in_predicted]
    grid = np.full((100, 120), FREE, np.uint8)  # the rendered graph shows no frontier of its own

    def left(rooms, unvisited):
        topo = TopoGraph((100, 120))
        for b in rooms:
            topo.add_room(b)
        fs = open_frontiers(topo, grid, min_size=3, edge_px=0.0, known_share=0.95, unvisited=unvisited,
                            poses=poses, range_px=60.0, extra=hyp)
        return [f for f in fs if f is in_predicted]

    assert left([entered, predicted], [predicted]) == []  # hidden while the room is still to visit
    assert left([entered], []) == [in_predicted]  # the prediction dropped the room: open again


def test_the_fringe_rule_explains_a_strip_beside_a_measured_room_and_nothing_else():
    """``fringe_px``: a frontier just outside a box a measurement was taken in, and seen from there, is
    explained; one beyond ``fringe_px``, one beside a box nobody measured in, or one out of the laser's range
    of the pose inside stays open; off at 0."""
    topo = TopoGraph((100, 120))
    topo.add_room([10, 10, 50, 40])  # x 10-50, y 10-40 (u, v = column, row)
    topo.add_room([70, 10, 110, 40])  # no measurement inside
    grid = np.full((100, 120), FREE, np.uint8)
    strip = _frontier([[42, 20 + i] for i in range(5)])  # rows just below the first box's edge (v = 40)
    beyond = _frontier([[50, 20 + i] for i in range(5)])  # 10 px below it
    other = _frontier([[42, 80 + i] for i in range(5)])  # just below the second box
    pose = (25, 25)

    def left(fringe_px, range_px=60.0):
        fs = open_frontiers(topo, grid, min_size=3, edge_px=0.0, known_share=0.95, poses=[pose],
                            range_px=range_px, extra=[strip, beyond, other], fringe_px=fringe_px)
        return sorted((int(f.goal[0]), int(f.goal[1])) for f in fs)

    everything = sorted((int(f.goal[0]), int(f.goal[1])) for f in (strip, beyond, other))
    assert left(0.0) == everything
    assert left(3.0) == sorted((int(f.goal[0]), int(f.goal[1])) for f in (beyond, other))
    assert left(3.0, range_px=15.0) == everything  # the strip lies beyond the laser's reach from the pose


def test_the_scan_frontiers_in_the_box_the_robot_stands_in_count_while_the_scan_sees_too_little_of_it():
    """The network's box runs past a wall the scan saw at a grazing angle (a dotted line, the doorway below
    it unseen): on M̂_topo ⊕ M_laser the box draws free space there and shows no frontier. The scan's own
    frontiers inside the box the robot stands in count while the scan knows less than the share asked."""
    scan = np.full((40, 70), UNKNOWN, np.uint8)
    scan[4:18, 4:62] = FREE  # what the scan saw: the room down to its dotted far wall at row 18
    scan[3, 3:63] = scan[3:18, 3] = scan[3:18, 62] = OCCUPIED  # the other three walls, seen whole
    scan[18, 4:62:3] = OCCUPIED  # dots every third cell, unknown between them below
    here = [4, 4, 62, 22]  # the network's box, 4 rows past the wall
    elsewhere = [4, 24, 62, 36]  # a box the robot does not stand in
    seen = find_frontiers(scan, min_size=1)
    below = [f for f in seen if f.goal[0] >= 17]
    assert below  # the gaps between the dots border the unknown beyond the wall
    pose = (10, 30)
    got = unseen_where_standing(seen, [here, elsewhere], pose, scan, known_share=0.95)
    assert got and all(f.goal[0] >= 17 for f in got)  # known: 14 of its 18 rows, a third of one
    assert unseen_where_standing(seen, [here], pose, scan, known_share=0.75) == []  # ... which passes 0.75
    assert unseen_where_standing(seen, [elsewhere], pose, scan, known_share=0.95) == []
    assert unseen_where_standing(seen, [here], (30, 30), scan, known_share=0.95) == []  # not standing in it


def test_a_frontier_beyond_the_reachable_map_is_looked_at_from_near_it():
    from boxmap.explore.strategies.frontier import reachable_cell

    costs = np.full((10, 10), np.inf)
    costs[:, :4] = 1.0  # A* reaches columns 0-3 only
    cells = np.array([[5, 6], [6, 6]])  # a frontier two columns beyond
    assert reachable_cell(cells, (5, 6), costs) is None
    assert reachable_cell(cells, (5, 6), costs, near_px=1) is None
    assert reachable_cell(cells, (5, 6), costs, near_px=3) == (5, 3)
