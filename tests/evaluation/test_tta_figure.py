"""The mirror-fusion figure draws its rows (synthetic ones: the crop choice needs rollouts)."""

import numpy as np

from boxmap.evaluation.tta_figure import COLUMNS, tta_figure


def test_figure_of_two_rows(tmp_path):
    x = np.zeros((2, 128, 128), np.float32)
    x[0, 30:90, 20:100] = 1.0
    x[1, 40:80, 30:70] = 1.0
    box = np.array([[0.2, 0.25, 0.75, 0.7]])
    row = {"input": x, "gt": box, "alone": box[:0], "fused": box, "each": [box, box * 0.9],
           "matched": (0, 1), "gt_n": 1}
    out = tta_figure([row, row], tmp_path / "f.png", 8, "test")
    assert (tmp_path / "f.png").stat().st_size > 10_000 and out.endswith("f.png")
    assert len(COLUMNS) == 5
