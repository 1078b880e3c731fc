"""Room recall and precision: one-to-one matches at IoU >= 0.5 of final-map and ground-truth rooms."""

import numpy as np

from boxmap.explore.metrics import (
    graph_room_masks,
    gt_room_masks,
    iou_matrix,
    matched_pairs,
    room_match,
    room_scores,
)
from boxmap.mapping.topo import TopoGraph

SHAPE = (20, 40)


def room_id_of(*boxes):
    """``room_id`` with room i = the cells of ``boxes[i]`` (row slice, column slice)."""
    rid = np.full(SHAPE, -1, np.int16)
    for i, (rs, cs) in enumerate(boxes):
        rid[rs, cs] = i
    return rid


# three 10 x 10 rooms side by side; continuous pixel boxes (u0, v0, u1, v1) = (col0, row0, col1, row1)
ROOMS = [(slice(5, 15), slice(2, 12)), (slice(5, 15), slice(14, 24)), (slice(5, 15), slice(26, 36))]
BOXES = [(2, 5, 12, 15), (14, 5, 24, 15), (26, 5, 36, 15)]


def scores(boxes):
    return room_scores(room_id_of(*ROOMS), graph_room_masks(TopoGraph.from_boxes(SHAPE, boxes), SHAPE))


def test_a_perfect_graph_scores_one_and_its_masks_are_the_ground_truth():
    g = TopoGraph.from_boxes(SHAPE, BOXES)
    masks, gt = graph_room_masks(g, SHAPE), gt_room_masks(room_id_of(*ROOMS))
    assert np.array_equal(iou_matrix(gt, masks), np.eye(3))
    assert scores(BOXES) == {"room_recall": 1.0, "room_precision": 1.0}


def test_an_l_shaped_room_of_two_boxes_is_one_room():
    rid = room_id_of(*ROOMS)
    rid[15:19, 2:12] = 0  # room 0 grows a leg below: two boxes of one room
    boxes = [(2, 5, 12, 15), (2, 5, 6, 19), *BOXES[1:]]  # the tall box overlaps the first: one group
    g = TopoGraph.from_boxes(SHAPE, boxes)
    assert len(g.room_groups()) == 3
    assert room_match(gt_room_masks(rid), graph_room_masks(g, SHAPE)) == (1.0, 1.0)


def test_merging_two_rooms_lowers_recall_and_precision():
    merged = [(2, 5, 24, 15), BOXES[2]]  # rooms 0 and 1 as one box (and the wall between): IoU 100/220
    s = scores(merged)
    assert s["room_recall"] == 1 / 3 and s["room_precision"] == 1 / 2


def test_an_extra_room_lowers_precision_only():
    s = scores([*BOXES, (2, 16, 12, 19)])
    assert s["room_recall"] == 1.0 and s["room_precision"] == 3 / 4


def test_the_iou_threshold_is_inclusive_at_one_half():
    def recall(box):
        return scores([box, *BOXES[1:]])["room_recall"]

    assert recall((2, 5, 12, 15)) == 1.0
    assert recall((2, 5, 7, 15)) == 1.0  # half of room 0: IoU 50/100 = 0.5 exactly
    assert recall((2, 6, 7, 15)) == 2 / 3  # 45/100 just below
    gt0 = gt_room_masks(room_id_of(*ROOMS))[:1]
    for box, iou in (((2, 5, 7, 15), 0.5), ((2, 6, 7, 15), 0.45), ((2, 5, 12, 16), 100 / 110)):
        pred = graph_room_masks(TopoGraph.from_boxes(SHAPE, [box]), SHAPE)
        assert np.isclose(iou_matrix(gt0, pred)[0, 0], iou)


def test_hungarian_finds_more_pairs_than_greedy_by_iou():
    ious = np.array([[0.9, 0.6], [0.55, 0.1]])  # greedy takes (0, 0), then (1, 1) fails
    assert sorted(matched_pairs(ious)) == [(0, 1), (1, 0)]
    assert matched_pairs(np.array([[0.49]])) == [] and matched_pairs(np.zeros((0, 3))) == []


def test_empty_sides_and_a_map_without_rooms():
    gt = gt_room_masks(room_id_of(*ROOMS))
    assert room_match(gt, []) == (0.0, 1.0)
    assert room_match([], []) == (1.0, 1.0)
    assert room_scores(room_id_of(*ROOMS), None) == {"room_recall": None, "room_precision": None}
