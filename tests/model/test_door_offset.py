import torch

from boxmap.geometry.boxes import door_boxes_from_edges
from boxmap.model import BoxMapNet


def test_door_offset_shifts_across_the_wall_only():
    seg = torch.tensor([[0.2, 0.5, 0.6, 0.5]])  # horizontal shared edge at y = 0.5
    edge = torch.tensor([0])
    a = door_boxes_from_edges(seg, edge, torch.tensor([0.5]), torch.tensor([0.06]))
    b = door_boxes_from_edges(seg, edge, torch.tensor([0.5]), torch.tensor([0.06]), torch.tensor([0.02]))
    torch.testing.assert_close(b - a, torch.tensor([[0.0, 0.02, 0.0, 0.02]]))


def test_net_with_door_offset_adds_a_head_output_and_stays_symmetric(tiny_net_kwargs):
    torch.manual_seed(0)
    kw = tiny_net_kwargs
    net = BoxMapNet(**kw, door_max_offset=0.03)
    base = BoxMapNet(**kw)
    assert sum(p.numel() for p in net.parameters()) > sum(p.numel() for p in base.parameters())
    out = net(torch.randn(2, 2, 128, 128))
    torch.testing.assert_close(out["door_boxes"], out["door_boxes"].transpose(1, 2))
