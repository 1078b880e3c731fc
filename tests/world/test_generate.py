import cv2
import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boxmap.world.floorplan import Floorplan, shared_wall
from boxmap.world.generate import generate
from boxmap.world.grid import FREE
from boxmap.world.raster import rasterize

plans = st.builds(generate, seed=st.integers(0, 10**6), n_rooms=st.integers(3, 10))


@settings(max_examples=60, deadline=None)
@given(plans)
def test_rooms_do_not_overlap_beyond_their_own_boxes(plan: Floorplan):
    boxes = plan.boxes
    for p, (i, a) in enumerate(boxes):
        for j, b in boxes[p + 1 :]:
            if i != j:
                assert a.intersection_area(b) == 0.0


@settings(max_examples=60, deadline=None)
@given(plans)
def test_doors_straddle_a_wall_shared_by_their_rooms(plan: Floorplan):
    ras = rasterize(plan)
    for d in plan.doors:
        i, j = d.rooms
        walls = [shared_wall(a, b) for a in plan.rooms[i].boxes for b in plan.rooms[j].boxes]
        assert any(w is not None for w in walls)
        assert 0.8 - 1e-9 <= d.width <= 1.0 + 1e-9
        # the door square opens the wall: its raster is free and touches both rooms' pixels
        u0, v0, u1, v1 = np.round(ras.spec.box_to_pixel(d.box.as_tuple())).astype(int)
        patch = ras.room_id[v0:v1, u0:u1]
        assert (ras.occupancy[v0:v1, u0:u1] == FREE).all()
        assert {i, j} <= set(np.unique(patch).tolist())


@settings(max_examples=60, deadline=None)
@given(plans)
def test_every_room_reachable_in_the_raster(plan: Floorplan):
    ras = rasterize(plan)
    n, labels = cv2.connectedComponents((ras.occupancy == FREE).astype(np.uint8), connectivity=4)
    assert n == 2  # background (walls) + one free component
    # and the door graph is connected, a tree plus occasional loops
    g = plan.door_graph()
    assert nx.is_connected(g)
    assert g.number_of_edges() >= len(plan.rooms) - 1


@settings(max_examples=40, deadline=None)
@given(plans)
def test_sizes(plan: Floorplan):
    res = plan.meta["generator"]["resolution"]
    bb = plan.bbox
    assert max(bb.width, bb.height) <= 16.8 + 1e-9
    ras = rasterize(plan)
    assert max(ras.occupancy.shape) <= 128
    assert plan.meta["wall_px"] in (1, 2)
    for room in plan.rooms:
        for b in room.boxes:
            assert min(b.width, b.height) >= 2.0 - 1e-9
            # leaves are at most 7 m; the crossing box of an L/T room spans two of them
            assert max(b.width, b.height) <= 7.0 * len(room.boxes) + 2 * res + 1e-9


def test_deterministic_and_seed_dependent():
    a, b, c = generate(7, 6), generate(7, 6), generate(8, 6)
    assert a == b
    assert a != c


def test_share_of_multibox_rooms_and_loops():
    ps = [generate(s, 5) for s in range(100)]
    rooms = [r for p in ps for r in p.rooms]
    multi = sum(len(r.boxes) > 1 for r in rooms) / len(rooms)
    loops = sum(len(p.doors) - (len(p.rooms) - 1) for p in ps)
    assert 0.1 < multi < 0.45
    assert 0 < loops < 60
    # multi-box rooms are L/T shapes, not rectangles split in two
    for r in rooms:
        if len(r.boxes) > 1:
            assert r.area < r.bbox.area - 1e-6


def test_larger_footprint_on_request():
    p = generate(3, 10, max_extent=30.0, room_area=(24.0, 32.0))
    assert max(p.bbox.width, p.bbox.height) > 16.8


def test_bad_room_count():
    with pytest.raises(ValueError, match="n_rooms"):
        generate(0, 0)
