"""BoxMapNet forward: shapes, box validity, door symmetry and masking, decoders, the configured sizes."""

import pytest
import torch

from boxmap.configs import net_kwargs
from boxmap.geometry.boxes import room_adjacency
from boxmap.model import BoxMapNet, count_parameters, reference_boxes


@pytest.mark.parametrize("decoder", ["detr", "paper"])
def test_forward_shapes(decoder, tiny_net_kwargs):
    torch.manual_seed(0)
    net = BoxMapNet(**tiny_net_kwargs, decoder=decoder).eval()
    x = torch.randn(3, 2, 128, 128)
    with torch.no_grad():
        out = net(x)
    b, m = 3, 5
    assert out["pred_logits"].shape == (b, m)
    assert out["pred_boxes"].shape == (b, m, 4)
    assert out["door_logits"].shape == (b, m, m)
    assert out["door_logits_raw"].shape == (b, m, m)
    assert out["door_boxes"].shape == (b, m, m, 4)
    assert out["adjacency"].shape == (b, m, m) and out["adjacency"].dtype == torch.bool
    assert out["door_edge"].shape == (b, m, m)
    boxes = out["pred_boxes"]
    assert torch.all(boxes[..., 0] < boxes[..., 2]) and torch.all(boxes[..., 1] < boxes[..., 3])
    # doors are symmetric in the pair
    torch.testing.assert_close(out["door_logits"], out["door_logits"].transpose(1, 2))
    torch.testing.assert_close(out["door_boxes"], out["door_boxes"].transpose(1, 2))
    # masked exactly where the predicted rooms are not adjacent
    adj = room_adjacency(boxes).adjacent
    assert torch.equal(adj, out["adjacency"])
    assert torch.all(out["door_logits"][~adj] == -1e4)
    torch.testing.assert_close(out["door_logits"][adj], out["door_logits_raw"][adj])
    # batched equals single in eval mode
    with torch.no_grad():
        one = net(x[1:2])
    for k in ("pred_logits", "pred_boxes", "door_logits", "door_boxes"):
        torch.testing.assert_close(one[k][0], out[k][1], atol=1e-5, rtol=1e-5)


def test_decoder_variants_structure(tiny_net_kwargs):
    detr = BoxMapNet(**tiny_net_kwargs, decoder="detr").transformer.decoder
    paper = BoxMapNet(**tiny_net_kwargs, decoder="paper").transformer.decoder
    assert all(layer.self_attn is not None and layer.cross_attn is not None for layer in detr)
    assert paper[0].cross_attn is not None and paper[0].self_attn is None
    assert all(layer.cross_attn is None and layer.self_attn is not None for layer in paper[1:])
    with pytest.raises(ValueError):
        BoxMapNet(**tiny_net_kwargs, decoder="nope")


def test_gradients_reach_every_parameter(tiny_net_kwargs):
    torch.manual_seed(1)
    net = BoxMapNet(**tiny_net_kwargs, dropout=0.0, detach_door_frame=False)
    out = net(torch.randn(2, 2, 128, 128))
    loss = sum(v.float().sum() for k, v in out.items() if v.is_floating_point() and k != "door_logits")
    loss.backward()
    missing = [n for n, p in net.named_parameters() if p.grad is None]
    assert not missing, missing


def test_spread_query_init_starts_on_a_grid(tiny_net_kwargs):
    net = BoxMapNet(**{**tiny_net_kwargs, "num_queries": 4}, query_init="spread").eval()
    with torch.no_grad():
        out = net(torch.zeros(2, 2, 128, 128))
    want = torch.tensor(
        [[0.0, 0.0, 0.5, 0.5], [0.5, 0.0, 1.0, 0.5], [0.0, 0.5, 0.5, 1.0], [0.5, 0.5, 1.0, 1.0]]
    )
    torch.testing.assert_close(out["pred_boxes"][0], want, atol=2e-4, rtol=0)
    ref = reference_boxes(9, "spread")
    assert ref.shape == (9, 4) and torch.allclose(ref[:, 2:], torch.full((9, 2), 1 / 3))
    with pytest.raises(ValueError):
        reference_boxes(4, "bogus")


def test_model_sizes_of_the_configs():
    """conf/model/small.yaml and paper.yaml (which holds only its differences from small) build the nets."""
    small_kw, paper_kw = net_kwargs("small"), net_kwargs("paper")
    small = BoxMapNet(**small_kw)
    assert small.num_queries == 10 and 0.8e6 < count_parameters(small) < 1.3e6
    assert small.transformer.decoder_kind == "detr"
    paper = BoxMapNet(**paper_kw)
    assert paper.num_queries == 6 and 7e6 < count_parameters(paper) < 10e6
    assert paper.transformer.decoder_kind == "paper"
    # what paper does not restate comes from small
    for key in ("door_size_range", "nhead", "aux_outputs"):
        assert paper_kw[key] == small_kw[key], key


def test_aux_outputs_only_in_training_and_the_last_layer_is_the_output(tiny_net_kwargs):
    torch.manual_seed(0)
    net = BoxMapNet(**{**tiny_net_kwargs, "num_decoder_layers": 3}, aux_outputs=True)
    x = torch.randn(2, 2, 128, 128)
    net.train()
    out = net(x)
    assert len(out["aux_outputs"]) == 2
    for a in out["aux_outputs"]:
        assert a["pred_logits"].shape == (2, 5) and a["pred_boxes"].shape == (2, 5, 4)
    inter = net.transformer(
        net.input_proj(net.backbone(x)).flatten(2).transpose(1, 2),
        net.pos_embed(8, 8),
        net.query_embed.weight,
        return_intermediate=True,
    )
    torch.testing.assert_close(net.room_head(inter[-1])[1], out["pred_boxes"])
    torch.testing.assert_close(net.room_head(inter[0])[1], out["aux_outputs"][0]["pred_boxes"])
    net.eval()
    assert "aux_outputs" not in net(x)
