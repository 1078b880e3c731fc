"""The segmentation score (Bormann et al.'s precision and recall, one-to-one F1 at IoU > 0.5): properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from boxmap.errors import BoxMapError
from boxmap.segmentation.score import segmentation_score

RES = 0.05  # m/px: a 20 x 20 px room is 1 m²


def _rooms(n: int = 4, side: int = 40) -> np.ndarray:
    """``n`` square rooms of ``side`` px in a row, one pixel of wall (0) between them."""
    lab = np.zeros((side + 2, n * (side + 1) + 1), np.int32)
    for k in range(n):
        lab[1 : side + 1, 1 + k * (side + 1) : 1 + k * (side + 1) + side] = k + 1
    return lab


def test_identical_labels_score_one():
    gt = _rooms()
    s = segmentation_score(gt, gt, RES)
    assert (s["precision"], s["recall"], s["f1_iou50"]) == (1.0, 1.0, 1.0)
    assert s["gt_rooms"] == s["pred_rooms"] == 4


@settings(max_examples=20, deadline=None)
@given(st.permutations(list(range(1, 5))))
def test_renumbering_the_prediction_changes_nothing(perm):
    gt = _rooms()
    lut = np.array([0, *perm])
    assert segmentation_score(gt, lut[gt], RES) == segmentation_score(gt, gt, RES)


def test_a_split_room_lowers_recall_not_precision():
    gt = _rooms()
    pred = gt.copy()
    pred[:, :21][gt[:, :21] == 1] = 9  # room 1 cut in two halves
    s = segmentation_score(gt, pred, RES)
    assert s["precision"] == 1.0
    assert s["recall"] < 1.0
    assert s["pred_rooms"] == 5
    assert s["f1_iou50"] < 1.0


def test_merged_rooms_lower_precision_not_recall():
    gt = _rooms()
    pred = np.where(gt == 2, 1, gt)  # rooms 1 and 2 as one
    s = segmentation_score(gt, pred, RES)
    assert s["recall"] == 1.0
    assert s["precision"] < 1.0
    assert s["f1_iou50"] < 1.0


def test_rooms_under_one_square_metre_are_left_out_on_both_sides():
    gt = _rooms(side=40)
    pred = gt.copy()
    pred[1:5, 1:5] = 7  # a 0.04 m² speck inside room 1
    gt2 = gt.copy()
    gt2[1:4, 1:4] = 8
    assert segmentation_score(gt2, pred, RES)["pred_rooms"] == 4
    assert segmentation_score(gt2, pred, RES)["gt_rooms"] == 4
    coarse = segmentation_score(gt2, pred, resolution=1.0)  # 1 m pixels: the specks are rooms
    assert coarse["pred_rooms"] == 5 and coarse["gt_rooms"] == 5


def test_one_to_one_matching_counts_each_room_once():
    gt = _rooms(n=2)
    pred = np.where(gt > 0, 1, 0)  # one predicted room over two: IoU 0.5 at most, no match
    s = segmentation_score(gt, pred, RES)
    assert s["f1_iou50"] == 0.0


def test_an_empty_prediction_scores_zero():
    s = segmentation_score(_rooms(), np.zeros_like(_rooms()), RES)
    assert (s["precision"], s["recall"], s["f1_iou50"], s["pred_rooms"]) == (0.0, 0.0, 0.0, 0)


def test_bad_inputs_raise():
    with pytest.raises(BoxMapError, match="differ in size"):
        segmentation_score(_rooms(), _rooms()[:, :-3], RES)
    with pytest.raises(BoxMapError, match="resolution"):
        segmentation_score(_rooms(), _rooms(), 0.0)
