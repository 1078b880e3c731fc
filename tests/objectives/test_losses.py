"""BoxMap losses: paper terms, Hungarian matching, door targets, the combined criterion."""

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from boxmap.configs import compose
from boxmap.geometry.tsdf import box_tsdf
from boxmap.model import BoxMapNet
from boxmap.objectives.losses import (
    LOSS_TERMS,
    MATCHED_TERMS,
    PAPER_TERMS,
    BoxMapCriterion,
    GateLoss,
    IoULoss,
    MatchedBoxLoss,
    TSDFLoss,
)
from boxmap.objectives.matcher import HungarianMatcher, assign_doors_to_box_pairs, door_pair_targets
from boxmap.world.floorplan import Box, Door, Floorplan, Room
from boxmap.world.grid import GridSpec, occupancy_to_channel
from boxmap.world.raster import rasterize

RES, N = 0.14, 64


def _b(u0, v0, u1, v1):
    return Box(u0 * RES, v0 * RES, u1 * RES, v1 * RES)


def _target(plan, gamma=4.0):
    r = rasterize(plan, GridSpec((N, N), RES, (0.0, 0.0)))
    chan = torch.from_numpy(occupancy_to_channel(r.occupancy))
    return {
        "tsdf": torch.from_numpy(r.tsdf(gamma)),
        "input": torch.stack([chan, chan]),
        "room_boxes": torch.from_numpy(r.room_boxes / N).float(),
        "room_ids": torch.from_numpy(r.room_box_room),
        "door_boxes": torch.from_numpy(r.door_boxes / N).float(),
        "door_rooms": torch.from_numpy(r.door_rooms),
    }


def _plans():
    two = Floorplan(
        (Room((_b(4, 4, 30, 40),)), Room((_b(32, 4, 60, 40),))), (Door(_b(28, 10, 34, 16), (0, 1)),)
    )
    # room 1 is an L made of two boxes; the door to room 0 sits on the wall of its lower box
    ell = Floorplan(
        (Room((_b(4, 4, 20, 60),)), Room((_b(22, 4, 60, 24), _b(22, 20, 40, 60)))),
        (Door(_b(18, 40, 24, 46), (0, 1)),),
    )
    return [two, ell]


def _outputs(batch=2, m=4, seed=0):
    torch.manual_seed(seed)
    net = BoxMapNet(
        input_size=N,
        backbone_channels=(8, 8, 8, 8),
        d_model=16,
        nhead=2,
        num_encoder_layers=1,
        num_decoder_layers=1,
        dim_feedforward=16,
        num_queries=m,
        dropout=0.0,
        query_init="spread",
        adjacency_tol=0.2,  # make some predicted pairs adjacent so the door terms see probabilities
    )
    return net, net(torch.randn(batch, 2, N, N))


def test_tsdf_loss_zero_for_a_perfect_single_room():
    plan = Floorplan((Room((_b(5, 7, 40, 50),)),))
    t = _target(plan)
    out = {
        "pred_logits": torch.full((1, 2), 50.0),
        "pred_boxes": torch.cat([t["room_boxes"], t["room_boxes"]])[None],
        "door_logits": torch.full((1, 2, 2), -1e4),
        "door_boxes": torch.zeros(1, 2, 2, 4),
    }
    terms = TSDFLoss(gamma_px=4.0)(out, t["tsdf"][None], t["input"][None])
    assert terms["l2"].item() < 1e-10 and terms["wall"].item() < 1e-10 and terms["door"].item() < 1e-10
    # a wrong box is penalised, walls included
    out["pred_boxes"] = out["pred_boxes"] + 0.05
    terms = TSDFLoss(gamma_px=4.0)(out, t["tsdf"][None], t["input"][None])
    assert terms["l2"] > 0 and terms["wall"] > 0 and terms["wall"] <= terms["l2"]


def test_wall_band_reads_the_walls_not_the_outside():
    """``wall_region="band"``: an error beyond gamma outside the building is no wall error; an error on the
    interior wall is one, under both readings of the paper's wall region."""
    t = _target(_plans()[0])
    rooms = t["room_boxes"]
    far = torch.tensor([[0.0, 0.8, 0.3, 1.0]])  # a phantom box in the outside, > gamma from any free pixel
    assert float(t["tsdf"][int(0.8 * N) :, : int(0.3 * N)].max()) == -1.0

    def wall(boxes, region):
        out = {"pred_logits": torch.full((1, boxes.shape[0]), 50.0), "pred_boxes": boxes[None],
               "door_logits": torch.full((1, boxes.shape[0], boxes.shape[0]), -1e4),
               "door_boxes": torch.zeros(1, boxes.shape[0], boxes.shape[0], 4)}
        loss = TSDFLoss(gamma_px=4.0, wall_region=region)
        return loss(out, t["tsdf"][None], t["input"][None])["wall"].item()

    with_far = torch.cat([rooms, far])
    assert wall(with_far, "nonfree") > 1e-3 and wall(with_far, "band") < 1e-10
    union = torch.tensor([[float(rooms[:, 0].min()), float(rooms[:, 1].min()), float(rooms[:, 2].max()),
                           float(rooms[:, 3].max())]])  # one box over both rooms: the interior wall is lost
    assert wall(union, "band") > 1e-3 and wall(union, "nonfree") >= wall(union, "band")
    with pytest.raises(ValueError, match="wall_region"):
        TSDFLoss(wall_region="outside")


def _paper_total(boxes, gates_open, door_boxes, weights, m=10):
    """The paper objective's total on one plan for given room boxes (gates 1) and door boxes."""
    t = _target(_plans()[0])
    n = boxes.shape[0]
    pb = torch.zeros(1, m, 4)
    pb[0, :n] = boxes
    logits = torch.full((1, m), -30.0)
    logits[0, :n] = 30.0 if gates_open else -30.0
    dl, db = torch.full((1, m, m), -30.0), torch.zeros(1, m, m, 4)
    for k, d in enumerate(door_boxes):
        dl[0, 0, k + 1] = dl[0, k + 1, 0] = 30.0
        db[0, 0, k + 1] = db[0, k + 1, 0] = d
    crit = BoxMapCriterion("paper", weights, log_all=False)
    out = {"pred_logits": logits, "pred_boxes": pb, "door_logits": dl, "door_boxes": db}
    return float(crit(out, [t])["loss/total"])


def test_the_paper_objective_at_its_configured_weights_prefers_the_rooms_to_the_outline():
    """At 1:1:1 (TSDF / gamma units) the gate's sparsity makes one box over both rooms cheaper than the two
    rooms and their door, the collapse of docs/results.md; at the configured weights the rooms win."""
    t = _target(_plans()[0])
    rooms, doors = t["room_boxes"], t["door_boxes"]
    union = torch.cat([rooms[:, :2].min(0).values, rooms[:, 2:].max(0).values])[None]
    configured = OmegaConf.to_container(compose("config", ["loss=paper"]).loss.weights)
    ones = {**configured, "l2": 1.0, "wall": 1.0, "door": 1.0, "iou": 1.0, "gate": 1.0}
    for weights, rooms_win in ((configured, True), (ones, False)):
        g, u = _paper_total(rooms, True, doors, weights), _paper_total(union, True, [], weights)
        assert (g < u) == rooms_win, (weights["gate"], g, u)
    g, u = _paper_total(rooms, True, doors, configured), _paper_total(union, True, [], configured)
    assert u - g > 0.2 * u  # with a margin


def test_door_loss_prefers_the_true_door():
    plan = _plans()[0]
    t = _target(plan)
    rooms = t["room_boxes"]
    door = t["door_boxes"][0]

    def door_loss(door_box):
        boxes = torch.zeros(1, 2, 2, 4)
        boxes[0, 0, 1] = boxes[0, 1, 0] = door_box
        logits = torch.full((1, 2, 2), -1e4)
        logits[0, 0, 1] = logits[0, 1, 0] = 50.0
        out = {
            "pred_logits": torch.full((1, 2), 50.0),
            "pred_boxes": rooms[None],
            "door_logits": logits,
            "door_boxes": boxes,
        }
        return TSDFLoss(gamma_px=4.0)(out, t["tsdf"][None], t["input"][None])["door"].item()

    assert door_loss(door) < door_loss(door + torch.tensor([0.0, 0.15, 0.0, 0.15]))


def test_iou_and_gate_losses():
    boxes = torch.tensor([[[0.0, 0.0, 0.5, 0.5], [0.25, 0.0, 0.75, 0.5], [0.6, 0.6, 0.9, 0.9]]])
    logits = torch.tensor([[20.0, 20.0, 20.0]])
    iou = IoULoss()({"pred_boxes": boxes, "pred_logits": logits})
    assert iou.item() == pytest.approx(2 * (1 / 3) / 6, abs=1e-6)
    logits[0, 1] = -20.0  # a closed gate removes the overlap
    assert IoULoss()({"pred_boxes": boxes, "pred_logits": logits}).item() == pytest.approx(0, abs=1e-6)
    q = torch.tensor([[0.0, 0.5, 1.0]])
    g = GateLoss()({"pred_logits": torch.logit(q.clamp(1e-7, 1 - 1e-7))})
    assert g.item() == pytest.approx((0.25 / 3) + 0.5, abs=1e-5)


def test_matcher_recovers_a_permutation():
    gt = torch.tensor([[0.1, 0.1, 0.4, 0.4], [0.5, 0.5, 0.9, 0.8], [0.5, 0.1, 0.9, 0.4]])
    perm = torch.tensor([2, 0, 3, 1])  # query k holds gt perm[k]; query holding 3 is junk
    pred = torch.cat([gt, torch.tensor([[0.0, 0.9, 0.05, 0.95]])])[perm]
    out = {"pred_logits": torch.zeros(1, 4), "pred_boxes": pred[None] + 0.01}
    ((src, tgt),) = HungarianMatcher()(out, [{"room_boxes": gt}])
    assert src.tolist() == [0, 1, 3] and tgt.tolist() == [2, 0, 1]


def test_doors_assigned_to_the_right_boxes_of_a_multibox_room():
    t = _target(_plans()[1])
    assert t["room_ids"].tolist() == [0, 1, 1]
    pairs = assign_doors_to_box_pairs(t["room_boxes"], t["room_ids"], t["door_boxes"], t["door_rooms"])
    assert pairs.tolist() == [[0, 2]]
    # through a room matching: queries 3, 0, 1 hold boxes 0, 1, 2
    idx = [(torch.tensor([0, 1, 3]), torch.tensor([1, 2, 0]))]
    ((qp, d),) = door_pair_targets(idx, [t])
    assert qp.tolist() == [[1, 3]] and d.tolist() == [0]
    # a door whose room has no box (outside the crop) has no target
    t2 = dict(t, door_rooms=torch.tensor([[0, 5]]))
    assert assign_doors_to_box_pairs(
        t2["room_boxes"], t2["room_ids"], t2["door_boxes"], t2["door_rooms"]
    ).tolist() == [[-1, -1]]
    ((qp, d),) = door_pair_targets(idx, [t2])
    assert qp.shape == (0, 2)


@pytest.mark.parametrize("mode", ["paper", "matched", "hybrid"])
def test_criterion_finite_for_all_modes(mode, loss_weights):
    targets = [_target(p) for p in _plans()]
    net, out = _outputs()
    crit = BoxMapCriterion(mode=mode, weights=loss_weights, gamma_px=4.0, hybrid_switch_step=1)
    res = crit(out, targets, step=5)
    expected = {"loss/total"} | {f"loss/{k}" for k in PAPER_TERMS + MATCHED_TERMS}
    assert set(res) == expected
    for k, v in res.items():
        assert v.ndim == 0 and torch.isfinite(v), k
    res["loss/total"].backward()
    grads = [p.grad for p in net.parameters() if p.grad is not None]
    assert grads and all(torch.isfinite(g).all() for g in grads)
    active, fade = crit.active_terms(5), crit.matched_factor(5)
    total = sum(crit.weights[n] * (fade if n in MATCHED_TERMS else 1.0) * res[f"loss/{n}"] for n in active)
    torch.testing.assert_close(res["loss/total"], total)


def test_hybrid_switches_on_the_paper_terms(loss_weights):
    crit = BoxMapCriterion(mode="hybrid", weights=loss_weights, hybrid_switch_step=100)
    assert crit.active_terms(99) == MATCHED_TERMS
    assert set(crit.active_terms(100)) == set(MATCHED_TERMS + PAPER_TERMS)
    with pytest.raises(ValueError):
        BoxMapCriterion(mode="bogus", weights=loss_weights)
    with pytest.raises(ValueError, match="unknown"):
        BoxMapCriterion(mode="matched", weights={**loss_weights, "nope": 1.0})
    with pytest.raises(ValueError, match="missing"):
        BoxMapCriterion(mode="matched", weights={k: v for k, v in loss_weights.items() if k != "gate"})


def test_the_config_weighs_every_term_and_paper_hybrid_share_them():
    """conf/loss/matched.yaml holds the weights; paper and hybrid differ from it only where they say."""
    loss = {m: OmegaConf.to_container(compose("config", [f"loss={m}"]).loss, resolve=True)
            for m in ("matched", "paper", "hybrid")}
    assert list(loss["matched"]["weights"]) == list(LOSS_TERMS)
    for m in ("paper", "hybrid"):
        assert loss[m]["mode"] == m and loss[m]["weights"] == loss["matched"]["weights"]
        same = {k: v for k, v in loss[m].items() if k in loss["matched"] and k != "mode"}
        assert same == {k: v for k, v in loss["matched"].items() if k != "mode"}


def _grads(mode, targets, weights):
    net, out = _outputs(seed=3)
    res = BoxMapCriterion(mode=mode, weights=weights)(out, targets)
    res["loss/total"].backward()
    return res, torch.cat([p.grad.flatten() for p in net.parameters() if p.grad is not None])


def test_paper_mode_gets_no_gradient_from_matching(loss_weights):
    targets = [_target(p) for p in _plans()]
    res, g = _grads("paper", targets, loss_weights)
    assert all(not res[f"loss/{k}"].requires_grad for k in MATCHED_TERMS)
    assert res["loss/match_l1"] > 0  # still logged
    # moving the box labels changes the matched terms but not the paper gradient
    shifted = [
        dict(t, room_boxes=t["room_boxes"] * 0.5 + 0.2, door_boxes=t["door_boxes"] * 0.3) for t in targets
    ]
    res2, g2 = _grads("paper", shifted, loss_weights)
    assert res2["loss/match_l1"] != res["loss/match_l1"]
    torch.testing.assert_close(g, g2, rtol=0, atol=0)
    # and the labels do matter in matched mode
    _, m1 = _grads("matched", targets, loss_weights)
    _, m2 = _grads("matched", shifted, loss_weights)
    assert not torch.allclose(m1, m2)
    # paper mode also works with label-free targets
    bare = [{"tsdf": t["tsdf"], "input": t["input"]} for t in targets]
    res3, g3 = _grads("paper", bare, loss_weights)
    assert "loss/match_l1" not in res3
    torch.testing.assert_close(g, g3, rtol=0, atol=0)


def test_matched_loss_zero_at_the_targets():
    t = _target(_plans()[0])
    m = 3
    boxes = torch.cat([t["room_boxes"], torch.tensor([[0.8, 0.8, 0.9, 0.9]])])[None]
    logits = torch.tensor([[30.0, 30.0, -30.0]])
    door_boxes = torch.zeros(1, m, m, 4)
    door_boxes[0, 0, 1] = door_boxes[0, 1, 0] = t["door_boxes"][0]
    raw = torch.full((1, m, m), -30.0)
    raw[0, 0, 1] = raw[0, 1, 0] = 30.0
    out = {"pred_logits": logits, "pred_boxes": boxes, "door_boxes": door_boxes, "door_logits_raw": raw}
    terms = MatchedBoxLoss(aux_weights=(5.0, 2.0, 1.0))(out, [t])
    for k, v in terms.items():
        assert v.item() == pytest.approx(0.0, abs=1e-6), k


def test_box_tsdf_target_consistency():
    """The loss's GT and the analytic TSDF agree on a lone room (the criterion's gamma convention)."""
    t = _target(Floorplan((Room((_b(3, 9, 33, 41),)),)), gamma=5.0)
    np.testing.assert_allclose(box_tsdf(t["room_boxes"].double(), N, N, 5.0)[0].numpy(), t["tsdf"], atol=1e-6)


def test_tsdf_loss_matches_a_direct_render_over_all_pairs():
    """Dropping the closed (non-adjacent) door pairs inside TSDFLoss changes nothing."""
    from boxmap.geometry.boxes import upper_pairs
    from boxmap.geometry.tsdf import render_boxmap

    targets = [_target(p) for p in _plans()]
    _, out = _outputs(m=5, seed=4)
    tsdf = torch.stack([t["tsdf"] for t in targets])
    got = TSDFLoss(gamma_px=4.0)(out, tsdf, None)
    q = out["pred_logits"].sigmoid()
    db, dp = upper_pairs(out["door_boxes"]), upper_pairs(out["door_logits"]).sigmoid()
    assert 0 < int((dp > 0).sum(-1).max()) < dp.shape[-1]  # the test exercises the dropping
    pred = render_boxmap(out["pred_boxes"], q, N, N, 4.0, db, dp)
    torch.testing.assert_close(got["pred_tsdf"], pred)
    torch.testing.assert_close(got["l2"], ((tsdf - pred) ** 2).mean())


def test_criterion_with_empty_targets(loss_weights):
    _, out = _outputs()
    empty = {
        "tsdf": -torch.ones(N, N),
        "room_boxes": torch.zeros(0, 4),
        "room_ids": torch.zeros(0, dtype=torch.long),
        "door_boxes": torch.zeros(0, 4),
        "door_rooms": torch.zeros(0, 2, dtype=torch.long),
    }
    res = BoxMapCriterion(mode="hybrid", weights=loss_weights)(out, [empty, empty], step=0)
    assert all(torch.isfinite(v) for v in res.values())
    res["loss/total"].backward()


def test_hybrid_matched_terms_fade_to_the_floor(loss_weights):
    c = BoxMapCriterion(
        mode="hybrid", weights=loss_weights, hybrid_switch_step=100, hybrid_fade_steps=100, hybrid_floor=0.1
    )
    assert c.matched_factor(0) == 1.0 and c.matched_factor(100) == 1.0
    assert c.matched_factor(150) == 0.5
    assert c.matched_factor(10_000) == 0.1
    assert "l2" not in c.active_terms(99) and "l2" in c.active_terms(100)
    assert BoxMapCriterion(mode="matched", weights=loss_weights).matched_factor(10_000) == 1.0


def test_aux_loss_trains_the_earlier_decoder_layers(loss_weights):
    targets = [_target(p) for p in _plans()]
    torch.manual_seed(0)
    kw = dict(input_size=N, backbone_channels=(8, 8, 8, 8), d_model=16, nhead=2, num_encoder_layers=1,
              num_decoder_layers=2, dim_feedforward=16, num_queries=4, dropout=0.0)
    net = BoxMapNet(**kw, aux_outputs=True).train()
    out = net(torch.randn(2, 2, N, N))
    crit = BoxMapCriterion(mode="matched", weights=loss_weights)
    res = crit(out, targets)
    # one aux layer: the room terms of layer 1, weighted as the final ones
    l1, giou, ce = crit.matched_loss.room_terms(
        out["aux_outputs"][0]["pred_logits"], out["aux_outputs"][0]["pred_boxes"], targets,
        crit.matched_loss.matcher(out["aux_outputs"][0], targets),
    )
    w = crit.weights
    want = w["match_l1"] * l1 + w["match_giou"] * giou + w["match_ce"] * ce
    torch.testing.assert_close(res["loss/match_aux"], want)
    # the aux term alone reaches the first decoder layer's feed-forward
    net.zero_grad()
    res["loss/match_aux"].backward()
    assert net.transformer.decoder[0].ffn.linear2.weight.grad.abs().sum() > 0
    # without aux outputs the term is zero
    out0 = BoxMapNet(**kw).train()(torch.randn(2, 2, N, N))
    assert float(crit(out0, targets)["loss/match_aux"]) == 0.0
