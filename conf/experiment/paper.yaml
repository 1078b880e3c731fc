# @package _global_
# the paper's setting: paper-size model, its label-free loss, 400 five-room training plans, M = 6
defaults:
  - override /model: paper
  - override /loss: paper
run_name: paper
trainer:
  max_steps: 20000
  val_check_interval: 500
data:
  batch_size: 32
  n_rooms: [5, 5]
