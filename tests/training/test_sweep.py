"""A 2-trial Optuna sweep runs end to end (the sweep command of sweeps/README.md, on tiny settings)."""

import subprocess
import sys

import yaml


def test_two_trial_optuna_sweep(tmp_path):
    cmd = [
        sys.executable,
        "-m",
        "boxmap.train",
        "-m",
        "hparams_search=boxmap_optuna",
        "hydra.sweeper.n_trials=2",
        "experiment=smoke",
        "trainer.max_steps=2",
        "trainer.val_check_interval=2",
        "data.val.length=2",
        "data.explore.max_updates=3",
        "logger=none",
        f"paths.output_dir={tmp_path}",
        "model.net.num_encoder_layers=1",
        "model.net.num_decoder_layers=1",
    ]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    results = list(tmp_path.glob("multirun/*/optimization_results.yaml"))
    assert len(results) == 1
    res = yaml.safe_load(results[0].read_text())
    assert set(res["best_params"]) >= {"model.optimizer.lr", "model.net.num_queries", "model.gamma_px"}
    assert 0.0 <= res["best_value"] <= 1.0
    # two trials, two run directories with checkpoints
    assert len(list(tmp_path.glob("train/optuna-*/checkpoints/last.ckpt"))) == 2
