"""Room / door F1 and TSDF MAE helpers."""

import pytest
import torch

from boxmap.objectives.metrics import door_f1, f1_scores, match_count, predicted_tsdf, room_f1, tsdf_mae


def _outputs():
    boxes = torch.tensor([[[0.1, 0.1, 0.4, 0.4], [0.42, 0.1, 0.9, 0.4], [0.5, 0.5, 0.6, 0.6]]])
    logits = torch.tensor([[5.0, 5.0, -5.0]])
    door_boxes = torch.zeros(1, 3, 3, 4)
    door_boxes[0, 0, 1] = door_boxes[0, 1, 0] = torch.tensor([0.39, 0.2, 0.43, 0.24])
    door_logits = torch.full((1, 3, 3), -1e4)
    door_logits[0, 0, 1] = door_logits[0, 1, 0] = 3.0
    return {"pred_logits": logits, "pred_boxes": boxes, "door_boxes": door_boxes, "door_logits": door_logits}


def test_room_and_door_f1():
    out = _outputs()
    gt = {
        "room_boxes": torch.tensor([[0.1, 0.1, 0.4, 0.4], [0.1, 0.5, 0.4, 0.9]]),
        "door_boxes": torch.tensor([[0.39, 0.2, 0.43, 0.24]]),
    }
    r = room_f1(out, [gt])
    assert (r["tp"], r["fp"], r["fn"]) == (1, 1, 1) and r["f1"] == pytest.approx(0.5)
    d = door_f1(out, [gt])
    assert d["f1"] == 1.0
    assert door_f1(out, [dict(gt, door_boxes=torch.zeros(0, 4))])["precision"] == 0.0


def test_match_count_is_one_to_one():
    gt = torch.tensor([[0.0, 0.0, 0.5, 0.5]])
    pred = torch.tensor([[0.0, 0.0, 0.5, 0.5], [0.01, 0.0, 0.5, 0.5]])
    assert match_count(pred, gt) == 1 and match_count(pred[:0], gt) == 0
    assert f1_scores(0, 0, 0)["f1"] == 1.0


def test_predicted_tsdf_and_mae():
    out = _outputs()
    hard = predicted_tsdf(out, 16, 16, 2.0)
    assert hard.shape == (1, 16, 16) and hard.min() >= -1 and hard.max() <= 1
    assert tsdf_mae(hard, hard) == 0.0
    assert tsdf_mae(torch.zeros(2, 2), torch.ones(2, 2)) == 1.0


def test_prediction_counts_of_crop_predictions():
    import numpy as np

    from boxmap.model.postprocess import CropPrediction, outputs_to_predictions
    from boxmap.objectives.metrics import prediction_counts

    gt = {
        "room_boxes": torch.tensor([[0.1, 0.1, 0.4, 0.4], [0.1, 0.5, 0.4, 0.9]]),
        "door_boxes": torch.tensor([[0.39, 0.2, 0.43, 0.24]]),
    }
    c = prediction_counts(outputs_to_predictions(_outputs()), [gt])
    assert c == {"room": (1, 2, 2), "door": (1, 1, 1)}  # the same counts as room_f1 / door_f1
    empty = CropPrediction(*(np.zeros((0, 4), np.float32),) * 2, np.zeros((0, 4), np.float32),
                           np.zeros((0, 2), np.int64), np.zeros(0, np.float32))
    assert prediction_counts([empty], [gt]) == {"room": (0, 0, 2), "door": (0, 0, 1)}
