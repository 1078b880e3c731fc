"""Calibration: queries matched one per ground-truth box, bins and ECE."""

import numpy as np

from boxmap.evaluation.calibration import match_queries, reliability


def test_each_ground_truth_box_takes_one_query_best_score_first():
    gt = np.array([[0.0, 0.0, 0.5, 0.5]])
    boxes = np.array([[0.0, 0.0, 0.5, 0.5], [0.01, 0.0, 0.5, 0.5], [0.6, 0.6, 0.9, 0.9]])
    tp = match_queries(boxes, np.array([0.4, 0.9, 0.8]), gt)
    assert tp.tolist() == [False, True, False]  # the duplicate with the higher score is the match
    assert not match_queries(boxes, np.ones(3), np.zeros((0, 4))).any()


def test_reliability_of_calibrated_and_overconfident_scores():
    rng = np.random.default_rng(0)
    s = rng.uniform(size=20000)
    calibrated = reliability(s, rng.uniform(size=s.size) < s)
    over = reliability(s, rng.uniform(size=s.size) < s ** 3)
    assert calibrated["ece"] < 0.02 < 0.1 < over["ece"]
    assert sum(b["n"] for b in calibrated["bins"]) == s.size == calibrated["queries"]
