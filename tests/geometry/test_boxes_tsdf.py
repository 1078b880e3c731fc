"""Parametric box TSDF (paper eq. 2-4) and door diamonds."""

import numpy as np
import pytest
import torch

from boxmap.geometry.tsdf import (
    box_tsdf,
    composite_diamond,
    composite_tsdf,
    door_diamond,
    render_boxmap,
    tsdf_1d,
)
from boxmap.world.floorplan import Box, Floorplan, Room
from boxmap.world.grid import GridSpec
from boxmap.world.raster import rasterize, tsdf_from_occupancy


def _normalised_room_box(raster):
    h, w = raster.spec.shape
    return torch.tensor(raster.room_boxes / np.array([w, h, w, h]), dtype=torch.float64)


@pytest.mark.parametrize("gamma", [2.0, 4.0, 7.5])
@pytest.mark.parametrize(
    "box,spec",
    [
        (Box(0.56, 0.84, 3.08, 2.24), None),  # grid_for: margin of 4 wall pixels
        (Box(0.0, 0.0, 2.8, 1.4), GridSpec((14, 25), 0.14, (0.0, 0.0))),  # touches the grid border
        (Box(1.4, 0.42, 3.5, 4.2), GridSpec((40, 33), 0.14, (0.0, 0.0))),  # non-square grid
    ],
)
def test_box_tsdf_equals_raster_ground_truth(box, spec, gamma):
    plan = Floorplan((Room((box,)),))
    raster = rasterize(plan, spec)
    gt = tsdf_from_occupancy(raster.occupancy, gamma)
    h, w = raster.spec.shape
    pred = box_tsdf(_normalised_room_box(raster), h, w, gamma)[0].numpy()
    np.testing.assert_allclose(pred, gt, atol=1e-6, rtol=0)
    comp = composite_tsdf(
        _normalised_room_box(raster)[None], torch.ones(1, 1, dtype=torch.float64), h, w, gamma
    )
    np.testing.assert_allclose(comp[0].numpy(), gt, atol=1e-6, rtol=0)


def test_tsdf_1d_is_clamped_distance():
    c = torch.linspace(-10, 20, 301)
    got = tsdf_1d(c, torch.tensor(0.0), torch.tensor(10.0), 3.0)
    want = torch.minimum((c - 0).clamp(-3, 3), (10 - c).clamp(-3, 3))
    torch.testing.assert_close(got, want)


def _smooth_boxes(gen, b, n):
    """Random boxes whose edges sit off the pixel lattice (away from ReLU kinks)."""
    c = torch.rand(b, n, 2, generator=gen, dtype=torch.float64) * 0.5 + 0.25
    s = torch.rand(b, n, 2, generator=gen, dtype=torch.float64) * 0.3 + 0.2
    return torch.cat([c - s / 2, c + s / 2], dim=-1) + 0.0123


def test_gradcheck_box_and_composite_tsdf():
    gen = torch.Generator().manual_seed(0)
    boxes = _smooth_boxes(gen, 2, 3).requires_grad_(True)
    gates = (torch.rand(2, 3, generator=gen, dtype=torch.float64) * 0.8 + 0.1).requires_grad_(True)
    assert torch.autograd.gradcheck(lambda b: box_tsdf(b, 9, 11, 2.7), (boxes,), eps=1e-6, atol=1e-5)
    assert torch.autograd.gradcheck(
        lambda b, q: composite_tsdf(b, q, 9, 11, 2.7), (boxes, gates), eps=1e-6, atol=1e-5
    )
    # the gradient is really there: box edges move the TSDF
    box_tsdf(boxes, 9, 11, 2.7).sum().backward()
    assert boxes.grad.abs().sum() > 0


def test_gradcheck_diamond():
    gen = torch.Generator().manual_seed(1)
    c = torch.rand(2, 3, 2, generator=gen, dtype=torch.float64) * 0.4 + 0.3
    s = torch.rand(2, 3, 1, generator=gen, dtype=torch.float64) * 0.2 + 0.3
    boxes = torch.cat([c - s / 2, c + s / 2], dim=-1).requires_grad_(True)
    probs = torch.rand(2, 3, generator=gen, dtype=torch.float64).requires_grad_(True)
    assert torch.autograd.gradcheck(
        lambda b, p: composite_diamond(b, p, 10, 12, 3.3), (boxes, probs), eps=1e-6, atol=1e-5
    )


def test_gate_zero_contributes_nothing():
    gen = torch.Generator().manual_seed(2)
    boxes = _smooth_boxes(gen, 2, 4)
    gates = torch.rand(2, 4, generator=gen, dtype=torch.float64)
    gates[:, 2] = 0.0
    full = composite_tsdf(boxes, gates, 16, 16, 3.0)
    keep = [0, 1, 3]
    without = composite_tsdf(boxes[:, keep], gates[:, keep], 16, 16, 3.0)
    torch.testing.assert_close(full, without, rtol=0, atol=0)
    # no boxes at all: -1 everywhere; all gates closed: the same
    assert torch.all(composite_tsdf(boxes[:, :0], gates[:, :0], 5, 6, 3.0) == -1)
    assert torch.all(composite_tsdf(boxes, torch.zeros_like(gates), 5, 6, 3.0) == -1)


def test_composite_is_permutation_invariant_and_batched_equals_single():
    gen = torch.Generator().manual_seed(3)
    boxes = _smooth_boxes(gen, 3, 5)
    gates = torch.rand(3, 5, generator=gen, dtype=torch.float64)
    out = composite_tsdf(boxes, gates, 12, 20, 4.0)
    perm = torch.randperm(5, generator=gen)
    torch.testing.assert_close(out, composite_tsdf(boxes[:, perm], gates[:, perm], 12, 20, 4.0))
    for b in range(3):
        torch.testing.assert_close(out[b], composite_tsdf(boxes[b], gates[b], 12, 20, 4.0))
    # extra leading dims work too
    torch.testing.assert_close(out[None], composite_tsdf(boxes[None], gates[None], 12, 20, 4.0))


def test_diamond_shape_and_render():
    # a 4-px door centred on pixel centre (5.5, 5.5) of a 12 x 12 grid
    box = torch.tensor([[3.5, 3.5, 7.5, 7.5]]) / 12
    d = door_diamond(box, 12, 12, 2.0)[0]
    assert d.shape == (12, 12)
    assert d[5, 5] == pytest.approx(2.0 / 2.0)  # s/2 = 2 px, / gamma
    assert d[5, 6] == pytest.approx(0.5) and d[6, 6] == 0 and d[0, 0] == 0
    rooms = torch.tensor([[[0.0, 0.0, 0.5, 1.0]]])
    m = render_boxmap(rooms, torch.ones(1, 1), 12, 12, 2.0, box[None], torch.ones(1, 1))
    assert torch.all(m >= composite_tsdf(rooms, torch.ones(1, 1), 12, 12, 2.0))
