"""torch.export of BoxMapNet (eval mode) reproduces the eager forward."""

import torch

from boxmap.configs import net_kwargs
from boxmap.model import BoxMapNet


def test_export_small_matches_eager(assert_same_outputs):
    torch.manual_seed(0)
    net = BoxMapNet(**net_kwargs("small")).eval()
    batch = torch.export.Dim("batch", min=1, max=256)
    ep = torch.export.export(net, (torch.randn(2, 2, 128, 128),), dynamic_shapes={"x": {0: batch}})
    exported = ep.module()
    x = torch.randn(3, 2, 128, 128).clamp(-1, 1)
    with torch.no_grad():
        want, got = net(x), exported(x)
    assert_same_outputs(got, want, atol=1e-5)
