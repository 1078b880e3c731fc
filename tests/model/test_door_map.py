"""The dense direct door head (door map): shapes, peak picking, pairing with rooms, warm start from the
shipped model, its loss terms, and that a tiny net overfits one batch's doors through it."""

from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from boxmap.configs import CONF_DIR
from boxmap.model import BoxMapNet
from boxmap.model.postprocess import door_candidates, outputs_to_predictions, pair_doors_with_rooms
from boxmap.model.weights import load_net, load_weights
from boxmap.objectives.losses import BoxMapCriterion
from boxmap.objectives.metrics import door_f1, room_f1

TINY = dict(
    backbone_channels=(8, 16, 32, 32), d_model=32, nhead=4, num_encoder_layers=1, num_decoder_layers=1,
    dim_feedforward=64, dropout=0.0, num_queries=4, decoder="detr", query_init="spread",
)


def test_peak_picking_leaves_one_cell_per_door():
    net = BoxMapNet(**TINY, door_map=True).eval()
    crafted = torch.zeros(1, 5, 16, 16)
    crafted[0, 0] = -5.0
    crafted[0, 0, 5, 5], crafted[0, 0, 5, 6], crafted[0, 0, 10, 2] = 3.0, 2.0, 1.0
    net.door_map_head.out.register_forward_hook(lambda m, i, o: crafted)
    with torch.no_grad():
        out = net(torch.zeros(1, 2, 128, 128))
    kept = (out["door_map_logits"][0] > -1e3).view(16, 16)
    assert kept[5, 5] and kept[10, 2] and not kept[5, 6]  # 5,6 is beside a higher cell
    assert torch.equal(out["door_map_raw"], crafted[:, 0])
    box = out["door_map_boxes"][0].view(16, 16, 4)[5, 5]  # offset 0 -> sigmoid 0.5: the cell's centre
    assert torch.allclose((box[:2] + box[2:]) / 2, torch.tensor([5.5 / 16, 5.5 / 16]))


def test_outputs_and_stride_checked():
    net = BoxMapNet(**TINY, door_map=True, door_map_stride=8).eval()
    out = net(torch.zeros(2, 2, 128, 128))
    assert out["door_map_raw"].shape == (2, 16, 16)
    assert out["door_map_logits"].shape == (2, 256) and out["door_map_boxes"].shape == (2, 256, 4)
    b = out["door_map_boxes"]
    assert bool((b[..., 2] > b[..., 0]).all() and (b[..., 3] > b[..., 1]).all())
    boxes, logits = door_candidates(out)
    assert boxes is out["door_map_boxes"] and logits is out["door_map_logits"]
    with pytest.raises(ValueError, match="door_map_stride"):
        BoxMapNet(**TINY, door_map=True, door_map_stride=16)


def test_pairing_joins_the_two_rooms_a_door_touches():
    rooms = np.array([[0.1, 0.1, 0.45, 0.5], [0.47, 0.1, 0.9, 0.5], [0.1, 0.52, 0.9, 0.9]])
    doors = np.array([
        [0.44, 0.3, 0.48, 0.34],   # in the wall between rooms 0 and 1
        [0.2, 0.49, 0.24, 0.53],   # between rooms 0 and 2
        [0.95, 0.95, 0.99, 0.99],  # far from everything
    ])
    pairs = pair_doors_with_rooms(doors, rooms)
    assert pairs.tolist() == [[0, 1], [0, 2], [-1, -1]]
    assert pair_doors_with_rooms(doors, rooms[:1]).tolist() == [[-1, -1]] * 3


def test_predictions_keep_only_paired_doors():
    net = BoxMapNet(**TINY, door_map=True).eval()
    with torch.no_grad():
        out = net(torch.zeros(1, 2, 128, 128))
        out["pred_logits"][:] = 10.0
        out["door_map_logits"][:] = 10.0
    p = outputs_to_predictions(out, threshold=0.5)[0]
    assert len(p.room_boxes) == 4
    assert p.door_rooms.shape == (len(p.door_boxes), 2)
    if len(p.door_rooms):
        assert p.door_rooms.min() >= 0 and p.door_rooms.max() < 4
        assert (p.door_rooms[:, 0] < p.door_rooms[:, 1]).all()


def test_warm_start_from_a_model_without_the_door_map_keeps_its_weights():
    shipped, _ = load_net(None)
    small = yaml.safe_load((Path(CONF_DIR) / "model" / "small.yaml").read_text())["net"]
    cfg = {k: v for k, v in small.items() if k != "_target_"}
    src = BoxMapNet(**{**cfg, "door_map": False})  # the shipped rooms, without a door map
    src.load_state_dict({k: v for k, v in shipped.state_dict().items() if not k.startswith("door_map_head.")})
    net = BoxMapNet(**{**cfg, "door_map": True})
    fresh = {k: v.clone() for k, v in net.state_dict().items() if k.startswith("door_map_head.")}
    new = load_weights(net, src.state_dict())
    assert new and all(n.startswith("door_map_head.") for n in new)
    state = net.state_dict()
    for k, v in src.state_dict().items():
        assert torch.equal(state[k], v), k
    for k, v in fresh.items():
        assert torch.equal(state[k], v), k
    # a head the source lacks only when it lacks all of it: a partial head is a mismatch
    partial = dict(src.state_dict(), **{"door_map_head.out.bias": torch.zeros(5)})
    with pytest.raises(RuntimeError, match="door_map_head"):
        load_weights(BoxMapNet(**{**cfg, "door_map": True}), partial)


def test_door_map_loss_trains_the_head_not_the_rooms(synthetic_batch, loss_weights):
    torch.manual_seed(0)
    x, targets = synthetic_batch(2, seed=1)
    weights = {k: 0.0 for k in loss_weights}
    weights.update(door_map_heat=1.0, door_map_l1=5.0, door_map_giou=2.0)
    crit = BoxMapCriterion(mode="matched", weights=weights, log_all=False)
    plain = crit(BoxMapNet(**TINY)(x), targets)
    assert all(float(plain[f"loss/door_map_{k}"]) == 0.0 for k in ("heat", "l1", "giou"))
    net = BoxMapNet(**TINY, door_map=True)
    losses = crit(net(x), targets)
    assert all(float(losses[f"loss/door_map_{k}"]) > 0.0 for k in ("heat", "l1", "giou"))
    losses["loss/total"].backward()
    assert net.door_map_head.out.weight.grad.abs().sum() > 0
    assert net.backbone.stages[0][0][0].weight.grad.abs().sum() > 0  # finer features learn doors
    assert net.room_head.class_embed.weight.grad is None or not net.room_head.class_embed.weight.grad.any()


def test_overfit_one_batch_doors_through_the_door_map(one_thread, synthetic_batch, loss_weights, overfit):
    torch.manual_seed(0)
    x, targets = synthetic_batch(2, seed=0)
    net = BoxMapNet(**TINY, door_map=True)
    crit = BoxMapCriterion(mode="matched", weights=loss_weights, log_all=False)
    out = overfit(net, x, targets, crit, steps=250)
    assert room_f1(out, targets, iou_threshold=0.8)["f1"] == 1.0
    assert door_f1(out, targets, iou_threshold=0.5)["f1"] == 1.0, door_f1(out, targets, iou_threshold=0.5)
    for p, t in zip(outputs_to_predictions(out), targets, strict=True):
        assert len(p.door_boxes) == len(t["door_boxes"])  # every door paired with its two rooms


def test_the_door_map_stem_reads_the_input():
    net = BoxMapNet(**TINY, door_map=True, door_map_stem_channels=8).eval()
    assert len(net.door_map_head.stem) == 3  # three halvings to stride 8
    x = torch.zeros(1, 2, 128, 128)
    with torch.no_grad():
        base = net(x)["door_map_raw"]
        x[0, 1, 60:68, 60:68] = 1.0  # the backbone is frozen out of the comparison below
        x0, features = torch.zeros_like(x), net.backbone.features
        net.backbone.features = lambda _x: features(x0)
        moved = net(x)["door_map_raw"]
    assert base.shape == moved.shape == (1, 16, 16)
    assert not torch.equal(base, moved)  # the input reaches the door map through the stem alone
