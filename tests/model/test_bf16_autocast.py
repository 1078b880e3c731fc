"""BoxMapNet under CPU bf16 autocast (``trainer.precision=bf16-mixed``): float32 outputs that losses,
matching and post-processing can read, near the float32 ones, and a training step that moves the loss."""

import hydra
import torch

from boxmap.configs import compose
from boxmap.model import BoxMapNet
from boxmap.model.postprocess import outputs_to_predictions


def _floats(out):
    for k, v in out.items():
        if isinstance(v, torch.Tensor) and v.is_floating_point():
            yield k, v
        elif isinstance(v, list):
            for e in v:
                yield from _floats(e)


def test_autocast_outputs_are_float32_and_near_fp32(tiny_net_kwargs):
    torch.manual_seed(0)
    net = BoxMapNet(**tiny_net_kwargs).eval()
    x = torch.randn(2, 2, 128, 128)
    with torch.no_grad():
        ref = net(x)
        with torch.autocast("cpu", dtype=torch.bfloat16):
            low = net(x)
    dtypes = {k: v.dtype for k, v in _floats(low)}
    assert dtypes and set(dtypes.values()) == {torch.float32}, dtypes
    # bfloat16 keeps 8 bits of mantissa: near the float32 outputs, not equal to them
    err = (low["pred_logits"] - ref["pred_logits"]).abs().max().item()
    assert 0 < err < 0.05
    assert (low["pred_boxes"] - ref["pred_boxes"]).abs().max().item() < 0.02
    assert len(outputs_to_predictions(low)) == 2  # post-processing reads it (numpy of float32)


def _steps(net, crit, x, targets, bf16: bool, n: int) -> list[float]:
    opt = torch.optim.AdamW(net.parameters(), lr=1e-3)
    losses = []
    for _ in range(n):
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            loss = crit(net(x), targets)["loss/total"]
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        losses.append(loss.item())
    return losses


def test_autocast_training_follows_float32(tiny_net_kwargs, synthetic_batch):
    """The same steps from the same weights: bf16 lowers the matched loss about as far as float32."""
    crit = hydra.utils.instantiate(compose("config").loss, log_all=False)
    x, targets = synthetic_batch(2)
    runs = {}
    for bf16 in (False, True):
        torch.manual_seed(0)
        runs[bf16] = _steps(BoxMapNet(**tiny_net_kwargs).train(), crit, x, targets, bf16, n=4)
    fp32, low = runs[False], runs[True]
    assert abs(low[0] - fp32[0]) < 0.02 * fp32[0]
    drop32, drop16 = fp32[0] - fp32[-1], low[0] - low[-1]
    assert drop32 > 0 and 0.7 * drop32 < drop16 < 1.3 * drop32, (fp32, low)
