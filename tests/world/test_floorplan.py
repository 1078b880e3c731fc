import pytest

from boxmap.errors import FloorplanError
from boxmap.world.floorplan import Box, Door, Floorplan, Room


def two_rooms(door: Box | None):
    a = Room((Box(0, 0, 3, 3),))
    b = Room((Box(3.14, 0, 6, 3),))
    doors = (Door(door, (0, 1)),) if door else ()
    return Floorplan((a, b), doors)


def test_valid_two_room_plan():
    p = two_rooms(Box(2.6, 1.0, 3.54, 1.94))
    assert len(p.doors) == 1 and p.door_graph().number_of_edges() == 1


def test_degenerate_box():
    with pytest.raises(FloorplanError, match="degenerate"):
        Box(1, 1, 1, 2)
    with pytest.raises(FloorplanError, match="non-finite"):
        Box(0, 0, float("nan"), 1)


def test_overlapping_rooms():
    with pytest.raises(FloorplanError, match="overlap"):
        Floorplan((Room((Box(0, 0, 3, 3),)), Room((Box(2, 2, 5, 5),))))


def test_room_boxes_must_overlap_each_other():
    with pytest.raises(FloorplanError, match="do not overlap"):
        Room((Box(0, 0, 1, 1), Box(2, 2, 3, 3)))
        Floorplan((Room((Box(0, 0, 1, 1), Box(2, 2, 3, 3))),))
    with pytest.raises(FloorplanError, match="do not overlap"):
        Floorplan((Room((Box(0, 0, 1, 1), Box(2, 2, 3, 3))),))


def test_door_not_on_shared_wall():
    with pytest.raises(FloorplanError, match="does not straddle"):
        two_rooms(Box(0.5, 0.5, 1.4, 1.4))


def test_unreachable_room():
    with pytest.raises(FloorplanError, match="no door reaches"):
        two_rooms(None)


def test_door_to_missing_room():
    with pytest.raises(FloorplanError, match="refers to room"):
        Floorplan((Room((Box(0, 0, 3, 3),)),), (Door(Box(2.6, 1, 3.5, 1.9), (0, 3)),))


def test_l_shaped_room_area():
    r = Room((Box(0, 0, 4, 2), Box(0, 0, 2, 4)))
    assert r.area == pytest.approx(12.0)
