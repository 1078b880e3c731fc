# @package _global_
# pre-training on occupancy crops (paper §IV-D), small model, a CPU-sized run
defaults:
  - override /model: small
  - override /loss: matched
run_name: pretrain-${model.name}-${loss.mode}
trainer:
  max_steps: 3000
  val_check_interval: 250
data:
  batch_size: 16
  num_workers: 1
