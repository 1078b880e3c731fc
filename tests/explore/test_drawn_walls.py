"""A wall the rendered graph draws where the scan saw free space reach a box's edge and no wall
(:func:`boxmap.explore.strategies.views.drawn_walls_at_scan`): the doorway seen at a grazing angle under a
box the network drew over it, which the ``open_drawn_walls`` setting keeps open."""

import numpy as np

from boxmap.explore.strategies.graph_frontiers import open_frontiers
from boxmap.explore.strategies.views import decision_views, drawn_walls_at_scan
from boxmap.mapping.topo import TopoGraph
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN

BOX = [4, 10, 40, 30]  # x0, y0, x1, y1: columns 4-40, rows 10-30
GAP = range(12, 19)  # columns of a doorway in the box's top wall


def _scene(gap_seen_as_wall: bool, seen_through: bool = True):
    """A graph of one room and a scan taken inside it. The box's top row is the room's wall (the network's
    box one pixel too tall): the scan measures it in row 10 but at the doorway, which it sees free, and
    one ray gets through to a cell of row 9 (``seen_through``); the rendering draws the box's wall ring
    in row 9 over the doorway."""
    topo = TopoGraph((50, 50))
    topo.add_room(BOX)
    render = topo.render()
    scan = np.full((50, 50), UNKNOWN, np.uint8)
    scan[10:31, 3:41] = OCCUPIED  # the side and bottom walls where the ring is drawn
    scan[11:30, 4:40] = FREE
    scan[10, list(GAP)] = OCCUPIED if gap_seen_as_wall else FREE
    if seen_through:
        scan[9, GAP.start] = FREE
    return topo, render, scan


def test_only_the_drawn_wall_beyond_the_doorway_is_opened():
    topo, render, scan = _scene(gap_seen_as_wall=False)
    opened = drawn_walls_at_scan(render, scan)
    rows, cols = np.nonzero(opened)
    assert len(rows) >= len(GAP) - 2  # the doorway's width, give or take its corners
    assert set(cols.tolist()) <= set(range(GAP.start - 1, GAP.stop + 1))
    assert (render[opened] == OCCUPIED).all() and (scan[opened] == UNKNOWN).all()
    _, render, walled = _scene(gap_seen_as_wall=True, seen_through=False)
    assert not drawn_walls_at_scan(render, walled).any()  # a measured wall: nothing is the graph's guess
    _, render, grazed = _scene(gap_seen_as_wall=False, seen_through=False)
    assert not drawn_walls_at_scan(render, grazed).any()  # no ray beyond the drawn wall: a wall grazed along


def test_a_facing_frontier_is_not_hidden_by_the_known_box_it_lies_in():
    topo, render, scan = _scene(gap_seen_as_wall=False)
    views = decision_views("paper", None, scan, render, True, True, open_drawn_walls=True)
    kw = dict(min_size=3, edge_px=0.0, known_share=0.95)
    assert open_frontiers(topo, views.frontiers, found=views.found_frontiers(3), **kw) == []
    facing = views.facing_frontiers(3)
    assert len(facing) == 1 and set(facing[0].cells[:, 1].tolist()) <= set(GAP)
    kept = open_frontiers(topo, views.frontiers, found=views.found_frontiers(3), facing=facing, **kw)
    assert [f.goal for f in kept] == [facing[0].goal]
    plain = decision_views("paper", None, scan, render, True, True)
    assert plain.opened is None and plain.facing_frontiers(3) == []
