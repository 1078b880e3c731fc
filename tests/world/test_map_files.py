"""Map files on the command line: ipa ground truth conversion on the shared maps, and bad maps (exit 2, one
line naming the file and the problem)."""

from __future__ import annotations

from pathlib import Path

import cv2
import networkx as nx
import numpy as np
import pytest
import yaml
from skimage.measure import label as sk_label

from boxmap import cli
from boxmap.world.__main__ import main
from boxmap.world.formats import ipa_labels, ipa_map, map_world, read_map
from boxmap.world.formats.ipa import MIN_ROOM_AREA, doorway_mask
from boxmap.world.grid import FREE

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


@needs_ipa
@pytest.mark.slow
def test_ipa_convert_and_render_as_the_issue_writes_them(tmp_path, capsys):
    out = tmp_path / "office_a.yaml"
    gt = IPA / "office_a_gt_segmentation.png"
    assert _run(["convert", gt, "--resolution", "0.05", "--out", out], capsys)[0] == 0
    assert _run(["render", out, "--out", tmp_path / "office_a.png"], capsys)[0] == 0
    assert cv2.imread(str(tmp_path / "office_a.png")) is not None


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


def test_bad_resolution_argument_for_a_bare_image(tmp_path, capsys):
    cv2.imwrite(str(tmp_path / "b.pgm"), np.full((6, 8), 254, np.uint8))
    for value in ("0", "-1", "nan", "inf"):
        argv = ["convert", tmp_path / "b.pgm", "--resolution", value, "--out", tmp_path / "o.yaml"]
        rc, err = _run(argv, capsys)
        assert rc == 2 and "resolution" in err and len(err.strip().splitlines()) == 1
