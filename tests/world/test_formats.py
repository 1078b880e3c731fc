"""Floorplan readers and writers: native round trip, shared box/door helpers, real-data readers, errors."""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boxmap.errors import FormatError
from boxmap.geometry.rectangles import boxes_iou
from boxmap.world.floorplan import Box, Door, Floorplan, Room
from boxmap.world.formats import (
    FORMATS,
    decompose_region,
    detect_format,
    door_box,
    find_openings,
    houseexpo,
    houseganpp,
    native,
    r2v,
    read_plan,
    rplan_png,
    write_plan,
)
from boxmap.world.grid import GridSpec
from boxmap.world.raster import rasterize

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason=f"shared data not found at {DATA}")


# ------------------------------------------------------------------------------------------------------
# hand-built plans
# ------------------------------------------------------------------------------------------------------
def plan_l_shape() -> Floorplan:
    """Three rooms, one L-shaped (two boxes), two doors; awkward floats for the round trip."""
    rooms = (
        Room((Box(0.0, 0.0, 3.1, 2.9),), "living_room"),
        Room((Box(3.25, 0.0, 6.0, 2.9), Box(3.25, 0.0, 4.4, 5.7)), "bedroom"),
        Room((Box(0.1 + 0.2, 3.05, 3.1, 5.7),), "bath room ü"),
    )
    doors = (
        Door(Box(2.7, 1.0, 3.65, 1.95), (0, 1)),
        Door(Box(1.0 / 3.0, 2.5, 1.0 / 3.0 + 0.8, 3.3), (0, 2)),
    )
    return Floorplan(rooms, doors, "hand L", {"source": "test", "note": [1, 2.5]})


def plan_with_hole() -> Floorplan:
    """Four rooms around a wall cross whose four arms all end at doors: the walls form an island."""
    rooms = (
        Room((Box(0, 0, 3, 3),), "a"),
        Room((Box(3.2, 0, 6, 3),), "b"),
        Room((Box(0, 3.2, 3, 6),), "c"),
        Room((Box(3.2, 3.2, 6, 6), Box(3.2, 5, 4, 8)), "d"),
    )
    doors = (
        Door(Box(2.6, 1, 3.6, 2), (0, 1)),
        Door(Box(2.6, 4, 3.6, 5), (2, 3)),
        Door(Box(1, 2.6, 2, 3.6), (0, 2)),
        Door(Box(4, 2.6, 5, 3.6), (1, 3)),
    )
    return Floorplan(rooms, doors, "hole")


def free_iou(a: Floorplan, b: Floorplan, res: float = 0.05) -> float:
    bb = a.bbox
    spec = GridSpec((int(bb.y1 / res) + 20, int(bb.x1 / res) + 20), res, (bb.x0 - 0.5, bb.y0 - 0.5))
    fa, fb = rasterize(a, spec).free_mask, rasterize(b, spec).free_mask
    return float((fa & fb).sum() / (fa | fb).sum())


# ------------------------------------------------------------------------------------------------------
# native
# ------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("make", [plan_l_shape, plan_with_hole])
def test_native_round_trip_exact(tmp_path, make):
    plan = make()
    path = write_plan(plan, tmp_path / "p.json")
    back = read_plan(path)
    assert back == plan
    assert [r.boxes for r in back.rooms] == [r.boxes for r in plan.rooms]  # bit-exact floats
    assert back.meta == json.loads(json.dumps(plan.meta))
    data = json.loads(path.read_text())
    assert data["format"] == "boxmap-floorplan" and data["version"] == 1
    assert detect_format(path) == "native"


@settings(max_examples=30, deadline=None)
@given(
    widths=st.lists(st.floats(1.0, 7.0), min_size=1, max_size=5),
    wall=st.floats(0.05, 0.5),
    height=st.floats(1.5, 9.0),
    x0=st.floats(-1e3, 1e3),
)
def test_native_round_trip_random(tmp_path_factory, widths, wall, height, x0):
    rooms, doors, x = [], [], x0
    for k, w in enumerate(widths):
        rooms.append(Room((Box(x, 0.0, x + w, height),), f"r{k}"))
        if k:
            doors.append(Door(Box(x - wall - 0.1, 0.2, x + 0.1, 0.2 + wall + 0.2), (k - 1, k)))
        x += w + wall
    plan = Floorplan(tuple(rooms), tuple(doors), "random")
    path = tmp_path_factory.mktemp("rt") / "p.json"
    assert native.read(native.write(plan, path)) == plan


# ------------------------------------------------------------------------------------------------------
# shared helpers
# ------------------------------------------------------------------------------------------------------
def test_decompose_rectilinear_shapes():
    m = np.zeros((40, 50), dtype=bool)
    m[5:35, 5:15] = True  # L: vertical bar ...
    m[25:35, 5:45] = True  # ... and foot
    boxes = decompose_region(m, min_side=3)
    assert len(boxes) == 2 and boxes_iou(m, boxes) == 1.0
    r = [Box(c0, r0, c1, r1) for r0, c0, r1, c1 in boxes]
    assert r[0].overlaps(r[1])  # boxes of a room overlap
    t = np.zeros((40, 50), dtype=bool)
    t[5:12, 5:45] = True
    t[5:35, 20:30] = True  # T
    boxes = decompose_region(t)
    assert len(boxes) == 2 and boxes_iou(t, boxes) == 1.0


def test_decompose_drops_slivers_and_bridges_gaps():
    m = np.zeros((40, 60), dtype=bool)
    m[5:35, 5:25] = True
    m[5:35, 27:55] = True  # second part behind a 2-px wall ...
    m[15:22, 25:27] = True  # ... reached through a 7-px opening
    m[34:36, 5:55] = True  # a 1-px sliver below
    boxes = decompose_region(m, min_side=3)
    rects = [Box(c0, r0, c1, r1) for r0, c0, r1, c1 in boxes]
    Room(tuple(rects))  # one overlapping group
    Floorplan((Room(tuple(rects)),))
    assert boxes_iou(m, boxes) > 0.95
    assert all(min(r1 - r0, c1 - c0) >= 3 for r0, c0, r1, c1 in boxes)


def test_decompose_slanted_region_error_is_measured():
    yy, xx = np.mgrid[0:80, 0:80]
    tri = (xx + yy < 80) & (xx >= 0)
    boxes = decompose_region(tri, max_boxes=8, min_side=3)
    assert len(boxes) <= 8 + 8  # cap (+ bridges)
    assert 0.8 < boxes_iou(tri, boxes) < 1.0


def test_door_box_snaps_to_the_shared_wall():
    a = Room((Box(0, 0, 3, 3),))
    b = Room((Box(3.2, 1, 6, 5), Box(3.2, 4, 8, 5)))
    # opening reported off the wall and near the end of the facing overlap: snapped and clamped
    box = door_box(a, b, (3.0, 2.9), 0.9)
    assert box is not None
    Floorplan((a, b), (Door(box, (0, 1)),))
    assert box.x0 <= 3.0 and box.x1 >= 3.2 and math.isclose(box.width, box.height)
    assert box.y0 >= 1.0 - 1e-9 and box.y1 <= 3.0 + 1e-9
    # a door wider than the overlap shrinks to it
    box = door_box(a, b, (3.1, 2.0), 5.0)
    assert box.height <= 2.0 + 1e-9
    # rooms that share no wall get none
    assert door_box(a, Room((Box(5, 5, 6, 6),)), (4, 4), 0.9) is None


def test_find_openings_splits_a_door_region_by_room_pair():
    labels = np.full((30, 30), -1)
    labels[0:14, 0:14] = 0
    labels[0:14, 17:30] = 1
    labels[17:30, 0:30] = 2
    door = np.zeros((30, 30), dtype=bool)
    door[4:14, 14:17] = True  # vertical door between 0 and 1 ...
    door[14:17, 20:27] = True  # ... touching a horizontal one between 1 and 2
    door[14:17, 14:17] = True  # the corner joining them
    ops = find_openings(labels, door, resolution=0.1, max_gap=0.5)
    pairs = sorted((o.rooms, o.axis) for o in ops)
    assert pairs == [((0, 1), "x"), ((1, 2), "y")]
    widths = {o.rooms: o.width for o in ops}
    assert widths[(0, 1)] == pytest.approx(1.0) and widths[(1, 2)] == pytest.approx(0.7)


# ------------------------------------------------------------------------------------------------------
# HouseExpo
# ------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("make", [plan_l_shape, plan_with_hole])
def test_houseexpo_write_read_round_trip(tmp_path, make):
    plan = make()
    path = write_plan(plan, tmp_path / "h.json", format="houseexpo")
    data = json.loads(path.read_text())
    assert set(data) >= {"verts", "id", "room_category", "room_num", "bbox"}
    assert data["room_num"] == len(plan.rooms) and min(min(v) for v in data["verts"]) == pytest.approx(0.1)
    assert detect_format(path) == "houseexpo"
    back = read_plan(path)
    assert len(back.rooms) == len(plan.rooms) and len(back.doors) == len(plan.doors)
    assert sorted(r.category for r in back.rooms) == sorted(r.category for r in plan.rooms)
    assert free_iou(plan, back) > 0.97
    assert back.meta["conversion_error"] < 0.02


def test_round_trips_of_generated_plans(tmp_path):
    generate = pytest.importorskip("boxmap.world.generate").generate
    for seed in range(5):
        plan = generate(seed)
        assert read_plan(write_plan(plan, tmp_path / "n.json")) == plan
        back = read_plan(write_plan(plan, tmp_path / "h.json", format="houseexpo"))
        assert (len(back.rooms), len(back.doors)) == (len(plan.rooms), len(plan.doors))
        assert free_iou(plan, back) > 0.97


def test_houseexpo_outline_is_exact_for_box_plans():
    plan = plan_with_hole()
    poly = houseexpo.outline(plan)
    xs = {x for x, _ in poly}
    assert xs <= {0.0, 1.0, 2.0, 2.6, 3.0, 3.1, 3.2, 3.6, 4.0, 5.0, 6.0}  # box edges, bridge at x = 3.1
    # area of the outline (shoelace) = area of the free space
    a = 0.5 * abs(
        sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1], strict=True))
    )
    spec = GridSpec((200, 160), 0.05, (-1.0, -1.0))
    assert a == pytest.approx(rasterize(plan, spec).free_mask.sum() * 0.05**2, rel=1e-6)


@needs_data
def test_houseexpo_reader_matches_annotated_doors():
    """Recovered rooms and doors vs the hand-drawn annotation of three HouseExpo plans."""
    n_doors, n_hit, report = 0, 0, []
    for ann in sorted((DATA / "houseexpo" / "annotated").glob("*.json")):
        truth = json.loads(ann.read_text())
        plan = read_plan(DATA / "houseexpo" / "json" / ann.name)
        assert plan.meta["source"] == "houseexpo" and plan.meta["dropped_rooms"] == []
        centres = [np.mean(np.asarray(seg, float), axis=0) for seg in truth["door"]]
        dists = [min((math.dist(c, d.center) for d in plan.doors), default=math.inf) for c in centres]
        n_doors += len(centres)
        n_hit += sum(d <= 0.5 for d in dists)
        report.append(
            (ann.stem[:6], len(truth["areas"]), len(plan.rooms), len(centres), len(plan.doors), dists)
        )
        assert len(plan.rooms) == len(truth["areas"]), report[-1]
        assert abs(len(plan.doors) - len(centres)) <= 1, report[-1]
        assert plan.meta["conversion_error"] < 0.05 and plan.meta["min_room_iou"] > 0.95
    print("houseexpo annotated (id, rooms true/ours, doors true/ours, door-centre errors):", report)
    assert n_hit >= 0.8 * n_doors


@needs_data
def test_houseexpo_reader_on_all_samples():
    errs = {}
    for f in sorted((DATA / "houseexpo" / "json").glob("*.json")):
        plan = read_plan(f)
        errs[f.stem[:6]] = plan.meta["conversion_error"]
        assert plan.name == json.loads(f.read_text())["id"]
        assert len(plan.doors) >= len(plan.rooms) - 1
    print("houseexpo conversion error (1 - free-space IoU):", errs)
    rectilinear = {k: v for k, v in errs.items() if k != "524f0a"}  # 524f0a: slanted walls
    assert max(rectilinear.values()) < 0.03
    assert errs["524f0a"] < 0.7  # one slanted room cannot be joined by a door and is dropped


# ------------------------------------------------------------------------------------------------------
# RPLAN PNG and House-GAN++
# ------------------------------------------------------------------------------------------------------
def _room_masks(plan: Floorplan) -> list[np.ndarray]:
    spec = GridSpec((256, 256), rplan_png.DEFAULT_PIXEL_SIZE)
    rid = rasterize(plan, spec).room_id
    return [rid == i for i in range(len(plan.rooms))]


@needs_data
def test_rplan_png_and_houseganpp_agree_on_plan_0():
    a = read_plan(DATA / "rplan" / "png" / "0.png")
    b = read_plan(DATA / "rplan" / "houseganpp_json" / "0.json")
    assert a.meta["source"] == "rplan-png" and b.meta["source"] == "houseganpp"
    assert a.meta["pixel_size"] == b.meta["pixel_size"] == pytest.approx(18 / 256)
    assert len(a.rooms) == len(b.rooms) == 6
    ma, mb = _room_masks(a), _room_masks(b)
    ious = []
    for m in ma:
        best = max(range(len(mb)), key=lambda j: (m & mb[j]).sum() / (m | mb[j]).sum())
        ious.append(float((m & mb[best]).sum() / (m | mb[best]).sum()))
    print("rplan png vs house-gan++ room IoU:", [round(v, 3) for v in ious])
    assert min(ious) >= 0.9
    assert len(a.doors) == len(b.doors) == 5
    dd = [min(math.dist(d.center, e.center) for e in b.doors) for d in a.doors]
    assert max(dd) < 0.3
    assert len(a.meta["front_doors"]) == len(b.meta["front_doors"]) == 1
    assert a.meta["conversion_error"] < 0.01 and b.meta["conversion_error"] < 0.01
    cats = {r.category for r in a.rooms}
    assert {"living_room", "kitchen", "bathroom", "balcony"} <= cats


@needs_data
def test_houseganpp_other_samples():
    for f in sorted((DATA / "rplan" / "houseganpp_json").glob("*.json")):
        data = json.loads(f.read_text())
        plan = read_plan(f)
        n_rooms = sum(t not in (15, 17) for t in data["room_type"])
        assert len(plan.rooms) == n_rooms and len(plan.doors) == data["room_type"].count(17)
        assert plan.meta["conversion_error"] < 0.01


def test_rplan_png_synthetic(tmp_path):
    img = np.zeros((256, 256, 4), np.uint8)  # BGRA
    img[..., 1] = 13  # external
    img[40:100, 40:200, 1] = 16  # interior wall block ...
    img[43:97, 43:117, 1], img[43:97, 43:117, 0] = 0, 1  # living, instance 1
    img[43:97, 120:197, 1], img[43:97, 120:197, 0] = 3, 2  # bathroom, instance 2
    img[60:75, 117:120, 1] = 17  # interior door in the wall between them
    img[40:100, 40:200, 3] = 255
    path = tmp_path / "syn.png"
    cv2.imwrite(str(path), img)
    plan = read_plan(path, pixel_size=0.1)
    assert [r.category for r in plan.rooms] == ["living_room", "bathroom"]
    (box,) = plan.rooms[0].boxes
    assert box.as_tuple() == pytest.approx((4.3, 4.3, 11.7, 9.7))
    (door,) = plan.doors
    assert door.rooms == (0, 1) and door.width == pytest.approx(1.5)
    assert door.center == pytest.approx((11.85, 6.75))


# ------------------------------------------------------------------------------------------------------
# R2V
# ------------------------------------------------------------------------------------------------------
R2V_SMALL = (Path(__file__).parents[1] / "samples" / "r2v_two_rooms.txt").read_text()
"""Two rooms, a door between them and one to the outside (shared with the fuzz suite)."""


def test_r2v_scale_from_doors_and_from_parameter(tmp_path):
    path = tmp_path / "0001.txt"
    path.write_text(R2V_SMALL)
    plan = read_plan(path)
    assert plan.meta["scale_from"] == "doors"
    assert plan.meta["pixel_size"] == pytest.approx(r2v.DEFAULT_DOOR_WIDTH / 40)  # median door 40 px
    assert [r.category for r in plan.rooms] == ["bedroom", "kitchen"]
    assert plan.bbox.width == pytest.approx(200 * 0.02 - 0.15, abs=0.15)  # less one wall thickness
    (door,) = plan.doors
    assert door.center[0] == pytest.approx(100 * 0.02, abs=0.05) and door.width == pytest.approx(0.8, abs=0.1)
    assert plan.meta["exterior_doors"] == 1
    big = read_plan(path, pixel_size=0.05)
    assert big.meta["scale_from"] == "parameter" and big.meta["pixel_size"] == 0.05
    assert big.bbox.width == pytest.approx(200 * 0.05 - 0.15, abs=0.15)
    assert read_plan(path, door_width=1.6).meta["pixel_size"] == pytest.approx(0.04)


@needs_data
def test_r2v_reader_on_a_sample():
    files = sorted((DATA / "r2v" / "floorplan_representation").rglob("*.txt"))[::32]
    errs, dropped, rooms, sizes = [], 0, 0, []
    for f in files:
        plan = read_plan(f)
        assert plan.meta["scale_from"] == "doors"  # image resolutions vary: 0.002-0.08 m/px
        assert plan.meta["pixel_size"] == pytest.approx(0.8 / plan.meta["median_door_px"])
        sizes.append(max(plan.bbox.width, plan.bbox.height))
        errs.append(plan.meta["conversion_error"])
        dropped += len(plan.meta["dropped_rooms"])
        rooms += len(plan.rooms)
    med = float(np.median(errs))
    print(
        f"r2v: {len(files)} plans, {rooms} rooms kept, {dropped} dropped, conversion error median {med:.3f}",
        f"plan size median {np.median(sizes):.1f} m",
    )
    assert len(files) == 32
    assert 5 < float(np.median(sizes)) < 20
    assert med < 0.15 and dropped < 0.25 * (rooms + dropped)


# ------------------------------------------------------------------------------------------------------
# errors
# ------------------------------------------------------------------------------------------------------
def _raises(path, match, **kw):
    with pytest.raises(FormatError, match=match) as e:
        read_plan(path, **kw)
    assert str(path) in str(e.value) and e.value.path == str(path)
    return e.value


def test_errors_missing_and_unknown(tmp_path):
    _raises(tmp_path / "nope.json", "no such file")
    _raises(tmp_path / "nope.png", "no such file")
    _raises(tmp_path / "nope.txt", "no such file")
    (tmp_path / "plan.xyz").write_text("hello")
    _raises(tmp_path / "plan.xyz", "unknown floorplan format")
    (tmp_path / "other.json").write_text('{"hello": 1}')
    _raises(tmp_path / "other.json", "unknown JSON floorplan format")
    with pytest.raises(FormatError, match="cannot write format"):
        write_plan(plan_l_shape(), tmp_path / "x.png", format="rplan-png")
    assert set(FORMATS) == {"native", "houseexpo", "houseganpp", "rplan-png", "r2v"}


def test_errors_corrupt_json(tmp_path):
    good = native.to_dict(plan_l_shape())
    text = json.dumps(good)
    p = tmp_path / "trunc.json"
    p.write_text(text[: len(text) // 2])
    _raises(p, "invalid JSON")
    p.write_bytes(b"\xff\xfe\x00garbage")
    _raises(p, "cannot read|invalid JSON")
    cases = {
        "no_rooms": ({k: v for k, v in good.items() if k != "rooms"}, "missing key 'rooms'"),
        "bad_box": ({**good, "rooms": [{"category": "a", "boxes": [[0, 0, 1]]}]}, "box 0 in room 0"),
        "nan_box": ({**good, "rooms": [{"boxes": [[0, 0, "x", 1]]}]}, "finite numbers"),
        "degenerate": ({**good, "rooms": [{"boxes": [[0, 0, 0, 1]]}], "doors": []}, "degenerate"),
        "door_room": (
            {**good, "doors": [{"box": [2.7, 1.0, 3.65, 1.95], "rooms": [0, 7]}]},
            "refers to room 7",
        ),
        "overlap": (
            {**good, "rooms": [{"boxes": [[0, 0, 2, 2]]}, {"boxes": [[1, 1, 3, 3]]}], "doors": []},
            "not a valid floorplan: rooms 0 and 1 overlap",
        ),
        "unreachable": ({**good, "doors": []}, "no door reaches"),
        "version": ({**good, "version": 99}, "unsupported boxmap-floorplan version"),
    }
    for name, (data, match) in cases.items():
        p = tmp_path / f"{name}.json"
        p.write_text(json.dumps(data))
        _raises(p, match)


def test_errors_houseexpo_and_houseganpp(tmp_path):
    p = tmp_path / "he.json"
    p.write_text(json.dumps({"verts": [[0, 0], [1, 0]], "room_category": {}}))
    _raises(p, "at least 3 vertices")
    p.write_text(json.dumps({"verts": [[0, 0], [1, 0], ["a", 1]]}))
    _raises(p, "vertex 2")
    p.write_text(json.dumps({"verts": [[0, 0], [4, 0], [4, 4], [0, 4]], "room_category": {"Bed": [[0, 1]]}}))
    _raises(p, "'Bed' box")
    with pytest.raises(FormatError, match="missing key 'verts'"):
        houseexpo.from_dict({"x": 1}, p)
    g = tmp_path / "g.json"
    g.write_text(json.dumps({"room_type": [1, 2], "boxes": [[0, 0, 10, 10]]}))
    _raises(g, "'room_type' has 2 entries but 'boxes' has 1")
    g.write_text(json.dumps({"room_type": [17], "boxes": [[0, 0, 10, 10]]}))
    _raises(g, "no rooms")
    assert detect_format(g) == "houseganpp"
    with pytest.raises(FormatError, match="missing key 'boxes'"):
        houseganpp.from_dict({"room_type": [1]}, g)


def test_errors_images_and_text(tmp_path):
    p = tmp_path / "fake.png"
    p.write_text("this is not a png")
    _raises(p, "not a readable image")
    p.write_bytes(b"")
    _raises(p, "not a readable image")
    gray = tmp_path / "gray.png"
    cv2.imwrite(str(gray), np.zeros((16, 16), np.uint8))
    _raises(gray, "4 channels")
    empty = tmp_path / "rgba.png"
    cv2.imwrite(str(empty), np.zeros((16, 16, 4), np.uint8) + np.array([0, 13, 0, 0], np.uint8))
    _raises(empty, "no room pixels")
    t = tmp_path / "bad.txt"
    t.write_text("1\t2\t3\twall\n")
    _raises(t, "line 1")
    t.write_text("1\t2\tx\t4\twall\t1\t1\n")
    _raises(t, "not numbers")
    t.write_text("")
    _raises(t, "empty file")
    t.write_text("0\t0\t10\t0\twall\t1\t1\n")
    _raises(t, "no door lines")
    t.write_text("0\t0\t10\t0\tdoor\t1\t1\n")
    _raises(t, "no wall lines")
    t.write_text("0\t0\t10\t0\twall\t1\t1\n0\t0\t5\t0\tdoor\t1\t1\n")
    _raises(t, "no room could be recovered")
