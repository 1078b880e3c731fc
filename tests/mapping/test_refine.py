"""Refinement of crop predictions on the measured map: openings are doors, edges snap onto walls."""

import numpy as np
import pytest
import torch

from boxmap.data.crops import CropMaker
from boxmap.geometry.boxes import box_iou
from boxmap.mapping.openings import door_openings
from boxmap.mapping.refine import measured_of_input, refine_prediction
from boxmap.mapping.snapping import snap_box
from boxmap.mapping.whole_rooms import closed_rooms, mend_walls, merge_closed_rooms
from boxmap.model.postprocess import CropPrediction
from boxmap.world.generate import generate
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN, crop_centered, occupancy_to_channel
from boxmap.world.raster import rasterize


def iou(a, b):
    a, b = np.asarray(a, float).reshape(-1, 4), np.asarray(b, float).reshape(-1, 4)
    if len(a) == 0 or len(b) == 0:
        return np.zeros((len(a), len(b)))
    return box_iou(torch.tensor(a), torch.tensor(b)).numpy()


@pytest.mark.parametrize("seed", range(12))
def test_openings_are_exactly_the_doors_of_a_measured_plan(seed):
    world = rasterize(generate(seed, 3 + seed % 6))
    boxes, axes, walls = door_openings(world.occupancy)
    m = iou(boxes, world.door_boxes)
    assert len(boxes) == len(world.door_boxes)
    assert (m.max(axis=0) > 0.99).all()  # every door, to the pixel
    assert set(axes.tolist()) <= {0, 1}
    wall_px = (world.occupancy == OCCUPIED)
    for x0, y0, x1, y1 in walls:  # the wall pixels each opening goes through are its free gap
        assert (world.occupancy[y0:y1, x0:x1] == FREE).all()
        grid = world.occupancy.copy()
        grid[y0:y1, x0:x1] = OCCUPIED
        assert (grid == OCCUPIED).sum() == wall_px.sum() + (y1 - y0) * (x1 - x0)


def test_an_unmeasured_door_is_no_opening():
    world = rasterize(generate(3, 5))
    grid = world.occupancy.copy()
    x0, y0, x1, y1 = np.rint(world.door_boxes[0]).astype(int)
    grid[y0 - 2 : y1 + 2, x0 - 2 : x1 + 2] = UNKNOWN
    boxes, _, _ = door_openings(grid)
    assert len(boxes) == len(world.door_boxes) - 1
    assert iou(boxes, world.door_boxes[:1]).max(initial=0) < 0.5


def test_a_gap_at_a_corridor_end_is_no_door():
    grid = np.full((40, 40), OCCUPIED, np.uint8)
    grid[10:16, 5:35] = FREE  # a 6 px corridor: every column looks like a gap in a vertical wall
    assert len(door_openings(grid)[0]) == 0


def test_snap_box_moves_shifted_edges_back_onto_the_walls():
    world = rasterize(generate(0, 4))
    single = np.bincount(world.room_box_room) == 1  # a box of a multi-box room has an open side
    boxes = world.room_boxes[single[world.room_box_room]]
    assert len(boxes) >= 2
    for box in boxes:
        shifted = box + np.array([2, -3, -1, 3])
        assert np.allclose(snap_box(shifted, world.occupancy, snap_px=4), box)
        unknown = np.full_like(world.occupancy, UNKNOWN)
        assert np.allclose(snap_box(shifted, unknown), shifted)  # nothing measured: nothing moves


def _crop_case(seed=5, n_rooms=5):
    world = rasterize(generate(seed, n_rooms))
    pose = tuple(int(v) // 2 for v in world.occupancy.shape)
    grid = crop_centered(world.occupancy, pose, 128)
    maker = CropMaker(world)
    rb, rkeep = maker.crop_boxes(world.room_boxes, pose)
    db, dkeep = maker.crop_boxes(world.door_boxes, pose)
    return world, grid, rb[rkeep], db[dkeep]


def test_refine_puts_rooms_and_doors_on_the_measured_map():
    world, grid, rooms, doors = _crop_case()
    assert len(doors) >= 2
    rng = np.random.default_rng(0)
    noisy = np.clip(rooms + rng.uniform(-2.5, 2.5, rooms.shape) / 128, 0, 1).astype(np.float32)
    # the network's doors: a few pixels off, paired with the first two rooms, plus one on a closed wall
    x1, y0 = rooms[0][2], rooms[0][1]
    wrong = np.array([[x1 - 4 / 128, y0 + 2 / 128, x1 + 3 / 128, y0 + 9 / 128]])
    net_doors = np.concatenate([doors + 3 / 128, wrong]).astype(np.float32)
    pred = CropPrediction(
        room_boxes=noisy,
        room_scores=np.full(len(noisy), 0.9, np.float32),
        door_boxes=net_doors,
        door_rooms=np.tile([0, 1], (len(net_doors), 1)),
        door_scores=np.full(len(net_doors), 0.7, np.float32),
    )
    out = refine_prediction(pred, grid)
    assert (iou(out.room_boxes, rooms).max(axis=1) > 0.9).all()
    m = iou(out.door_boxes, doors)
    assert (m.max(axis=0) > 0.99).all()  # every door snapped onto its opening
    assert len(out.door_boxes) == len(doors)  # and the one on a closed wall dropped
    assert (out.door_scores == 1.0).all()
    # each door joins the two rooms on either side of it
    for box, (i, j) in zip(out.door_boxes, out.door_rooms, strict=True):
        assert i != j and iou(box, out.room_boxes[[i, j]]).max() > 0

    dark = np.full_like(grid, UNKNOWN)
    unknown = refine_prediction(pred, dark, keep_unmeasured=True, min_seen_free=0.0)
    assert np.allclose(unknown.room_boxes, noisy) and np.allclose(unknown.door_boxes, net_doors)
    dropped = refine_prediction(pred, dark, min_seen_free=0.0)  # the default: measured doors only
    assert np.allclose(dropped.room_boxes, noisy) and len(dropped.door_boxes) == 0
    # and by default a room nobody has seen any of is no room (the labels' rule)
    assert len(refine_prediction(pred, dark).room_boxes) == 0


def test_measured_of_input_prefers_the_scan():
    acc = np.array([[FREE, OCCUPIED, UNKNOWN, FREE]], np.uint8)
    scan = np.array([[UNKNOWN, FREE, OCCUPIED, OCCUPIED]], np.uint8)
    x = np.stack([occupancy_to_channel(acc), occupancy_to_channel(scan)])
    assert measured_of_input(x).tolist() == [[FREE, FREE, OCCUPIED, OCCUPIED]]
    with pytest.raises(ValueError, match=r"\[2, S, S\]"):
        measured_of_input(np.zeros((3, 4, 4)))


@pytest.mark.parametrize("seed", [0, 5, 8])  # 2, 0 and 4 L/T rooms
def test_closed_rooms_are_the_rooms_of_a_measured_plan(seed):
    world = rasterize(generate(seed, 5))
    grid = np.pad(world.occupancy, 1, constant_values=OCCUPIED)  # off the map's border
    closed = closed_rooms(grid) - 1
    m = iou(closed, world.room_boxes)
    # every box of every room (rectangles and the two maximal rectangles of L/T rooms), to the pixel
    assert len(closed) == len(world.room_boxes) and (m.max(axis=1) > 0.999).all()
    x0, y0, x1, y1 = world.room_boxes[0].astype(int)
    grid[y0 + 1 + (y1 - y0) // 2 : y1 + 1, x0 + 1 : x1 + 1] = UNKNOWN  # half of it unseen: not whole
    assert len(closed_rooms(grid)) < len(world.room_boxes)


def test_merge_closed_rooms_replaces_splits_and_keeps_the_rest():
    boxes = np.array([[0.1, 0.1, 0.35, 0.5], [0.35, 0.1, 0.5, 0.5], [0.6, 0.6, 0.9, 0.9]])
    closed = np.array([[0.1, 0.1, 0.5, 0.5], [0.6, 0.1, 0.9, 0.4]])
    out, scores, index, exact = merge_closed_rooms(boxes, np.array([0.8, 0.7, 0.9]), closed)
    assert exact.tolist() == [True, False, True]
    assert np.allclose(out, [[0.1, 0.1, 0.5, 0.5], [0.6, 0.6, 0.9, 0.9], [0.6, 0.1, 0.9, 0.4]])
    assert np.allclose(scores, [1.0, 0.9, 1.0]) and index.tolist() == [0, -1, 1]


def test_merge_closed_rooms_keeps_both_rectangles_of_an_l_room():
    # an L seen whole: its two maximal rectangles overlap, and the network predicted both; the second
    # closed rectangle must not overwrite the row the first one took (the leg was lost that way)
    leg, top = [0.55, 0.1, 0.75, 0.9], [0.5, 0.1, 0.75, 0.5]
    boxes = np.array([[0.5, 0.1, 0.75, 0.5], [0.55, 0.08, 0.75, 0.9], [0.1, 0.1, 0.4, 0.5]])
    out, scores, index, exact = merge_closed_rooms(boxes, np.array([0.9, 0.8, 0.9]), np.array([leg, top]))
    assert any(np.allclose(b, leg) for b in out) and any(np.allclose(b, top) for b in out)
    assert exact.sum() == 2 and len(out) == 3
    assert np.allclose(out[index[2]], boxes[2])  # the room beside it is untouched


def _two_rooms():
    """Two rooms side by side, a 1-px wall at x = 20 with a 6-px door at rows 12..18, all measured."""
    grid = np.full((40, 40), OCCUPIED, np.uint8)
    grid[2:30, 2:20] = FREE
    grid[2:30, 21:38] = FREE
    grid[12:18, 20] = FREE
    return grid


def _pred_of(rooms_px, s=40):
    rooms = np.asarray(rooms_px, np.float32).reshape(-1, 4) / s
    z4, z2 = np.zeros((0, 4), np.float32), np.zeros((0, 2), np.int64)
    return CropPrediction(rooms, np.full(len(rooms), 0.9, np.float32), z4, z2, np.zeros(0, np.float32))


def test_a_box_across_a_doorway_is_cut_at_the_wall():
    grid = _two_rooms()
    out = refine_prediction(_pred_of([[2, 2, 38, 30]]), grid, whole_rooms=False)
    got = np.sort(out.room_boxes * 40, axis=0)
    np.testing.assert_allclose(got, np.sort(np.array([[2, 2, 20, 30], [21, 2, 38, 30]], float), axis=0))
    assert len(out.door_boxes) == 1 and sorted(out.door_rooms[0].tolist()) == [0, 1]


def test_a_door_into_unpredicted_space_gets_a_placeholder_room():
    grid = _two_rooms()
    out = refine_prediction(_pred_of([[2, 2, 20, 30]]), grid, whole_rooms=False)
    assert len(out.room_boxes) == 2
    np.testing.assert_allclose(out.room_boxes[1] * 40, [21, 2, 38, 30])  # the free space behind the door
    assert out.room_scores[1] == pytest.approx(0.5)
    assert out.door_rooms.tolist() == [[0, 1]]
    # nothing measured behind the door: no placeholder
    dark = grid.copy()
    dark[:, 22:] = UNKNOWN
    assert len(refine_prediction(_pred_of([[2, 2, 20, 30]]), dark, whole_rooms=False).room_boxes) == 1
    dark[:, 21:] = UNKNOWN  # the right room unseen: a box there is no room
    assert len(refine_prediction(_pred_of([[24, 2, 38, 30]]), dark, whole_rooms=False).room_boxes) == 0


def test_network_boxes_are_trimmed_out_of_rooms_seen_whole():
    grid = np.pad(_two_rooms(), 1, constant_values=OCCUPIED)[1:-1, 1:-1]
    # the left room is seen whole; a network box for the right room bleeds 8 px into it
    out = refine_prediction(_pred_of([[2, 2, 20, 30], [12, 2, 38, 30]]), grid)
    got = np.sort(out.room_boxes * 40, axis=0)
    np.testing.assert_allclose(got, np.sort(np.array([[2, 2, 20, 30], [21, 2, 38, 30]], float), axis=0))


def test_mend_walls_fills_grazed_wall_dots_but_not_doorways():
    grid = np.full((12, 20), FREE, np.uint8)
    grid[5, :] = OCCUPIED  # a 2-px wall: the first row measured ...
    grid[6, :] = OCCUPIED
    grid[6, 2:17:3] = UNKNOWN  # ... the second dotted, as a laser grazing it leaves it
    grid[5:7, 8:12] = UNKNOWN  # and a 4-px doorway nobody has looked through
    out = mend_walls(grid)
    dots = [c for c in range(2, 17, 3) if not 8 <= c < 12]
    assert (out[6, dots] == OCCUPIED).all()
    assert (out[5:7, 9:11] == UNKNOWN).all()  # the doorway's inner pixels touch one wall pixel at most
    assert ((out != grid) <= (grid == UNKNOWN)).all()  # only unknown pixels change


def test_closed_rooms_sees_a_room_whose_wall_was_grazed():
    world = rasterize(generate(0, 5))
    grid = np.pad(world.occupancy, 1, constant_values=OCCUPIED)
    occ = grid == OCCUPIED
    straight = np.zeros_like(occ)  # wall pixels inside a straight run (a wall end next to a door is not)
    along = (occ[1:-1, :-2] & occ[1:-1, 2:]) | (occ[:-2, 1:-1] & occ[2:, 1:-1])
    straight[1:-1, 1:-1] = occ[1:-1, 1:-1] & along
    near_free = np.zeros_like(occ)
    near_free[1:-1, 1:-1] = (grid[1:-1, :-2] == FREE) | (grid[1:-1, 2:] == FREE) | (grid[:-2, 1:-1] == FREE) \
        | (grid[2:, 1:-1] == FREE)
    for x0, y0, x1, y1 in np.rint(world.door_boxes).astype(int) + 1:
        straight[y0 - 3 : y1 + 3, x0 - 3 : x1 + 3] = False
    cand = np.argwhere(straight & near_free)
    holes = cand[cand.sum(axis=1) % 4 == 0]  # one inner wall pixel in four along a wall, not measured
    g = grid.copy()
    g[holes[:, 0], holes[:, 1]] = UNKNOWN
    whole = len(world.room_boxes)
    assert len(closed_rooms(g, mend=False)) < whole
    got = closed_rooms(g) - 1
    assert len(got) == whole and (iou(got, world.room_boxes).max(axis=1) > 0.999).all()


def _corridor_with_dotted_wall(continues_right: bool = False) -> np.ndarray:
    """Free rows 4..15 over columns 4..59; row 16 a wall swept at a grazing angle (every fourth cell hit,
    the rest unknown); with ``continues_right`` the free space goes on below row 16 from column 40."""
    from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN

    g = np.full((40, 64), UNKNOWN, np.uint8)
    g[4:16, 4:60] = FREE
    g[16, 4:60:4] = OCCUPIED
    if continues_right:
        g[16:24, 40:60] = FREE
    return g


def test_a_dotted_wall_stops_the_edge_only_when_seen_cells_count():
    g = _corridor_with_dotted_wall()
    box = np.array([4.0, 4.0, 60.0, 18.5])  # the bottom edge 2.5 px below the wall
    # a quarter of the edge is wall: under min_share of the whole edge
    assert snap_box(box, g, min_seen=None)[3] == pytest.approx(18.5)
    assert snap_box(box, g, min_seen=0.1)[3] == pytest.approx(16.0)  # every seen cell beyond is wall
    assert snap_box(box, g, min_seen=0.3)[3] == pytest.approx(18.5)  # too few hits for min_seen


def test_seen_free_space_beyond_the_edge_keeps_it_where_it_is():
    g = _corridor_with_dotted_wall(continues_right=True)
    box = np.array([4.0, 4.0, 60.0, 18.5])
    # beyond row 15: 9 wall hits and 20 free cells seen: the room goes on there, under min_share
    assert snap_box(box, g, min_seen=0.1)[3] == pytest.approx(18.5)


@pytest.mark.parametrize("seed", [7, 15, 16, 21])  # offices whose corridor is 12 px wide
def test_a_corridors_cross_section_is_no_door_even_where_its_walls_are_dotted(seed):
    """An office's corridor is as narrow as a wide door: across it, between the corridor's walls, every
    column looks like a gap in a wall. Fully measured, and with the corridor walls dotted as a grazing
    laser leaves them, the openings are the office's doors and nothing else."""
    from boxmap.world.office import random_office

    plan = random_office(seed, 12)
    world = rasterize(plan)
    boxes, _, _ = door_openings(world.occupancy)
    assert len(boxes) == len(world.door_boxes) and (iou(boxes, world.door_boxes).max(axis=0) > 0.99).all()
    grid = world.occupancy.copy()
    rng = np.random.default_rng(seed)
    k = next(i for i, r in enumerate(plan.rooms) if r.category == "corridor")
    _, y0, _, y1 = np.rint(world.room_boxes[world.room_box_room == k][0]).astype(int)
    assert y1 - y0 <= 12  # within the length of a door opening
    for row in (y0 - 1, y1):  # the corridor's two walls, two thirds of their pixels unseen from it
        wall = grid[row] == OCCUPIED
        grid[row, wall & (rng.random(grid.shape[1]) < 0.67)] = UNKNOWN
    boxes, _, _ = door_openings(grid)
    assert len(boxes) and (iou(boxes, world.door_boxes).max(axis=1) > 0.5).all()
