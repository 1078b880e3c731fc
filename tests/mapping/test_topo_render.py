"""Walls between the rooms of a rendered graph (``TopoGraph.room_walls``,
:mod:`boxmap.mapping.topo_render`): where two rooms' boxes meet the rendering draws a wall, not in an open
door, and not between the boxes of one room."""

import numpy as np

from boxmap.mapping.topo import TopoGraph
from boxmap.mapping.topo_render import room_labels, room_walls
from boxmap.world.grid import FREE, OCCUPIED

SHAPE = (30, 44)
LEFT, RIGHT = [2, 2, 20, 20], [20, 2, 38, 20]  # two rooms whose boxes touch at u = 20 (no wall between)


def test_two_rooms_whose_boxes_touch_get_a_wall_between_them_but_in_their_door():
    plain = TopoGraph.from_boxes(SHAPE, [LEFT, RIGHT], room_walls=False).render()
    assert (plain[2:20, 19:21] == FREE).all()  # the union of the boxes: no wall between the rooms
    walled = TopoGraph.from_boxes(SHAPE, [LEFT, RIGHT], room_walls=True).render()
    assert (walled[2:20, 20] == OCCUPIED).all() and (walled[2:20, 19] == FREE).all()
    assert ((walled == FREE) == (plain == FREE)).sum() == plain.size - 18  # that column and nothing else
    door = TopoGraph.from_boxes(SHAPE, [LEFT, RIGHT], door_boxes=[[18, 8, 22, 14]], door_rooms=[[0, 1]],
                                room_walls=True).render()
    assert (door[8:14, 20] == FREE).all() and (door[2:8, 20] == OCCUPIED).all()


def test_the_boxes_of_one_room_and_a_lone_box_get_no_wall():
    g = TopoGraph.from_boxes(SHAPE, [[2, 2, 24, 20], [18, 2, 38, 20]], room_walls=True)
    assert len(g.room_groups()) == 1  # overlapping in free space: one L- or T-shaped room
    assert not room_walls(g, SHAPE).any()
    lone = TopoGraph.from_boxes(SHAPE, [LEFT], room_walls=True)
    assert (lone.render() == TopoGraph.from_boxes(SHAPE, [LEFT], room_walls=False).render()).all()


def test_a_smaller_box_owns_its_overlap_with_a_larger_room():
    big, small = [2, 2, 38, 20], [26, 8, 38, 20]  # a box over two rooms, and the smaller room inside it
    g = TopoGraph.from_boxes(SHAPE, [big, small], room_walls=True)
    if len(g.room_groups()) == 1:  # free-space overlap makes them one room without a map to check
        g.same_room = set()
    lab = room_labels(g, SHAPE)
    assert len(np.unique(lab[8:20, 26:38])) == 1 and lab[10, 30] != lab[3, 10]
    wall = room_walls(g, SHAPE)
    assert wall[8:20, 26].all() and wall[8, 26:38].all()  # the small room's left and top edges
