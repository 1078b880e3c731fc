"""Which boxes of a crop are labels: measured rooms, and with ``behind_doors`` those behind a seen door."""

import numpy as np
import pytest

from boxmap.data.crops import CropMaker
from boxmap.world.floorplan import Box, Door, Floorplan, Room
from boxmap.world.grid import UNKNOWN, GridSpec
from boxmap.world.raster import rasterize

RES = 0.14


def _box(u0, v0, u1, v1) -> Box:
    return Box(u0 * RES, v0 * RES, u1 * RES, v1 * RES)


@pytest.fixture
def corridor():
    """Rooms A | B | C in a row (pixels 10-40, 42-80, 82-118), a door A-B and a door B-C."""
    rooms = (Room((_box(10, 30, 40, 90),)), Room((_box(42, 30, 80, 90),)), Room((_box(82, 30, 118, 90),)))
    doors = (Door(_box(38, 50, 44, 56), (0, 1)), Door(_box(78, 50, 84, 56), (1, 2)))
    world = rasterize(Floorplan(rooms, doors), GridSpec((128, 128), RES, (0.0, 0.0)))
    seen = np.full(world.occupancy.shape, UNKNOWN, dtype=world.occupancy.dtype)
    seen[:, :42] = world.occupancy[:, :42]  # room A and the doorway A-B measured, nothing of B or C
    scan = np.full_like(seen, UNKNOWN)
    return world, seen, scan


def labels(world, seen, scan, **kw):
    s = CropMaker(world, min_observed=0.05, min_observed_door=0.25, **kw).sample(seen, scan, (64, 64))
    return set(s["room_ids"].tolist()), [tuple(r) for r in s["door_rooms"].tolist()]


def test_unmeasured_room_is_no_label_by_default(corridor):
    rooms, doors = labels(*corridor)
    assert rooms == {0} and doors == []


def test_room_behind_a_measured_door_is_a_label(corridor):
    rooms, doors = labels(*corridor, behind_doors=True)
    assert rooms == {0, 1}  # B is behind the measured doorway; C is behind B's unmeasured door
    assert doors == [(0, 1)]


def test_behind_doors_needs_the_door_measured(corridor):
    world, seen, scan = corridor
    seen[:, 37:] = UNKNOWN  # A measured, its doorway not
    rooms, doors = labels(world, seen, scan, behind_doors=True)
    assert rooms == {0} and doors == []
