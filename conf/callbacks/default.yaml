model_checkpoint:
  _target_: boxmap.training.checkpointing.StepCheckpoint  # Lightning's, and the last step of every fit
  dirpath: ${paths.ckpt_dir}
  filename: "step{step:06d}"
  auto_insert_metric_name: false
  save_last: true
  every_n_train_steps: 250
  save_top_k: -1
  # one last.ckpt: a resumed run overwrites the interrupt's instead of writing last-v1.ckpt beside it
  enable_version_counter: false
learning_rate_monitor:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: step
progress_bar:
  _target_: lightning.pytorch.callbacks.TQDMProgressBar
  refresh_rate: 10
# a small exploration evaluation (validation plans) logged to TensorBoard: explore/table, explore/<strategy>/*
exploration_eval:
  _target_: boxmap.training.callbacks.ExplorationEvalCallback
  every_n_val: 4
  n_plans: 2
  n_starts: 1
  strategies: [greedy, frontier]
# debug: every step's sample ids over all ranks, one JSON line per step (off while path is null)
sample_log:
  _target_: boxmap.training.sample_log.SampleLog
  path: null
# SIGTERM / SIGINT: last.ckpt at the end of the current batch, then exit 143 / 130 with the resume command
interrupt_checkpoint:
  _target_: boxmap.training.interrupts.InterruptCheckpoint
  dirpath: ${paths.ckpt_dir}
