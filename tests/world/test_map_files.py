"""Map files on the command line: ipa ground truth conversion on the shared maps, and bad maps (exit 2, one
line naming the file and the problem)."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import networkx as nx
import numpy as np
import pytest
import yaml
from skimage.measure import label as sk_label

from boxmap import cli
from boxmap.errors import BoxMapError, FormatError
from boxmap.world.__main__ import main
from boxmap.world.formats import (
    OccupancyMap,
    ipa_labels,
    ipa_map,
    map_world,
    read_map,
    read_rooms,
    write_map,
    write_plan,
)
from boxmap.world.formats.ipa import MIN_ROOM_AREA, doorway_mask
from boxmap.world.generate import generate
from boxmap.world.grid import FREE, OCCUPIED
from boxmap.world.worlds import load_worlds, world_files

IPA = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "ipa"
IPA_MAPS = ["office_a", "lab_ipa", "lab_a_scan", "Freiburg52_scan"]
needs_ipa = pytest.mark.skipif(not IPA.is_dir(), reason=f"ipa maps not found at {IPA}")


def _run(argv, capsys) -> tuple[int, str]:
    rc = cli.run(main, [str(a) for a in argv])
    return rc, capsys.readouterr().err


# ------------------------------------------------------------------------------------------------------
# ipa ground truth
# ------------------------------------------------------------------------------------------------------
@needs_ipa
@pytest.mark.parametrize("name", IPA_MAPS)
def test_ipa_labels_are_the_white_regions(name):
    gt = IPA / f"{name}_gt_segmentation.png"
    labels = ipa_labels(gt)
    img = cv2.imread(str(gt), cv2.IMREAD_COLOR)
    white = (img == 255).all(axis=2)
    comp = sk_label(white, connectivity=1)
    sizes = np.bincount(comp.ravel())[1:]
    big = int((sizes * 0.05**2 >= MIN_ROOM_AREA).sum())
    assert labels.max() == big == len(np.unique(labels)) - 1
    assert not labels[~white].any()
    for k in range(1, big + 1):  # each label is exactly one white component
        assert len(np.unique(comp[labels == k])) == 1


@needs_ipa
@pytest.mark.parametrize("name", IPA_MAPS)
def test_a_bare_ipa_map_reads_white_as_free(name):
    img = cv2.imread(str(IPA / f"{name}.png"), cv2.IMREAD_GRAYSCALE)
    m = read_map(IPA / f"{name}.png", resolution=0.05)
    free = m.grid == FREE
    assert np.array_equal(free, img >= 254)  # the light-grey walls of some maps (211, 221) are not free
    assert (m.grid[img < 89] == OCCUPIED).all()


@needs_ipa
@pytest.mark.parametrize("name", IPA_MAPS)
def test_ipa_convert_reads_back_with_doorways_open(tmp_path, capsys, name):
    gt = IPA / f"{name}_gt_segmentation.png"
    rc, err = _run(["convert", gt, "--resolution", "0.05", "--out", tmp_path / f"{name}.yaml"], capsys)
    assert rc == 0, err
    m = read_map(tmp_path / f"{name}.yaml")
    ref = ipa_map(gt)
    assert np.array_equal(m.grid, ref.grid) and np.array_equal(m.rooms, ref.rooms)
    assert m.resolution == 0.05 and m.n_rooms == ref.n_rooms > 0
    doors = doorway_mask(gt)
    assert doors.any() and (m.grid[doors] == FREE).all() and not m.rooms[doors].any()
    # the robot's map is one building: every labelled room reaches every other through doors
    w = map_world(m)
    g = nx.Graph()
    g.add_nodes_from(range(len(w.meta["room_labels"])))
    g.add_edges_from(w.door_rooms.tolist())
    assert len(w.meta["room_labels"]) == m.n_rooms and nx.is_connected(g)
    hits = _doorways_with_a_door(m, w, doors)
    assert len(hits) >= 0.9 * m.n_rooms and np.mean(hits) >= 0.9


def _doorways_with_a_door(m, w, doors) -> list[bool]:
    """For each doorway line (8-connected piece of doorway pixels) at least 0.3 m long (the narrowest door)
    between two rooms: whether a door of two of those rooms lies within 0.5 m of its centre."""
    index = {label: k for k, label in enumerate(w.meta["room_labels"])}
    n, comp = cv2.connectedComponents(doors.astype(np.uint8), connectivity=8)
    boxes = [w.spec.box_to_world(b) for b in w.door_boxes]
    hits = []
    for c in range(1, n):
        piece = comp == c
        around = cv2.dilate(piece.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
        near = {index[v] for v in np.unique(m.rooms[around]).tolist() if v in index}
        if len(near) < 2:
            continue
        rr, cc = np.nonzero(piece)
        if max(np.ptp(rr), np.ptp(cc)) + 1 < 0.3 / m.resolution:
            continue
        x, y = (cc.mean() + 0.5) * m.resolution, (rr.mean() + 0.5) * m.resolution
        hits.append(any(set(p.tolist()) <= near and b[0] - 0.5 <= x <= b[2] + 0.5
                        and b[1] - 0.5 <= y <= b[3] + 0.5 for b, p in zip(boxes, w.door_rooms, strict=True)))
    return hits


@needs_ipa
@pytest.mark.slow
def test_ipa_convert_and_render_as_the_issue_writes_them(tmp_path, capsys):
    out = tmp_path / "office_a.yaml"
    gt = IPA / "office_a_gt_segmentation.png"
    assert _run(["convert", gt, "--resolution", "0.05", "--out", out], capsys)[0] == 0
    assert _run(["render", out, "--out", tmp_path / "office_a.png"], capsys)[0] == 0
    assert cv2.imread(str(tmp_path / "office_a.png")) is not None
    assert cli.run(main, ["info", str(out)]) == 0
    info = json.loads(capsys.readouterr().out)
    assert len(info["rooms"]) == read_map(out).n_rooms and len(info["doors"]) >= len(info["rooms"]) - 1


# ------------------------------------------------------------------------------------------------------
# bad maps
# ------------------------------------------------------------------------------------------------------
def _map_yaml(tmp_path: Path, **overrides) -> Path:
    cv2.imwrite(str(tmp_path / "m.pgm"), np.full((6, 8), 254, np.uint8))
    keys = {"image": "m.pgm", "resolution": 0.05, "origin": [0.0, 0.0, 0.0], "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196}
    keys.update(overrides)
    keys = {k: v for k, v in keys.items() if v is not None}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(keys), encoding="utf-8")
    return tmp_path / "m.yaml"


def _bad(tmp_path: Path, case: str) -> tuple[Path, Path, str]:
    """(file given to the CLI, file the message must name, words it must say)."""
    y = tmp_path / "m.yaml"
    if case == "missing image":
        return _map_yaml(tmp_path, image="nope.pgm"), tmp_path / "nope.pgm", "no such file"
    if case == "no resolution":
        return _map_yaml(tmp_path, resolution=None), y, "resolution"
    if case in ("zero resolution", "negative resolution", "nan resolution"):
        value = {"zero resolution": 0, "negative resolution": -0.05, "nan resolution": float("nan")}[case]
        return _map_yaml(tmp_path, resolution=value), y, "resolution"
    if case == "float image":
        cv2.imwrite(str(tmp_path / "f.tiff"), np.ones((6, 8), np.float32))
        return _map_yaml(tmp_path, image="f.tiff"), tmp_path / "f.tiff", "8- or 16-bit"
    if case == "labels of another size":
        cv2.imwrite(str(tmp_path / "r.png"), np.ones((5, 8), np.uint16))
        return _map_yaml(tmp_path, rooms="r.png"), tmp_path / "r.png", "5x8"
    if case == "corrupt yaml":
        y.write_text("image: [m.pgm\nresolution: 0.05", encoding="utf-8")
        return y, y, "invalid YAML"
    if case == "corrupt png":
        (tmp_path / "c.png").write_bytes(b"\x89PNG\r\n\x1a\n garbage")
        return _map_yaml(tmp_path, image="c.png"), tmp_path / "c.png", "not a readable image"
    if case == "bare image without resolution":
        cv2.imwrite(str(tmp_path / "b.pgm"), np.full((6, 8), 254, np.uint8))
        return tmp_path / "b.pgm", tmp_path / "b.pgm", "resolution"
    if case == "ipa without its map":
        cv2.imwrite(str(tmp_path / "x_gt_segmentation.png"), np.full((6, 8), 255, np.uint8))
        return tmp_path / "x_gt_segmentation.png", tmp_path / "x_gt_segmentation.png", "x.png"
    raise AssertionError(case)


BAD = ["missing image", "no resolution", "zero resolution", "negative resolution", "nan resolution",
       "float image", "labels of another size", "corrupt yaml", "corrupt png",
       "bare image without resolution", "ipa without its map"]


@pytest.mark.parametrize("case", BAD)
@pytest.mark.parametrize("command", ["render", "convert"])
def test_bad_maps_exit_2_with_one_line(tmp_path, capsys, case, command):
    src, named, words = _bad(tmp_path, case)
    out = ["--out", tmp_path / ("o.png" if command == "render" else "o.yaml")]
    rc, err = _run([command, src, *out], capsys)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and str(named) in lines[0] and words in lines[0], err


@pytest.mark.parametrize("source", ["b.pgm", "plan.json"])
def test_bad_resolution_argument(tmp_path, capsys, source):
    cv2.imwrite(str(tmp_path / "b.pgm"), np.full((6, 8), 254, np.uint8))
    write_plan(generate(0, 3), tmp_path / "plan.json")
    for value in ("0", "-1", "nan", "inf"):
        argv = ["convert", tmp_path / source, "--resolution", value, "--out", tmp_path / "o.yaml"]
        rc, err = _run(argv, capsys)
        assert rc == 2 and "resolution" in err and str(tmp_path / source) in err
        assert len(err.strip().splitlines()) == 1


def test_a_plan_converts_to_a_labelled_map(tmp_path, capsys):
    plan = generate(4, 5)
    write_plan(plan, tmp_path / "plan.json")
    assert _run(["convert", tmp_path / "plan.json", tmp_path / "plan.yaml"], capsys)[0] == 0
    m = read_map(tmp_path / "plan.yaml")
    assert m.resolution == 0.05 and m.n_rooms == len(plan.rooms)
    assert _run(["convert", tmp_path / "plan.yaml", tmp_path / "x.json"], capsys)[0] == 2


def test_a_folder_of_maps_and_plans(tmp_path, capsys):
    plan = generate(2, 4)
    write_plan(plan, tmp_path / "a_plan.json")
    assert _run(["convert", tmp_path / "a_plan.json", tmp_path / "b_map.yaml"], capsys)[0] == 0
    cv2.imwrite(str(tmp_path / "c_gt_segmentation.png"), np.full((40, 60), 255, np.uint8))
    cv2.imwrite(str(tmp_path / "c.png"), np.full((40, 60), 255, np.uint8))
    (tmp_path / "d_broken.yaml").write_text("image: [", encoding="utf-8")
    (tmp_path / "notes.txt.bak").write_text("x", encoding="utf-8")
    names = [p.name for p in world_files(tmp_path)]
    assert names == ["a_plan.json", "b_map.yaml", "c_gt_segmentation.png", "d_broken.yaml"]
    worlds = load_worlds(tmp_path)
    assert [n for n, _ in worlds] == ["a_plan", "b_map", "c"]
    assert "d_broken.yaml" in capsys.readouterr().err
    by_name = dict(worlds)
    assert len(np.unique(by_name["b_map"].room_box_room)) == len(plan.rooms)
    with pytest.raises(BoxMapError):
        load_worlds(tmp_path / "a_plan.json")


def test_read_rooms_from_each_kind_of_file(tmp_path, capsys):
    m = OccupancyMap(np.full((6, 8), FREE, np.uint8), 0.05, rooms=np.arange(48, dtype=np.int32).reshape(6, 8))
    write_map(m, tmp_path / "m.yaml")
    assert np.array_equal(read_rooms(tmp_path / "m.yaml"), m.rooms)
    assert np.array_equal(read_rooms(tmp_path / "m_rooms.png"), m.rooms)
    write_map(OccupancyMap(m.grid, 0.05), tmp_path / "bare.yaml")
    with pytest.raises(FormatError, match="no room labels"):
        read_rooms(tmp_path / "bare.yaml")
    cv2.imwrite(str(tmp_path / "rgb.png"), np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(FormatError, match="one channel"):
        read_rooms(tmp_path / "rgb.png")
