"""Hydra configs compose and run; checkpoints resume with the global step continuing."""

from pathlib import Path

import hydra
import pytest
import torch
from omegaconf import OmegaConf

from boxmap.configs import CONF_DIR
from boxmap.errors import BoxMapError
from boxmap.training.run import train

EXPERIMENTS = sorted(p.stem for p in Path(CONF_DIR, "experiment").glob("*.yaml"))


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_every_experiment_composes_and_runs_fast_dev_run(tmp_path, experiment, train_cfg):
    cfg = train_cfg(
        f"experiment={experiment}",
        "+trainer.fast_dev_run=1",
        "logger=none",
        "model.net.num_encoder_layers=1",
        "model.net.num_decoder_layers=1",
    )
    if cfg.model.get("pretrained"):  # finetune: start from weights of this very architecture
        weights = tmp_path / "pretrained.pt"
        net_cfg = {k: v for k, v in OmegaConf.to_container(cfg.model.net).items() if k != "_target_"}
        net = hydra.utils.instantiate(cfg.model.net)
        torch.save(
            {
                "format": "boxmap-weights",
                "version": 1,
                "net": net_cfg,
                "state_dict": net.state_dict(),
                "gamma_px": 4.0,
                "card": {},
            },
            weights,
        )
        cfg.model.pretrained = str(weights)
    metrics = train(cfg)
    assert metrics["global_step"] == 1


def test_smoke_writes_checkpoint_and_events_then_resumes(tmp_path, train_cfg):
    over = [
        "experiment=smoke",
        "trainer.max_steps=4",
        "trainer.val_check_interval=2",
        "callbacks.model_checkpoint.every_n_train_steps=2",
        "model.image_every_n_steps=2",
    ]
    m1 = train(train_cfg(*over))
    run = tmp_path / "train" / "smoke"
    assert m1["global_step"] == 4
    assert (run / "checkpoints" / "last.ckpt").is_file()
    events = list(run.rglob("events.out.tfevents.*"))
    assert events and sum(e.stat().st_size for e in events) > 1000
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tags = set()
    for e in events:
        acc = EventAccumulator(str(e.parent))
        acc.Reload()
        tags |= set(acc.Tags().get("scalars", []))
    assert {"val/room_f1", "val/door_f1", "val/room_f1_refined", "val/door_f1_refined"} <= tags
    assert {"val/gate_mean", "val/gates_open", "val/gates_undecided"} <= tags  # train/: every 20 steps
    # a killed run resumes where it stopped: train on to 6
    m2 = train(train_cfg(*over[:1], "trainer.max_steps=6", *over[2:], "ckpt_path=last"))
    assert m2["global_step"] == 6
    ck = torch.load(run / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=False)
    assert ck["global_step"] == 6
    # a finished run resumed trains max_steps more
    m3 = train(train_cfg(*over[:1], "trainer.max_steps=2", *over[2:], "ckpt_path=last"))
    assert m3["global_step"] == 8


def test_a_fit_ending_between_periodic_checkpoints_saves_its_last_step(tmp_path, train_cfg):
    over = ["experiment=smoke", "trainer.max_steps=5", "trainer.val_check_interval=5", "logger=none",
            "callbacks.model_checkpoint.every_n_train_steps=2", "callbacks.exploration_eval=null"]
    assert train(train_cfg(*over))["global_step"] == 5
    ckpts = tmp_path / "train" / "smoke" / "checkpoints"
    assert torch.load(ckpts / "last.ckpt", map_location="cpu", weights_only=False)["global_step"] == 5
    assert sorted(p.name for p in ckpts.glob("step*.ckpt")) == [
        "step000002.ckpt", "step000004.ckpt", "step000005.ckpt"]
    assert train(train_cfg(*over[:1], "trainer.max_steps=7", *over[2:], "ckpt_path=last"))["global_step"] == 7


def test_missing_checkpoint_is_a_clear_error(tmp_path, train_cfg):
    with pytest.raises(BoxMapError, match="checkpoint not found"):
        train(train_cfg("experiment=smoke", "ckpt_path=last", "run_name=nothing-here"))
