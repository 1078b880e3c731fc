tensorboard:
  _target_: lightning.pytorch.loggers.TensorBoardLogger
  save_dir: ${paths.run_dir}
  name: tb
  default_hp_metric: false
