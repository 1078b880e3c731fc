"""Test-time mirror fusion (boxmap.model.tta): boxes come back to the crop's frame, an equivariant net's
prediction is unchanged, a net that ignores the mirror is outvoted."""

import numpy as np
import pytest
import torch

from boxmap.model.tta import VIEWS, fuse, mirrored, tta_predictions, unmirror_boxes
from boxmap.model.weights import Predictor


def _free_box(img: torch.Tensor) -> torch.Tensor:
    """Normalised (x0, y0, x1, y1) of the free cells (> 0) of ``img [H, W]``."""
    h, w = img.shape
    rows = torch.nonzero(img.any(1)).flatten()
    cols = torch.nonzero(img.any(0)).flatten()
    return torch.tensor([cols[0] / w, rows[0] / h, (cols[-1] + 1) / w, (rows[-1] + 1) / h])


class BoxOfFreeSpace(torch.nn.Module):
    """One sure room: the free cells' bounding box; one unsure query; doors: a small box at the room's
    left edge (equivariant: it follows the mirror)."""

    def forward(self, x):
        b = torch.stack([_free_box(s[0] > 0) for s in x]).float()
        n = len(x)
        boxes = torch.stack([b, torch.tensor([[0.0, 0.0, 0.2, 0.2]]).expand(n, 4)], 1)
        logits = torch.tensor([[6.0, -6.0]]).expand(n, 2)
        door = torch.stack([b[:, 0] - 0.02, (b[:, 1] + b[:, 3]) / 2 - 0.02, b[:, 0] + 0.02,
                            (b[:, 1] + b[:, 3]) / 2 + 0.02], 1)[:, None]
        return {"pred_logits": logits, "pred_boxes": boxes, "door_map_logits": torch.full((n, 1), 6.0),
                "door_map_boxes": door}


class FixedCorner(torch.nn.Module):
    """A sure room in the top-left quarter whatever the input: not equivariant."""

    def forward(self, x):
        n = len(x)
        return {"pred_logits": torch.full((n, 1), 6.0),
                "pred_boxes": torch.tensor([[[0.0, 0.0, 0.4, 0.4]]]).expand(n, 1, 4),
                "door_map_logits": torch.full((n, 1), -6.0), "door_map_boxes": torch.zeros(n, 1, 4)}


def _crop() -> torch.Tensor:
    x = torch.zeros(1, 2, 32, 32)
    x[0, 0, 4:12, 6:26] = 1.0  # an off-centre free rectangle
    return x


@pytest.mark.parametrize("view", range(8))
def test_unmirror_undoes_each_view(view):
    x = _crop()
    seen = _free_box(mirrored(x, 8)[view, 0] > 0).numpy()
    np.testing.assert_allclose(unmirror_boxes(seen, view), _free_box(x[0, 0] > 0).numpy(), atol=1e-6)


@pytest.mark.parametrize("views", VIEWS)
def test_an_equivariant_net_predicts_the_same_fused(views):
    x = _crop()
    single = tta_predictions(BoxOfFreeSpace(), x, 1)[0]
    fused = tta_predictions(BoxOfFreeSpace(), x, views)[0]
    assert len(fused.room_boxes) == 1
    np.testing.assert_allclose(fused.room_boxes, single.room_boxes, atol=1e-6)
    np.testing.assert_allclose(fused.room_scores, single.room_scores, atol=1e-6)
    assert len(fused.door_boxes) == 0  # a door needs two rooms to join


def test_a_box_one_view_alone_predicts_is_outvoted():
    x = _crop()
    assert len(tta_predictions(FixedCorner(), x, 1)[0].room_boxes) == 1
    # four mirrors put the corner box in four corners: each cluster holds a quarter of the probability
    assert len(tta_predictions(FixedCorner(), x, 4)[0].room_boxes) == 0
    assert len(tta_predictions(FixedCorner(), x, 4, threshold=0.2)[0].room_boxes) == 4


def test_fuse_takes_one_box_per_view_and_cluster():
    a = np.array([[0.1, 0.1, 0.5, 0.5], [0.12, 0.1, 0.5, 0.5]])  # view 0 twice: two clusters
    b = np.array([[0.1, 0.12, 0.5, 0.5]])
    boxes, probs = fuse([a, b], [np.array([0.9, 0.8]), np.array([0.7])], iou=0.5, floor=0.1)
    assert len(boxes) == 2
    np.testing.assert_allclose(probs, [(0.9 + 0.7) / 2, 0.8 / 2])
    np.testing.assert_allclose(boxes[0], (0.9 * a[0] + 0.7 * b[0]) / 1.6)


def test_fuse_leaves_out_boxes_under_the_floor():
    boxes, probs = fuse([np.array([[0.0, 0.0, 1.0, 1.0]])], [np.array([0.05])], iou=0.5, floor=0.1)
    assert boxes.shape == (0, 4) and probs.shape == (0,)


def test_predictor_with_views_on_the_shipped_model():
    p = Predictor.load(views=8)
    x = np.zeros((2, 128, 128), np.float32)
    x[:, 40:90, 30:100] = 1.0
    x[:, 39, 29:101] = x[:, 90, 29:101] = -1.0
    pred = p.predict(x)[0]
    assert pred.room_boxes.shape[1:] == (4,) and len(pred.room_scores) == len(pred.room_boxes)
    assert ((pred.room_scores >= 0.5) & (pred.room_scores <= 1.0)).all()
    assert (pred.room_boxes[:, 2] > pred.room_boxes[:, 0]).all()
    assert pred.door_rooms.shape == (len(pred.door_boxes), 2)
    with pytest.raises(ValueError, match="views"):
        tta_predictions(p.net, torch.as_tensor(x)[None], 3)


def test_traced_views_match_the_eager_net():
    traced, eager = Predictor.load(views=8), Predictor.load(views=8, traced=False)
    x = np.zeros((2, 128, 128), np.float32)
    x[:, 20:70, 30:110] = 1.0
    x[:, 70:100, 50:90] = 1.0
    a, b = traced.predict(x)[0], eager.predict(x)[0]
    assert len(a.room_boxes) == len(b.room_boxes) and len(a.door_boxes) == len(b.door_boxes)
    np.testing.assert_allclose(a.room_boxes, b.room_boxes, atol=1e-4)
    np.testing.assert_allclose(a.room_scores, b.room_scores, atol=1e-4)


def test_a_view_count_fusion_cannot_make_is_refused_by_name():
    from boxmap.errors import BoxMapError
    from boxmap.explore.batch import make_predictor

    with pytest.raises(BoxMapError, match="views"):
        Predictor(FixedCorner(), views=3)
    with pytest.raises(BoxMapError, match="eval.views must be one of 1, 2, 4, 8"):
        make_predictor(kind="oracle", views="two")
