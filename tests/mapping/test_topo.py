"""Ĝ^topo: crop <-> world frames, merging across steps, door check, multi-box rooms, rendering, bytes."""

import numpy as np
import pytest

from boxmap.geometry.pixel_boxes import iou_np
from boxmap.mapping.predictors import OraclePredictor
from boxmap.mapping.topo import TopoGraph
from boxmap.model.postprocess import CropPrediction
from boxmap.world.generate import generate
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN, crop_to_world, world_to_crop
from boxmap.world.raster import rasterize


def pred(rooms, doors=(), door_rooms=()):
    rooms = np.asarray(rooms, np.float32).reshape(-1, 4)
    doors = np.asarray(doors, np.float32).reshape(-1, 4)
    return CropPrediction(rooms, np.ones(len(rooms), np.float32), doors,
                          np.asarray(door_rooms, np.int64).reshape(-1, 2), np.ones(len(doors), np.float32))


def crop_pred(world_rooms, pose, world_doors=(), door_rooms=()):
    """A CropPrediction holding these world pixel boxes as the network would output them at ``pose``."""
    c = lambda b: np.clip(world_to_crop(np.asarray(b, float).reshape(-1, 4), pose), 0, 1)  # noqa: E731
    return pred(c(world_rooms), c(world_doors), door_rooms)


@pytest.fixture(scope="module")
def world(world_of):
    return world_of(1_100_000, 5)


def test_crop_world_round_trip():
    b = np.array([[0.1, 0.2, 0.5, 0.9], [0.0, 0.0, 1.0, 1.0]])
    w = crop_to_world(b, (70, 40))
    np.testing.assert_allclose(w[1], [40 - 64, 70 - 64, 40 + 64, 70 + 64])
    np.testing.assert_allclose(world_to_crop(w, (70, 40)), b)


def test_oracle_prediction_lands_on_the_ground_truth_boxes(world):
    pose = (40, 50)
    p = OraclePredictor(world).predict(None, pose)
    t = TopoGraph(world.occupancy.shape)
    ids = t.update(p, pose, check_map=world.occupancy)
    got = np.array([t.rooms[k].box for k in ids["room_ids"]])
    # CropMaker's boxes moved back to the world frame are the ground-truth boxes (all inside this crop)
    np.testing.assert_allclose(np.sort(got, axis=0), np.sort(world.room_boxes, axis=0), atol=1e-4)
    assert len(t.doors) == len(world.door_boxes) and all(d.open for d in t.doors.values())
    # groups = ground-truth rooms; the rendering is the ground-truth free space and its TSDF exact
    assert len(t.room_groups()) == len(set(world.room_box_room.tolist()))
    assert ((t.render() == FREE) == (world.occupancy == FREE)).all()
    np.testing.assert_allclose(t.tsdf(), world.tsdf(), atol=1e-6)


def test_boxes_outside_the_crop_are_kept_and_seen_ones_replaced_or_forgotten():
    t = TopoGraph.from_boxes((300, 300), [[10, 10, 40, 40], [200, 200, 240, 240], [150, 150, 180, 180]])
    pose = (220, 220)  # crop covers cols/rows [156, 284): box 1 fully, box 2 partly (24/30 per side)
    out = t.update(crop_pred([[201, 200, 241, 240]], pose), pose)
    assert out["room_ids"] == [1]  # matched the stored box: same node, newer geometry
    np.testing.assert_allclose(t.rooms[1].box, [201, 200, 241, 240], atol=1e-4)
    np.testing.assert_allclose(t.rooms[0].box, [10, 10, 40, 40])  # outside the crop: kept
    assert 2 in t.rooms  # 64% inside the crop (< forget_visible), not predicted: kept from Ĝ_{t-1}


def test_unmatched_boxes_depend_on_visibility():
    t = TopoGraph.from_boxes((300, 300), [[10, 10, 40, 40], [200, 200, 240, 240], [140, 200, 170, 230]])
    pose = (220, 220)  # crop [156, 284) x [156, 284)
    t.update(pred([]), pose)
    assert 0 in t.rooms  # outside
    assert 1 not in t.rooms  # fully seen, not predicted: forgotten
    assert 2 in t.rooms  # only 14/30 of it inside the crop: kept from the previous graph


def test_clipped_box_keeps_its_extent_beyond_the_crop():
    t = TopoGraph.from_boxes((300, 300), [[100, 100, 250, 140]])
    pose = (120, 120)  # crop cols [56, 184): the network sees the box clipped at 184
    out = t.update(crop_pred([[100, 100, 250, 140]], pose), pose)
    assert out["room_ids"] == [0]
    np.testing.assert_allclose(t.rooms[0].box, [100, 100, 250, 140], atol=1e-4)


def two_rooms():
    occ = np.full((30, 50), OCCUPIED, np.uint8)
    occ[5:25, 5:24] = FREE  # room a: cols 5..23
    occ[5:25, 25:45] = FREE  # room b: cols 25..44, wall at col 24
    occ[12:18, 24] = FREE  # door opening
    rooms = [[5, 5, 24, 25], [25, 5, 45, 25]]
    door = [[21, 12, 28, 18]]
    return occ, rooms, door


def test_door_edge_needs_free_space_across_the_door():
    occ, rooms, door = two_rooms()
    t = TopoGraph.from_boxes(occ.shape, rooms, door, [[0, 1]], check_map=occ)
    assert t.doors[0].open and (0, 1) in t.door_pairs()
    assert t.to_networkx().edges[0, 1]["kind"] == "door"
    walled = occ.copy()
    walled[:, 24] = OCCUPIED
    t.check_doors(walled)
    assert not t.doors[0].open and t.door_pairs() == set()
    unseen = np.full(occ.shape, UNKNOWN, np.uint8)  # not seen yet: optimistic
    t.check_doors(unseen)
    assert t.doors[0].open
    # an unopened door is not free in the rendering
    t.check_doors(walled)
    assert (t.render()[12:18, 24] == OCCUPIED).all()


def test_multibox_rooms_join_without_door_unless_walled():
    occ = np.full((30, 50), FREE, np.uint8)
    t = TopoGraph.from_boxes(occ.shape, [[5, 5, 25, 25], [24, 5, 45, 15]], check_map=occ)
    assert t.room_groups() == [[0, 1]]
    assert t.to_networkx().edges[0, 1]["kind"] == "same_room"
    occ[:, 24] = OCCUPIED  # the overlap is a wall: two rooms whose boxes bleed into it
    t2 = TopoGraph.from_boxes(occ.shape, [[5, 5, 25, 25], [24, 5, 45, 15]], check_map=occ)
    assert t2.room_groups() == [[0], [1]]
    t3 = TopoGraph.from_boxes(occ.shape, [[5, 5, 25, 25], [24, 5, 45, 15]], [[22, 8, 27, 13]], [[0, 1]])
    assert t3.room_groups() == [[0], [1]]  # a door between them: two rooms


def test_render_free_boxes_walls_around_unknown_elsewhere():
    t = TopoGraph.from_boxes((20, 20), [[5, 5, 10, 10]])
    r = t.render()
    assert (r[5:10, 5:10] == FREE).all()
    assert (r[4, 4:11] == OCCUPIED).all() and (r[10, 4:11] == OCCUPIED).all()
    assert r[0, 0] == UNKNOWN and r[15, 15] == UNKNOWN


def test_a_door_into_no_room_ends_in_unknown_without_door_rings():
    # a room 5..15 x 5..10; its door box crosses the bottom wall and reaches 3 px past it, where no room is
    rooms, door = [[5, 5, 15, 10], [5, 25, 15, 30]], [[8, 9, 11, 13]]
    walled = TopoGraph.from_boxes((40, 20), rooms, door, [[0, 1]]).render()
    open_ = TopoGraph.from_boxes((40, 20), rooms, door, [[0, 1]], door_rings=False).render()
    assert (walled[13, 8:11] == OCCUPIED).all() and (open_[13, 8:11] == UNKNOWN).all()  # the door's far end
    assert (open_[10:13, 8:11] == FREE).all() and (open_[10, 5:8] == OCCUPIED).all()  # the room's wall stays
    assert (walled == open_)[:, :7].all() and (walled == open_)[14:].all()  # nothing else changes


def test_bytes_round_trip(world):
    t = TopoGraph(world.occupancy.shape)
    t.update(OraclePredictor(world).predict(None, (40, 50)), (40, 50), check_map=world.occupancy)
    data = t.to_bytes()
    m, d, e = len(t.rooms), len(t.doors), len(t.same_room_edges())
    assert len(data) == 10 + 16 * m + 21 * d + 4 * e == t.memory_bytes
    u = TopoGraph.from_bytes(data, world.occupancy.shape)
    np.testing.assert_allclose(np.array([r.box for r in u.rooms.values()]),
                               np.array([t.rooms[k].box for k in sorted(t.rooms)]), atol=1e-4)
    assert u.room_groups() == t.room_groups()
    assert (u.render() == t.render()).all()


def test_overlap_not_seen_yet_keeps_two_rooms():
    unseen = np.full((30, 50), UNKNOWN, np.uint8)
    t = TopoGraph.from_boxes(unseen.shape, [[5, 5, 25, 25], [24, 5, 45, 15]], check_map=unseen)
    assert t.room_groups() == [[0], [1]]


def test_boxes_the_map_contradicts_are_dropped():
    occ = np.full((100, 100), OCCUPIED, np.uint8)
    occ[10:40, 10:40] = FREE
    t = TopoGraph((100, 100))
    pose = (25, 25)
    out = t.update(crop_pred([[10, 10, 40, 40], [50, 50, 80, 80]], pose), pose, check_map=occ)
    assert out["room_ids"][0] >= 0 and out["room_ids"][1] == -1  # the second lies in seen wall
    assert len(t.rooms) == 1


def test_edges_snap_to_observed_walls_and_walls_split_boxes():
    occ, rooms, door = two_rooms()  # rooms [5, 5, 24, 25] and [25, 5, 45, 25], wall at col 24
    t = TopoGraph(occ.shape)
    np.testing.assert_allclose(t.snap_box([7.0, 3.0, 22.0, 27.0], occ), [5, 5, 24, 25])  # within 4 px
    np.testing.assert_allclose(t.snap_box([5.0, 5.0, 24.0, 25.0], occ), [5, 5, 24, 25])  # exact stays
    unknown = np.full(occ.shape, UNKNOWN, np.uint8)
    np.testing.assert_allclose(t.snap_box([7.0, 3.0, 22.0, 27.0], unknown), [7, 3, 22, 27])  # no evidence
    assert len(t.split_box([5.0, 5.0, 45.0, 25.0], occ)) == 1  # off by default
    t = TopoGraph(occ.shape, split_share=0.6)
    parts = t.split_box([5.0, 5.0, 45.0, 25.0], occ)  # one box over both rooms: cut at the wall
    np.testing.assert_allclose(sorted(p.tolist() for p in parts), [[5, 5, 24, 25], [25, 5, 45, 25]])


def test_rooms_measured_whole_stay_and_push_other_boxes_out():
    from dataclasses import replace

    t = TopoGraph((300, 300))
    pose = (220, 220)  # crop [156, 284) x [156, 284)
    first = crop_pred([[200, 200, 240, 240]], pose)
    t.update(replace(first, room_exact=np.array([True])), pose)
    (k,) = t.rooms
    # the network moves it and adds a box reaching 10 px into it: the measured room does not move,
    # the other box is trimmed back to its wall
    t.update(crop_pred([[204, 198, 244, 238], [160, 200, 210, 240]], pose), pose)
    np.testing.assert_allclose(t.rooms[k].box, [200, 200, 240, 240])
    others = [r.box for j, r in t.rooms.items() if j != k]
    assert len(others) == 1 and others[0][2] <= 200 + 1e-6
    # not predicted although fully in view: kept (a plain box would be forgotten)
    t.update(pred([]), pose)
    assert k in t.rooms and t.rooms[k].exact


def test_consolidated_graph_takes_the_rooms_the_map_shows_whole():
    from boxmap.explore.metrics import hamming

    world = rasterize(generate(5, 5))
    rb = world.room_boxes
    h, w = world.occupancy.shape
    grid = np.pad(world.occupancy, ((0, 0), (0, 40)), constant_values=UNKNOWN)  # unseen space east
    t = TopoGraph(grid.shape)
    # what a network might leave: one box over two rooms, one room a few pixels off, a box in unseen space
    a, b = rb[0], rb[1]
    t.add_room(np.r_[np.minimum(a[:2], b[:2]), np.maximum(a[2:], b[2:])])
    t.add_room(rb[2] + np.array([2.0, -2.0, 2.0, -2.0]))
    t.add_room(np.array([w + 10.0, 10.0, w + 30.0, 30.0]))
    before = {k: r.box.copy() for k, r in t.rooms.items()}
    g = t.consolidated(grid)
    assert {k: r.box.tolist() for k, r in t.rooms.items()} == {k: v.tolist() for k, v in before.items()}
    boxes = np.array([r.box for r in g.rooms.values()])
    for box in rb:  # every room seen whole, to the pixel, exact
        k = int(np.argmax(iou_of(box, boxes)))
        assert iou_of(box, boxes)[k] > 0.999 and list(g.rooms.values())[k].exact
    assert len(g.rooms) == len(rb)  # the unseen box went: nothing of it was seen (the labels' rule)
    assert len(g.doors) == len(world.door_boxes) and all(d.open for d in g.doors.values())
    truth = grid.copy()
    assert hamming(g.render(), truth) == 0.0 < hamming(t.render(), truth)
    with pytest.raises(ValueError, match="shape"):
        t.consolidated(grid[:-1])


def iou_of(box, boxes):
    return iou_np(np.asarray(box, float), np.asarray(boxes, float))[0]


def test_without_rooms_drops_the_boxes_their_doors_and_edges_and_leaves_the_graph_alone():
    g = TopoGraph.from_boxes((60, 60), [[2, 2, 20, 20], [20, 2, 40, 20], [30, 10, 50, 40]],
                             door_boxes=[[19, 8, 21, 12]], door_rooms=[[0, 1]])
    g.same_room = {(1, 2)}
    h = g.without_rooms([1])
    assert set(h.rooms) == {0, 2} and not h.doors and not h.same_room
    assert set(g.rooms) == {0, 1, 2} and len(g.doors) == 1 and g.same_room == {(1, 2)}
    assert h.render()[5, 30] != g.render()[5, 30]  # the dropped box is no longer free


def _scan_of(shape, free_boxes):
    """A scan's world map: FREE in ``free_boxes`` (world pixels), UNKNOWN elsewhere."""
    scan = np.full(shape, UNKNOWN, np.uint8)
    for u0, v0, u1, v1 in free_boxes:
        scan[v0:v1, u0:u1] = FREE
    return scan


@pytest.mark.parametrize("keep", [None, 0.7])
def test_a_measured_leg_of_an_l_room_outlives_a_prediction_that_leaves_it_out(keep):
    """An L room as a tall box (its leg, measured by the first scan) and a wide one; a later crop predicts the
    wide box only, which overrides the tall one. With ``keep_measured`` the leg outside the wide box stays,
    reaching one pixel into it (one room); without, the measured leg is erased."""
    shape, pose = (120, 120), (60, 60)
    tall, wide = [20, 20, 50, 90], [20, 60, 90, 90]
    t = TopoGraph(shape, keep_measured=keep)
    t.update(crop_pred([tall, wide], pose), pose, scan=_scan_of(shape, [tall, wide]))
    assert len(t.rooms) == 2 and len(t.room_groups()) == 1
    assert all(r.measured == pytest.approx(1.0) for r in t.rooms.values())
    t.update(crop_pred([wide], pose), pose, scan=_scan_of(shape, [[60, 60, 90, 90]]))
    boxes = sorted(r.box.tolist() for r in t.rooms.values())
    if keep is None:
        np.testing.assert_allclose(boxes, [wide], atol=1e-4)
        return
    np.testing.assert_allclose(boxes, [[20, 20, 50, 61], wide], atol=1e-4)  # the leg, 1 px into the wide box
    assert len(t.room_groups()) == 1
    free = t.free_mask()
    assert free[20:60, 20:50].all()  # the leg's free space is still drawn


def test_a_box_no_scan_measured_is_forgotten_as_before():
    """A stored box only the network drew (no scan showed it free) goes when a new box overrides it, rule or
    not; so does the part of a measured box that the cut leaves mostly unmeasured."""
    shape, pose = (120, 120), (60, 60)
    tall, wide = [20, 20, 50, 90], [20, 60, 90, 90]
    t = TopoGraph(shape, keep_measured=0.7)
    t.update(crop_pred([tall, wide], pose), pose, scan=_scan_of(shape, [wide]))  # the leg never seen
    assert t.rooms[0].measured == pytest.approx(30 / 70, abs=0.02)  # 30 of the tall box's 70 rows
    t.update(crop_pred([wide], pose), pose, scan=_scan_of(shape, [wide]))
    np.testing.assert_allclose([r.box for r in t.rooms.values()], [wide], atol=1e-4)


def test_what_a_box_measured_carries_over_to_the_box_that_replaces_it_at_worst():
    """A new box matched to a stored one keeps, of the stored box's measured share, what is certain to lie
    inside the new box (every pixel of the stored box it leaves out may have been a measured one)."""
    shape, pose = (120, 120), (60, 60)
    t = TopoGraph(shape, keep_measured=0.7)
    t.update(crop_pred([[20, 20, 60, 60]], pose), pose, scan=_scan_of(shape, [[20, 20, 60, 60]]))
    t.update(crop_pred([[20, 20, 60, 70]], pose), pose, scan=_scan_of(shape, []))
    (r,) = t.rooms.values()
    assert r.measured == pytest.approx(40 * 40 / (40 * 50), abs=0.02)
    t.update(crop_pred([[30, 20, 60, 70]], pose), pose, scan=_scan_of(shape, []))
    (r,) = t.rooms.values()
    assert r.measured == pytest.approx((0.8 * 2000 - 500) / 1500, abs=0.02)
