"""Occupancy maps: ROS YAML round trip, frame, thresholds, resampling, map worlds (rooms, doors, reach)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from boxmap.errors import FormatError
from boxmap.geometry.rectangles import iou
from boxmap.world.formats import (
    OccupancyMap,
    detect_format,
    map_world,
    reachable_free,
    read_map,
    read_plan,
    resample,
    write_map,
)
from boxmap.world.formats.map_image import classify
from boxmap.world.formats.map_world import plan_map, world_graph
from boxmap.world.generate import generate
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN
from boxmap.world.raster import rasterize
from boxmap.world.render_map import render_map
from boxmap.world.worlds import read_world

CODES = st.sampled_from([UNKNOWN, FREE, OCCUPIED])


def _grids(max_side: int = 12):
    return st.tuples(st.integers(1, max_side), st.integers(1, max_side)).flatmap(
        lambda hw: st.lists(CODES, min_size=hw[0] * hw[1], max_size=hw[0] * hw[1]).map(
            lambda v: np.array(v, dtype=np.uint8).reshape(hw)
        )
    )


def _write_yaml(path: Path, **keys) -> Path:
    path.write_text(yaml.safe_dump(keys), encoding="utf-8")
    return path


def two_rooms(gap: bool = True, touch: bool = False) -> OccupancyMap:
    """Two 3 m x 3 m rooms at 0.05 m/px, side by side, split by a 0.2 m wall with a 1 m doorway (label 0)
    when ``gap``, by no wall at all when ``touch``."""
    grid = np.full((80, 150), OCCUPIED, np.uint8)
    rooms = np.zeros(grid.shape, np.int32)
    grid[10:70, 10:70], rooms[10:70, 10:70] = FREE, 1
    x0 = 70 if touch else 74
    grid[10:70, x0 : x0 + 60], rooms[10:70, x0 : x0 + 60] = FREE, 2
    if gap and not touch:
        grid[30:50, 70:74] = FREE
    return OccupancyMap(grid, 0.05, (1.0, 2.0), rooms, name="two")


# ------------------------------------------------------------------------------------------------------
# reading and writing
# ------------------------------------------------------------------------------------------------------
@settings(max_examples=15, deadline=None)
@given(
    grid=_grids(),
    res=st.floats(0.01, 1.0),
    ox=st.floats(-50, 50),
    oy=st.floats(-50, 50),
    labelled=st.booleans(),
    yaw=st.floats(-3.1, 3.1),
)
def test_write_read_round_trip(tmp_path_factory, grid, res, ox, oy, labelled, yaw):
    rooms = (np.arange(grid.size).reshape(grid.shape) % 3 * 700).astype(np.int32) if labelled else None
    m = OccupancyMap(grid, res, (ox, oy), rooms, name="m", yaw=yaw)
    path = write_map(m, tmp_path_factory.mktemp("rt") / "m.yaml")
    back = read_map(path)
    assert np.array_equal(back.grid, m.grid)
    assert back.resolution == pytest.approx(res, rel=1e-12)
    assert back.origin == pytest.approx((ox, oy), abs=1e-9) and back.yaw == yaw
    assert (back.rooms is None) == (rooms is None)
    if rooms is not None:
        assert np.array_equal(back.rooms, rooms)


def test_frame_a_wall_pixel_lands_where_ros_puts_it(tmp_path):
    h, w, res, ox, oy = 40, 60, 0.1, -3.0, 5.0
    img = np.full((h, w), 254, np.uint8)
    i, j = 7, 45  # image row 7 from the top
    img[i, j] = 0
    cv2.imwrite(str(tmp_path / "m.pgm"), img)
    m = read_map(_write_yaml(tmp_path / "m.yaml", image="m.pgm", resolution=res, origin=[ox, oy, 0.0],
                             negate=0, occupied_thresh=0.65, free_thresh=0.196))
    assert np.argwhere(m.grid == OCCUPIED).tolist() == [[i, j]]
    # ROS: origin is the lower-left corner, image rows count down from the top
    ros_xy = (ox + (j + 0.5) * res, oy + (h - 1 - i + 0.5) * res)
    world = m.ros_to_world(ros_xy)
    assert tuple(m.spec.world_to_cell(world)) == (i, j)
    assert m.world_to_ros(m.spec.cell_to_world((i, j))) == pytest.approx(ros_xy)
    assert m.ros_origin() == pytest.approx((ox, oy, 0.0))


@pytest.mark.parametrize("negate", [False, True])
def test_trinary_thresholds_and_negate(negate):
    values = np.arange(256, dtype=np.uint8).reshape(16, 16)
    occ_t, free_t = 0.6, 0.3
    got = classify("x", values, negate=negate, occupied_thresh=occ_t, free_thresh=free_t)
    occ = values / 255.0 if negate else 1.0 - values / 255.0
    assert np.array_equal(got == OCCUPIED, occ > occ_t)
    assert np.array_equal(got == FREE, occ < free_t)
    assert np.array_equal(got == UNKNOWN, (occ >= free_t) & (occ <= occ_t))


def test_scale_alpha_and_raw_modes():
    rgba = np.zeros((2, 2, 4), np.uint8)
    rgba[..., :3] = 255
    rgba[..., 3] = [[255, 0], [255, 128]]
    assert classify("x", rgba, mode="scale").tolist() == [[FREE, UNKNOWN], [FREE, UNKNOWN]]
    assert (classify("x", rgba, mode="trinary") == FREE).all()  # trinary ignores alpha
    raw = np.array([[0, 10, 50], [90, 100, 101]], np.uint8)
    got = classify("x", raw, mode="raw", occupied_thresh=0.65, free_thresh=0.2)
    assert got.tolist() == [[FREE, FREE, UNKNOWN], [OCCUPIED, OCCUPIED, UNKNOWN]]


def test_a_bare_pgm_as_map_saver_writes_it(tmp_path):
    img = np.array([[254, 205, 0], [255, 253, 90]], np.uint8)
    cv2.imwrite(str(tmp_path / "s.pgm"), img)
    m = read_map(tmp_path / "s.pgm", resolution=0.05)
    assert m.grid.tolist() == [[FREE, UNKNOWN, OCCUPIED], [FREE, UNKNOWN, UNKNOWN]]
    loose = read_map(tmp_path / "s.pgm", resolution=0.05, free_thresh=0.196)
    assert loose.grid[1, 1] == FREE


def test_colour_image_is_the_mean_of_its_channels(tmp_path):
    bgr = np.zeros((4, 4, 3), np.uint8)
    bgr[:2] = (255, 255, 255)
    bgr[2:] = (255, 0, 0)  # mean 85: occ 0.67 > 0.65
    cv2.imwrite(str(tmp_path / "c.png"), bgr)
    m = read_map(tmp_path / "c.png", resolution=0.05)
    assert (m.grid[:2] == FREE).all() and (m.grid[2:] == OCCUPIED).all()
    assert m.origin == (0.0, 0.0) and m.name == "c"


# ------------------------------------------------------------------------------------------------------
# resampling
# ------------------------------------------------------------------------------------------------------
def _brute_resample(grid, labels, src, dst):
    """Per target cell, the source pixels whose centres fall in it (the rule, written out)."""
    h, w = grid.shape
    H, W = int(np.ceil(h * src / dst - 1e-9)), int(np.ceil(w * src / dst - 1e-9))
    occ, lab = np.zeros((H, W), np.uint8), np.zeros((H, W), np.int64)

    def inside(k, n_src, n_dst):  # source pixels whose centre lies in target cell k (the last takes overflow)
        t = (np.arange(n_src) + 0.5) * src / dst
        return [i for i in range(n_src) if k <= t[i] < k + 1 or (k == n_dst - 1 and t[i] >= n_dst)]

    for a in range(H):
        for b in range(W):
            rows, cols = inside(a, h, H), inside(b, w, W)
            if not rows or not cols:
                i, j = min(int((a + 0.5) * dst / src), h - 1), min(int((b + 0.5) * dst / src), w - 1)
                occ[a, b], lab[a, b] = grid[i, j], labels[i, j]
                continue
            block = grid[np.ix_(rows, cols)]
            occ[a, b] = OCCUPIED if (block == OCCUPIED).any() else FREE if (block == FREE).any() else UNKNOWN
            vals, counts = np.unique(labels[np.ix_(rows, cols)], return_counts=True)
            best = vals[counts == counts.max()]
            lab[a, b] = best[best > 0].min() if (best > 0).any() else 0
    return occ, lab


@settings(max_examples=25, deadline=None)
@given(grid=_grids(14), factor=st.sampled_from([0.5, 1.0 / 3.0, 0.8, 2.0, 2.8, 3.0]), seed=st.integers(0, 99))
def test_resample_wall_wins_then_free_labels_by_majority(grid, factor, seed):
    labels = np.random.default_rng(seed).integers(0, 3, grid.shape).astype(np.int32)
    m = OccupancyMap(grid, 0.05, (0.3, -0.2), labels)
    r = resample(m, 0.05 * factor)
    occ, lab = _brute_resample(grid, labels, 0.05, 0.05 * factor)
    assert np.array_equal(r.grid, occ)
    assert np.array_equal(r.rooms, lab)
    assert r.origin == m.origin
    assert r.spec.extent[2] >= m.spec.extent[2] - 1e-9 and r.spec.extent[3] >= m.spec.extent[3] - 1e-9


# ------------------------------------------------------------------------------------------------------
# map worlds
# ------------------------------------------------------------------------------------------------------
def test_labelled_rooms_become_boxes_inside_and_covering_them():
    m = two_rooms()
    w = map_world(m, 0.14)
    r = resample(m, 0.14)
    assert len(w.meta["room_labels"]) == 2
    for k, label in enumerate(w.meta["room_labels"]):
        region = (r.rooms == label) & (r.grid == FREE)
        assert not (w.room_id == k)[~region].any()  # boxes lie inside the room
        assert iou(w.room_id == k, region) > 0.9
    assert w.spec.origin == m.origin
    assert w.unknown is not None and not w.unknown.any()


@pytest.mark.parametrize("touch", [False, True])
def test_a_door_where_two_rooms_meet_through_a_gap(touch):
    m = two_rooms(gap=True, touch=touch)
    w = map_world(m, 0.14)
    assert w.door_rooms.tolist() == [[0, 1]]
    u0, v0, u1, v1 = w.door_boxes[0]
    x, y = w.spec.pixel_to_world([(u0 + u1) / 2, (v0 + v1) / 2])
    assert 1.0 + 3.5 <= x <= 1.0 + 3.7 + 0.15  # on the wall between the rooms
    if not touch:
        assert 2.0 + 1.5 <= y <= 2.0 + 2.5  # in the doorway
    assert w.meta["fallback_doors"] == 0


def test_no_door_through_a_closed_wall_and_none_without_labels():
    w = map_world(two_rooms(gap=False), 0.14)
    assert len(w.door_boxes) == 0 and len(w.meta["room_labels"]) == 2
    bare = OccupancyMap(two_rooms().grid, 0.05)
    wb = map_world(bare, 0.14)
    assert len(wb.room_boxes) == 0 and len(wb.door_boxes) == 0 and (wb.room_id < 0).all()
    assert (wb.occupancy == FREE).any()


def test_unknown_is_a_wall_to_the_world_but_kept():
    grid = np.full((20, 20), UNKNOWN, np.uint8)
    grid[5:15, 5:15] = FREE
    w = map_world(OccupancyMap(grid, 0.14), 0.14)
    assert set(np.unique(w.occupancy).tolist()) == {FREE, OCCUPIED}
    assert np.array_equal(w.unknown, grid == UNKNOWN)


def test_reachable_free_is_the_component_of_the_start():
    w = map_world(two_rooms(gap=False), 0.14)
    r = resample(two_rooms(gap=False), 0.14)
    cells = np.argwhere(r.rooms == 1)
    mask = reachable_free(w, cells[len(cells) // 2])
    assert mask.any() and not mask[r.rooms == 2].any() and (w.occupancy[mask] == FREE).all()
    both = reachable_free(map_world(two_rooms(), 0.14), cells[len(cells) // 2])
    assert both[r.rooms == 2].any()
    assert not reachable_free(w, (0, 0)).any()  # a wall cell reaches nothing


def test_detect_and_read_world_and_render(tmp_path):
    path = write_map(two_rooms(), tmp_path / "two.yaml")
    assert detect_format(path) == "ros-map" and detect_format(tmp_path / "two.pgm") == "map-image"
    assert detect_format("x_gt_segmentation.png") == "ipa-gt"
    w = read_world(path)
    assert len(w.door_boxes) == 1 and w.meta["name"] == "two"
    out = render_map(read_map(path), tmp_path / "two.png")
    img = cv2.imread(str(out))
    assert img is not None and img.shape[0] > 200
    with pytest.raises(Exception, match="occupancy map"):
        read_plan(path)


@pytest.mark.parametrize("seed", [0, 3, 7, 12])
def test_a_floorplan_as_a_map_gives_back_its_rooms_and_doors(seed):
    plan = generate(seed, 3 + seed % 8)
    w = map_world(plan_map(plan, 0.05), 0.14)
    truth = rasterize(plan, spec=w.spec)
    assert len(w.meta["room_labels"]) == len(plan.rooms)
    for k in range(len(plan.rooms)):  # room k is label k + 1
        assert iou(w.room_id == k, truth.room_id == k) > 0.8
    assert {tuple(sorted(p)) for p in w.door_rooms.tolist()} == {tuple(sorted(d.rooms)) for d in plan.doors}
    assert w.meta["fallback_doors"] == 0


def test_negate_key_and_bad_values(tmp_path):
    img = np.zeros((3, 4), np.uint8)
    cv2.imwrite(str(tmp_path / "m.pgm"), img)
    common = dict(image="m.pgm", resolution=0.1, origin=[0, 0, 0], occupied_thresh=0.65, free_thresh=0.196)
    assert (read_map(_write_yaml(tmp_path / "a.yaml", negate=True, **common)).grid == FREE).all()
    assert (read_map(_write_yaml(tmp_path / "b.yaml", negate=0, **common)).grid == OCCUPIED).all()
    with pytest.raises(FormatError, match="negate"):
        read_map(_write_yaml(tmp_path / "c.yaml", negate=2, **common))
    with pytest.raises(FormatError, match="mode"):
        read_map(_write_yaml(tmp_path / "d.yaml", negate=0, mode="fancy", **common))


def test_world_graph_boxes_are_the_world_boxes_in_metres():
    w = map_world(two_rooms(), 0.14)
    g = world_graph(w)
    boxes = np.array([b for r in g["rooms"] for b in r["boxes"]])
    assert np.allclose(w.spec.box_to_pixel(boxes), w.room_boxes, atol=1e-4)
    assert g["adjacency"] == [[0, 1]] and [r["label"] for r in g["rooms"]] == [1, 2]
