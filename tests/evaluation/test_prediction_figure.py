"""``python -m boxmap.predict show``: a titled figure of held-out crops and the model's predictions."""

import cv2
import numpy as np

from boxmap.evaluation.prediction_figure import COLUMNS, crop_predictions
from boxmap.predict import main


def test_crop_predictions_hold_what_the_figure_draws():
    rows, gamma = crop_predictions(n_crops=2, n_plans=2)
    assert len(rows) == 2 and gamma > 0
    for r in rows:
        assert r["input"].shape == (2, 128, 128)
        assert r["pred_tsdf"].shape == r["tsdf"].shape == (128, 128)
        assert np.abs(r["pred_tsdf"]).max() <= 1.0 + 1e-6
        assert r["pred_rooms"].ndim == 2 and r["pred_rooms"].shape[1] == 4
        assert len(r["pred_rooms"]) > 0  # the shipped model finds rooms in a measured crop


def test_show_writes_a_png_with_one_row_per_crop(tmp_path):
    out = tmp_path / "pred.png"
    assert main(["show", "--crops", "1", "--out", str(out)]) == 0
    one = cv2.imread(str(out))
    assert main(["show", "--crops", "2", "--out", str(out)]) == 0
    two = cv2.imread(str(out))
    assert one is not None and two is not None
    assert two.shape[0] > 1.5 * one.shape[0] * 0.8  # a second row of panels
    assert len(COLUMNS) == 5


def test_show_titles_the_model_by_name_or_by_its_file(tmp_path, monkeypatch):
    import boxmap.predict as predict

    titles = []
    monkeypatch.setattr(predict, "prediction_figure",
                        lambda rows, gamma, out, title, inputs: titles.append(title))
    out = str(tmp_path / "p.png")
    assert main(["show", "--crops", "1", "--out", out, "--name", "model=small, shipped"]) == 0
    assert main(["show", "--crops", "1", "--out", out]) == 0
    assert titles[0].startswith("model=small, shipped on val crops")
    assert titles[1].startswith("boxmap_small.pt on val crops")
