"""``model.train_only``: a head trained on a frozen net leaves every other weight and the batch-norm
statistics as loaded, so what the rest of the net predicts does not change."""

import functools

import pytest
import torch
from omegaconf import OmegaConf

from boxmap.errors import BoxMapError
from boxmap.model import BoxMapNet
from boxmap.training import BoxMapLitModule

TINY = dict(
    backbone_channels=(8, 16, 32, 32), d_model=32, nhead=4, num_encoder_layers=1, num_decoder_layers=1,
    dim_feedforward=64, dropout=0.0, num_queries=4, decoder="detr", query_init="spread", door_map=True,
)


def _module(**kw):
    return BoxMapLitModule(
        # the criterion is not called: the steps below use their own loss
        net=BoxMapNet(**TINY), criterion=torch.nn.Identity(),
        optimizer=functools.partial(torch.optim.AdamW, lr=1e-2), **kw,
    )


def _buffers(m):
    return {n: b.clone() for n, b in m.net.named_buffers()}


def _step(module, opt):
    module.train()
    x = torch.rand(2, 2, 128, 128)
    out = module.net(x)
    loss = out["door_map_raw"].square().mean() + out["pred_boxes"].sum()  # touches both parts
    opt.zero_grad()
    loss.backward()
    opt.step()


def test_only_the_named_head_changes_and_batch_norm_stays():
    torch.manual_seed(0)
    module = _module(train_only=["door_map_head."])
    before = {n: p.detach().clone() for n, p in module.net.named_parameters()}
    stats = _buffers(module)
    opt = module.configure_optimizers()
    opt = opt["optimizer"] if isinstance(opt, dict) else opt
    for _ in range(3):
        _step(module, opt)
    changed = {n for n, p in module.net.named_parameters() if not torch.equal(p, before[n])}
    assert changed and all(n.startswith("door_map_head.") for n in changed)
    after = _buffers(module)
    frozen_bn = [n for n in stats if "running_mean" in n and not n.startswith("door_map_head.")]
    assert frozen_bn and all(torch.equal(stats[n], after[n]) for n in frozen_bn)
    assert module.net.door_map_head.training and not module.net.backbone.training


def test_without_train_only_everything_trains():
    torch.manual_seed(0)
    module = _module()
    before = {n: p.detach().clone() for n, p in module.net.named_parameters()}
    opt = module.configure_optimizers()
    _step(module, opt["optimizer"] if isinstance(opt, dict) else opt)
    changed = {n for n, p in module.net.named_parameters() if not torch.equal(p, before[n])}
    assert any(n.startswith("backbone.") for n in changed)


def test_a_prefix_matching_nothing_is_a_clear_error():
    with pytest.raises(BoxMapError, match="train_only"):
        _module(train_only=["no_such_head."])


def test_a_lightning_fit_keeps_the_frozen_net_as_loaded(tmp_path, train_cfg):
    import hydra

    from boxmap.training.run import train

    over = ["experiment=smoke", "trainer.max_steps=3", "trainer.val_check_interval=2", "logger=none",
            "model.net.door_map=true", "model.net.door_map_stem_channels=8",
            "model.train_only=[door_map_head.]"]
    cfg = train_cfg(*over)
    net = hydra.utils.instantiate(cfg.model.net)
    weights = tmp_path / "start.pt"
    net_cfg = {k: v for k, v in OmegaConf.to_container(cfg.model.net).items() if k != "_target_"}
    torch.save({"format": "boxmap-weights", "version": 1, "net": net_cfg, "state_dict": net.state_dict(),
                "gamma_px": 4.0, "card": {}}, weights)
    train(train_cfg(*over, f"model.pretrained={weights}"))
    ck = torch.load(tmp_path / "train" / "smoke" / "checkpoints" / "last.ckpt", map_location="cpu",
                    weights_only=False)
    after = {k.removeprefix("net."): v for k, v in ck["state_dict"].items()}
    before = net.state_dict()
    changed = {k for k in before if not torch.equal(before[k], after[k])}
    assert changed and all(k.startswith("door_map_head.") for k in changed), sorted(changed)[:3]
