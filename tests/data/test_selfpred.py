import os
import time

import numpy as np
import pytest
import torch

from boxmap.data.selfpred import RolloutModel, SelfPredictionCrops
from boxmap.model import BoxMapNet
from boxmap.world.plans import PlanSource


def tiny_weights(path, seed=0):
    torch.manual_seed(seed)
    cfg = dict(
        backbone_channels=[8, 8, 16, 16],
        d_model=32,
        nhead=2,
        num_encoder_layers=1,
        num_decoder_layers=1,
        dim_feedforward=32,
        num_queries=4,
        decoder="detr",
    )
    net = BoxMapNet(**cfg)
    torch.save(
        {
            "format": "boxmap-weights",
            "version": 1,
            "net": cfg,
            "state_dict": net.state_dict(),
            "gamma_px": 4.0,
            "card": {},
        },
        path,
    )


def test_selfpred_stream_feeds_predictions_back(tmp_path):
    w = tmp_path / "w.pt"
    tiny_weights(w)
    ds = SelfPredictionCrops(
        PlanSource(n_plans=1, seed_start=3, n_rooms=4),
        explore={"max_updates": 4},
        length=4,
        weights_path=str(tmp_path / "rollout.pt"),
        fallback_weights=str(w),
        threshold=0.0,
        refine=False,  # an untrained net's boxes are mostly where nothing was seen: refine drops them
    )
    samples = list(ds)
    assert len(samples) == 4
    assert (samples[0]["input"][0] == 0).all()  # no graph before the first measurement
    assert (samples[1]["input"][0] != 0).any()  # then the rendering of the previous prediction
    assert set(np.unique(samples[1]["input"][0])) <= {-1.0, 0.0, 1.0}


def test_rollout_model_reloads_when_the_file_changes(tmp_path):
    fb, live = tmp_path / "fb.pt", tmp_path / "live.pt"
    tiny_weights(fb, 0)
    m = RolloutModel(str(live), str(fb))
    p1 = m.refresh()
    assert m._source == str(fb)
    tiny_weights(live, 1)
    p2 = m.refresh()
    assert p2 is not p1 and m._source == str(live)
    assert m.refresh() is p2  # unchanged file: no reload
    time.sleep(0.01)
    tiny_weights(live, 2)
    os.utime(live, (time.time() + 5, time.time() + 5))
    assert m.refresh() is not p2


def test_missing_pretrained_is_clear():
    from boxmap.errors import BoxMapError

    with pytest.raises(BoxMapError, match="not found"):
        RolloutModel(None, "/nonexistent/weights.pt").refresh()


def test_greedy_rollout_feeds_the_strategy_graph_back(tmp_path):
    """With rollout=greedy the shipped model drives a paper-mode Greedy episode, on its own graph."""
    kw = dict(explore={"max_updates": 4}, length=4, weights_path=str(tmp_path / "r.pt"),
              fallback_weights="shipped")
    poses = {}
    for rollout in ("greedy", "frontier"):
        ds = SelfPredictionCrops(PlanSource(n_plans=1, seed_start=3, n_rooms=4), rollout=rollout, **kw)
        samples = list(ds)
        assert len(samples) >= 2 and (samples[0]["input"][0] == 0).all()
        assert (samples[1]["input"][0] != 0).any()  # the graph of the first measurement
        poses[rollout] = [tuple(s["pose"].tolist()) for s in samples]
    assert ds.greedy_settings()["mode"] == "paper"
    assert poses["greedy"][0] == poses["frontier"][0] and poses["greedy"] != poses["frontier"]  # same start
    with pytest.raises(ValueError, match="rollout must be one of"):
        SelfPredictionCrops(PlanSource(n_plans=1, seed_start=3, n_rooms=4), rollout="spiral", **kw)


def test_rollouts_predict_in_the_views_asked_for(tmp_path):
    w = tmp_path / "w.pt"
    tiny_weights(w)
    ds = SelfPredictionCrops(PlanSource(n_plans=1, seed_start=3, n_rooms=4), explore={"max_updates": 2},
                             length=2, fallback_weights=str(w), views=4, refine=False)
    assert ds.model.refresh().views == 4
    assert len(list(ds)) == 2
    assert RolloutModel(None, str(w)).refresh().views == 1
