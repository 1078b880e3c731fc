# @package _global_
# Optuna (TPE) over learning rate, loss weights, number of queries and gamma:
#   python -m boxmap.train -m hparams_search=boxmap_optuna [experiment=...] [hydra.sweeper.n_trials=N]
# Each trial is its own run (runs/train/optuna-<trial>), optimising ${optimized_metric} (maximised).
# See sweeps/README.md for SLURM (hydra-submitit-launcher) and multi-GPU (trainer=ddp) variants.
defaults:
  - override /hydra/sweeper: optuna

optimized_metric: val/room_f1
run_name: optuna-${hydra:job.num}

hydra:
  mode: MULTIRUN
  sweeper:
    _target_: hydra_plugins.hydra_optuna_sweeper.optuna_sweeper.OptunaSweeper
    storage: null
    study_name: boxmap
    n_jobs: 1
    direction: maximize
    n_trials: 20
    sampler:
      _target_: optuna.samplers.TPESampler
      seed: 1234
      n_startup_trials: 5
    params:
      model.optimizer.lr: tag(log, interval(1e-4, 2e-3))
      model.net.num_queries: choice(6, 8, 10)
      model.gamma_px: choice(2.0, 4.0, 8.0, 16.0)
      loss.weights.match_l1: interval(1.0, 10.0)
      loss.weights.match_giou: interval(0.5, 5.0)
      loss.weights.match_ce: interval(0.5, 4.0)
