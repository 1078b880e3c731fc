"""The error analysis's classes: each ground-truth room in the class its final-map rooms make it."""

import numpy as np

from boxmap.evaluation.room_errors import door_classes, room_classes
from boxmap.world.grid import FREE, UNKNOWN


def mask(r0, r1, c0, c1, shape=(60, 60)):
    m = np.zeros(shape, bool)
    m[r0:r1, c0:c1] = True
    return m


def test_room_classes_tell_the_failures_apart():
    gt = [mask(0, 10, 0, 10), mask(0, 10, 12, 22), mask(0, 10, 24, 34), mask(20, 30, 0, 20),
          mask(20, 30, 30, 40), mask(40, 50, 0, 10), mask(40, 50, 20, 30), mask(40, 50, 40, 50)]
    pred = [
        mask(0, 10, 0, 10),                        # room 0 matched
        mask(0, 10, 12, 34),                       # rooms 1 and 2 merged
        mask(20, 30, 0, 9), mask(20, 30, 11, 20),  # room 3 split in two
        mask(20, 23, 30, 40),                      # room 4 truncated
        mask(52, 58, 52, 58),                      # a phantom
    ]
    acc = np.full((60, 60), UNKNOWN, np.uint8)
    acc[gt[5]] = FREE                              # room 5 measured, no room for it
    classes, phantom = room_classes(gt, pred, acc, door_seen=[False] * 6 + [True, False])
    assert classes == ["matched", "merged", "merged", "split", "truncated", "missed, measured",
                       "missed, unmeasured, doorway measured", "missed, unmeasured"]
    assert phantom == 1
    # matched at IoU >= 0.5 but with a fifth of it missing (an L-room's leg): counted apart
    classes, _ = room_classes([mask(0, 10, 0, 10)], [mask(0, 10, 0, 8)], acc, [False])
    assert classes == ["matched, part missing"]
    # a room over twice its size is overgrown, not matched
    classes, _ = room_classes([mask(0, 10, 0, 10)], [mask(0, 20, 0, 14)], acc, [False])
    assert classes == ["overgrown"]


def test_door_classes_by_centre_distance():
    gt = np.array([[0, 0, 6, 6], [50, 50, 56, 56], [100, 100, 106, 106]], float)
    pred = np.array([[1, 1, 7, 7], [58, 58, 64, 64], [200, 200, 206, 206]], float)
    classes, phantom = door_classes(gt, pred)
    assert classes == ["found", "misplaced", "missing"] and phantom == 1
    assert door_classes(gt, np.zeros((0, 4)))[0] == ["missing"] * 3


def test_error_analysis_writes_its_classes_for_every_ground_truth_room(tmp_path):
    import json

    from boxmap.evaluation.error_analysis import main

    out = tmp_path / "err"
    args = ["--out", str(out), "--worst", "1", "--no-progress", "eval.n_plans=1", "eval.n_starts=1"]
    assert main(args) == 0
    data = json.loads((out / "errors.json").read_text())
    (ep,) = data["episodes"]
    t = data["totals"]
    assert len(ep["rooms"]) == t["ground_truth_rooms"] == sum(t["rooms"].values()) > 0
    assert sum(t["doors"].values()) == t["ground_truth_doors"]
    assert ep["room_recall"]["ground truth"] == 1.0  # ground-truth boxes find every room
    assert (out / "worst.png").stat().st_size > 10_000 and (out / "worst_whole.png").is_file()
    assert "| matched |" in (out / "errors.md").read_text()
