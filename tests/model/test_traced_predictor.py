"""The frozen trace a loaded Predictor runs at batch 1 answers as the eager net does."""

import numpy as np
import torch

from boxmap.mapping.predictors import load_predictor
from boxmap.model.weights import Predictor, frozen_trace


def _inputs(seed: int, n: int) -> np.ndarray:
    """Crops like exploration's: free / occupied / unknown cells as +1 / -1 / 0 on both channels."""
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 2, 128, 128), np.float32)
    for i in range(n):
        for c in range(2):
            r0, c0 = rng.integers(10, 60, size=2)
            r1, c1 = r0 + rng.integers(20, 60), c0 + rng.integers(20, 60)
            x[i, c, r0 - 1:r1 + 1, c0 - 1:c1 + 1] = -1.0
            x[i, c, r0:r1, c0:c1] = 1.0
    return x


def test_frozen_trace_matches_the_eager_net(assert_same_outputs):
    pred = load_predictor()  # the shipped model
    x = torch.as_tensor(_inputs(0, 1))
    with torch.inference_mode():
        want, got = pred.net(x), frozen_trace(pred.net, x)(x)
    assert_same_outputs(got, want, atol=1e-4)


def test_loaded_predictor_traces_batch_one_and_predicts_as_the_eager_one():
    traced = load_predictor()
    eager = Predictor(traced.net, threshold=traced.threshold, gamma_px=traced.gamma_px)
    assert traced.traced and not eager.traced
    for i, crop in enumerate(_inputs(1, 6)):
        a, b = traced.predict(crop)[0], eager.predict(crop)[0]
        assert len(a.room_boxes) == len(b.room_boxes), i
        np.testing.assert_allclose(a.room_boxes, b.room_boxes, atol=1e-4)
        np.testing.assert_allclose(a.door_boxes, b.door_boxes, atol=1e-4)
        assert np.array_equal(a.door_rooms, b.door_rooms), i
    assert len(traced._trace) == 1  # one trace, made on the first batch-1 call
    both = traced.predict(_inputs(2, 2))  # a batch of two runs the eager net
    assert len(both) == 2 and len(traced._trace) == 1
