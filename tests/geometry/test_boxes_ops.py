"""Box format conversions, IoU / GIoU, room adjacency (paper Fig. 3) and door frames."""

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from boxmap.geometry.boxes import (
    EDGE_PAIRS,
    box_cxcywh_to_xyxy,
    box_iou,
    box_xyxy_to_cxcywh,
    door_boxes_from_edges,
    generalized_box_iou,
    room_adjacency,
    upper_pairs,
)

coord = st.floats(0.0, 1.0, allow_nan=False)


@st.composite
def boxes_xyxy(draw, n=3):
    out = []
    for _ in range(n):
        x0, x1 = sorted((draw(coord), draw(coord)))
        y0, y1 = sorted((draw(coord), draw(coord)))
        out.append([x0, y0, x0 + max(x1 - x0, 1e-3), y0 + max(y1 - y0, 1e-3)])
    return torch.tensor(out, dtype=torch.float64)


@settings(max_examples=30, deadline=None)
@given(boxes_xyxy())
def test_format_round_trip(b):
    torch.testing.assert_close(box_cxcywh_to_xyxy(box_xyxy_to_cxcywh(b)), b)


@settings(max_examples=30, deadline=None)
@given(boxes_xyxy(3), boxes_xyxy(2))
def test_iou_matches_brute_force_and_bounds(a, b):
    iou = box_iou(a, b)
    giou = generalized_box_iou(a, b)
    assert iou.shape == (3, 2)
    for i in range(3):
        for j in range(2):
            w = max(0.0, min(a[i, 2], b[j, 2]) - max(a[i, 0], b[j, 0]))
            h = max(0.0, min(a[i, 3], b[j, 3]) - max(a[i, 1], b[j, 1]))
            inter = w * h
            union = (
                (a[i, 2] - a[i, 0]) * (a[i, 3] - a[i, 1]) + (b[j, 2] - b[j, 0]) * (b[j, 3] - b[j, 1]) - inter
            )
            assert iou[i, j].item() == pytest.approx(float(inter / union), abs=1e-6)
    assert torch.all(giou <= iou + 1e-9) and torch.all(giou >= -1 - 1e-9)
    torch.testing.assert_close(torch.diagonal(box_iou(a, a)), torch.ones(3, dtype=torch.float64))
    # batched equals single
    torch.testing.assert_close(box_iou(a[None], b[None])[0], iou)


def test_giou_negative_for_disjoint_and_gradcheck():
    a = torch.tensor([[0.1, 0.1, 0.3, 0.3]], dtype=torch.float64)
    b = torch.tensor([[0.5, 0.5, 0.7, 0.8]], dtype=torch.float64)
    assert box_iou(a, b).item() == 0 and generalized_box_iou(a, b).item() < 0
    a = torch.tensor([[0.1, 0.12, 0.53, 0.41], [0.2, 0.3, 0.4, 0.9]], dtype=torch.float64, requires_grad=True)
    b = torch.tensor(
        [[0.15, 0.2, 0.6, 0.5], [0.05, 0.33, 0.31, 0.77]], dtype=torch.float64, requires_grad=True
    )
    assert torch.autograd.gradcheck(generalized_box_iou, (a, b))
    assert torch.autograd.gradcheck(box_iou, (a, b))


def test_adjacency_fig3():
    # green box 0 with blue box 1 right below it (0's South faces 1's North), box 2 left of 1, box 3 far away
    boxes = torch.tensor(
        [
            [0.20, 0.10, 0.60, 0.40],
            [0.30, 0.42, 0.80, 0.70],
            [0.00, 0.45, 0.29, 0.65],
            [0.90, 0.90, 0.95, 0.95],
        ]
    )
    adj = room_adjacency(boxes[None], tol=0.03, min_overlap=0.02)
    a = adj.adjacent[0]
    assert a.dtype == torch.bool and torch.equal(a, a.T)
    assert a[0, 1] and a[1, 2] and not a[0, 2] and not a[0, 3] and not a[3].any()
    assert not a.diagonal().any()
    assert EDGE_PAIRS[adj.edge[0, 0, 1]] == "S-N" and EDGE_PAIRS[adj.edge[0, 1, 0]] == "N-S"
    assert EDGE_PAIRS[adj.edge[0, 1, 2]] == "W-E" and adj.edge[0, 0, 3] == -1
    # shared segment: horizontal wall midway between y=0.40 and y=0.42, x over [0.30, 0.60]
    torch.testing.assert_close(adj.segment[0, 0, 1], torch.tensor([0.30, 0.41, 0.60, 0.41]))
    torch.testing.assert_close(adj.segment[0, 1, 0], adj.segment[0, 0, 1])
    torch.testing.assert_close(adj.segment[0, 1, 2], torch.tensor([0.295, 0.45, 0.295, 0.65]))
    assert adj.soft[0, 0, 1] > 0.5 and adj.soft[0, 0, 3] < 1e-3 and adj.soft[0].diagonal().max() == 0
    # the soft score is differentiable in the boxes
    b = boxes.clone().requires_grad_(True)
    room_adjacency(b, tol=0.03, min_overlap=0.02).soft[0, 1].backward()
    assert b.grad.abs().sum() > 0
    # permuting boxes permutes the adjacency
    perm = torch.tensor([2, 0, 3, 1])
    ap = room_adjacency(boxes[perm], tol=0.03, min_overlap=0.02).adjacent
    assert torch.equal(ap, a[perm][:, perm])


def test_adjacency_needs_overlap_along_the_wall():
    boxes = torch.tensor([[[0.0, 0.0, 0.3, 0.3], [0.31, 0.29, 0.6, 0.6]]])  # corner contact only
    assert not room_adjacency(boxes, tol=0.03, min_overlap=0.02).adjacent.any()


def test_door_boxes_from_edges():
    seg = torch.tensor([[0.30, 0.41, 0.60, 0.41], [0.295, 0.45, 0.295, 0.65]])
    edge = torch.tensor([1, 2])
    d = door_boxes_from_edges(seg, edge, torch.tensor([0.0, 0.5]), torch.tensor([0.06, 0.04]))
    torch.testing.assert_close(d[0], torch.tensor([0.30, 0.38, 0.36, 0.44]))  # flush with segment start
    torch.testing.assert_close(d[1], torch.tensor([0.275, 0.53, 0.315, 0.57]))  # centred on a vertical wall
    # the door stays inside the segment for any fraction
    t = torch.linspace(0, 1, 11)
    dd = door_boxes_from_edges(seg[0].expand(11, 4), edge[0].expand(11), t, torch.full((11,), 0.06))
    assert torch.all(dd[:, 0] >= 0.30 - 1e-6) and torch.all(dd[:, 2] <= 0.60 + 1e-6)


def test_upper_pairs():
    t = torch.arange(2 * 4 * 4).reshape(2, 4, 4)
    u = upper_pairs(t)
    assert u.shape == (2, 6)
    assert u[1].tolist() == [t[1, 0, 1], t[1, 0, 2], t[1, 0, 3], t[1, 1, 2], t[1, 1, 3], t[1, 2, 3]]
