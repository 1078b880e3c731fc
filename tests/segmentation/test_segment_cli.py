"""``python -m boxmap.segment`` and ``segment score``: outputs, bad inputs (exit 2, one line), ipa maps."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from boxmap import cli
from boxmap.segment import main
from boxmap.world.formats.map_world import plan_map
from boxmap.world.formats.occupancy import write_map
from boxmap.world.generate import generate

IPA = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "ipa"
IPA_MAPS = ("office_a", "lab_ipa", "lab_a_scan", "Freiburg52_scan")


@pytest.fixture(scope="module")
def plan_yaml(tmp_path_factory) -> Path:
    """A generated plan as a ROS map YAML with its room labels."""
    out = tmp_path_factory.mktemp("plan") / "plan.yaml"
    write_map(plan_map(generate(1_000_002, 5), 0.05), out)
    return out


def _one_line_error(capsys, argv, *words):
    assert cli.run(main, argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "\n" not in err, err
    for w in words:
        assert w in err, err
    return err


def test_segment_writes_labels_graph_overlay_and_scores(plan_yaml, tmp_path, capsys):
    out = tmp_path / "seg"
    assert cli.run(main, [str(plan_yaml), "--method", "distance", "--out", str(out), "--no-progress"]) == 0
    rooms = cv2.imread(str(out / "rooms.png"), cv2.IMREAD_UNCHANGED)
    assert rooms.dtype == np.uint16 and rooms.ndim == 2
    graph = json.loads((out / "graph.json").read_text())
    assert len(graph["rooms"]) == rooms.max() and graph["shape"] == list(rooms.shape)
    assert (out / "overlay.png").stat().st_size > 0
    capsys.readouterr()
    assert cli.run(main, ["score", str(plan_yaml), str(out / "rooms.png")]) == 0
    line = capsys.readouterr().out.strip()
    s = json.loads(line)
    assert set(s) == {"precision", "recall", "f1_iou50", "gt_rooms", "pred_rooms"}
    assert s["gt_rooms"] == 5 and s["recall"] > 0.8


def test_bad_inputs_exit_2_with_one_line(plan_yaml, tmp_path, capsys):
    _one_line_error(capsys, [str(tmp_path / "missing.png"), "--resolution", "0.05", "--out", str(tmp_path)],
                    "missing.png")
    png = tmp_path / "map.png"
    cv2.imwrite(str(png), np.full((40, 40), 255, np.uint8))
    _one_line_error(capsys, [str(png), "--out", str(tmp_path)], "map.png", "resolution")
    _one_line_error(capsys, [str(png), "--resolution", "-1", "--out", str(tmp_path)], "map.png")
    _one_line_error(capsys, [str(plan_yaml), "--out", str(tmp_path), "--set", "segment.nope=1"], "segment")
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.ones((10, 10), np.uint16))
    _one_line_error(capsys, ["score", str(plan_yaml), str(small)], "small.png")
    _one_line_error(capsys, ["score", str(png), str(tmp_path / "none.png")], "none.png")
    _one_line_error(capsys, ["score", str(png), str(png), "--resolution", "0"], "resolution")


def test_help_explains_both_commands(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "rooms.png" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["score", "--help"])
    assert "Bormann" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.skipif(not IPA.is_dir(), reason="../shared/data/ipa is not there")
@pytest.mark.parametrize("name", IPA_MAPS)
def test_ipa_maps_network_at_least_the_distance_baseline(name, tmp_path, capsys):
    """Each ipa map: the network's F1 is at least the distance baseline's, and its recall stays high."""
    scores = {}
    for method in ("network", "distance"):
        out = tmp_path / method
        argv = [str(IPA / f"{name}.png"), "--resolution", "0.05", "--method", method, "--out", str(out),
                "--no-progress"]
        assert cli.run(main, argv) == 0
        capsys.readouterr()
        assert cli.run(main, ["score", str(IPA / f"{name}_gt_segmentation.png"), str(out / "rooms.png")]) == 0
        scores[method] = json.loads(capsys.readouterr().out)
    assert scores["network"]["f1_iou50"] >= scores["distance"]["f1_iou50"], scores
    assert scores["network"]["recall"] >= 0.9, scores
