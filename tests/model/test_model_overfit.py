"""A tiny BoxMapNet overfits one synthetic batch with the matched loss."""

import torch

from boxmap.geometry.boxes import box_iou
from boxmap.model import BoxMapNet
from boxmap.objectives.losses import BoxMapCriterion
from boxmap.objectives.metrics import door_f1, room_f1


def test_overfit_one_batch_matched(one_thread, synthetic_batch, loss_weights, overfit):
    torch.manual_seed(0)
    x, targets = synthetic_batch(4, seed=0)
    net = BoxMapNet(
        backbone_channels=(8, 16, 32, 32),
        d_model=32,
        nhead=4,
        num_encoder_layers=1,
        num_decoder_layers=1,
        dim_feedforward=64,
        dropout=0.0,
        num_queries=4,
        decoder="detr",
        query_init="spread",
    )
    crit = BoxMapCriterion(mode="matched", weights=loss_weights, log_all=False)
    with torch.no_grad():
        first = crit(net(x), targets)["loss/total"].item()
    out = overfit(net, x, targets, crit, steps=450)  # the door terms converge late
    with torch.no_grad():
        last = crit(out, targets)["loss/total"].item()
    assert last < 0.1 * first, (first, last)
    # every ground-truth room box is found at IoU >= 0.8, and nothing else exists
    f1 = room_f1(out, targets, iou_threshold=0.8)
    assert f1["f1"] == 1.0, f1
    for b, t in enumerate(targets):
        assert box_iou(out["pred_boxes"][b], t["room_boxes"]).max(dim=0).values.min() >= 0.8
    assert door_f1(out, targets, iou_threshold=0.5)["f1"] == 1.0
