import os
import time

import numpy as np
import pytest
import torch

from boxmap.data.selfpred import BoxMemory, RolloutModel, SelfPredictionCrops, render_memory
from boxmap.data.stream import PlanSource
from boxmap.model import BoxMapNet


def test_memory_keeps_boxes_outside_the_crop_and_replaces_inside():
    mem = BoxMemory((300, 300))
    mem.update(np.array([[0.1, 0.1, 0.3, 0.3]]), np.zeros((0, 4)), (64, 64))  # world px 12.8..38.4
    np.testing.assert_allclose(mem.rooms, [[12.8, 12.8, 38.4, 38.4]])
    mem.update(np.array([[0.5, 0.5, 0.6, 0.6]]), np.zeros((0, 4)), (200, 200))  # far away: both kept
    assert len(mem.rooms) == 2
    mem.update(np.array([[0.2, 0.2, 0.4, 0.4]]), np.array([[0.3, 0.3, 0.35, 0.35]]), (64, 64))
    assert len(mem.rooms) == 2 and len(mem.doors) == 1  # the first box was replaced, the far one kept
    assert mem.covered[10, 10] and not mem.covered[250, 10]


def test_render_codes():
    mem = BoxMemory((200, 200))
    mem.update(np.array([[0.25, 0.25, 0.5, 0.5]]), np.zeros((0, 4)), (64, 64))
    ch0 = render_memory(mem, (64, 64))
    assert set(np.unique(ch0)) == {-1.0, 1.0}
    assert ch0[40, 40] == 1.0 and ch0[10, 10] == -1.0
    assert (ch0 == 1).sum() == 32 * 32
    far = render_memory(mem, (180, 180))
    assert (far[100:, 100:] == 0).all()  # never predicted there: unknown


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
