"""Door boxes of the plan readers (:func:`boxmap.world.formats.openings.door_box`): square for a door, no
deeper than ``DOOR_DEPTH`` across the wall for a wider opening (two rooms that meet without a wall)."""

import pytest

from boxmap.world.floorplan import Box, Room
from boxmap.world.formats.openings import DOOR_DEPTH, door_box

LEFT = Room((Box(0.0, 0.0, 4.0, 4.0),))
RIGHT = Room((Box(4.15, 0.0, 8.0, 4.0),))  # a 0.15 m wall at x = 4.0-4.15, shared along y = 0-4


def _sides(b: Box) -> tuple[float, float]:
    return b.x1 - b.x0, b.y1 - b.y0  # across the wall (x), along it (y)


def test_a_door_keeps_its_square_box():
    across, along = _sides(door_box(LEFT, RIGHT, (4.075, 2.0), 0.8))
    assert across == pytest.approx(0.8) and along == pytest.approx(0.8)


def test_a_wide_opening_gets_a_box_as_wide_as_it_and_a_door_deep():
    b = door_box(LEFT, RIGHT, (4.075, 2.0), 3.0)
    across, along = _sides(b)
    assert along == pytest.approx(3.0)
    assert across == pytest.approx(DOOR_DEPTH) and across < along
    assert b.x0 < 4.0 and b.x1 > 4.15  # it still spans the wall
    square = door_box(LEFT, RIGHT, (4.075, 2.0), 3.0, max_depth=None)
    assert _sides(square) == pytest.approx((3.0, 3.0))  # the square convention reached 1.4 m into each room
