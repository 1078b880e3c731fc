# @package _global_
# The README's main job: pre-train the small model on generated plans (12 min 48 s on 2 CPU cores, measured),
# then a short exploration table (test plans) with the model it just trained.
defaults:
  - override /model: small
  - override /loss: matched
run_name: main
trainer:
  max_steps: 3000
  val_check_interval: 500
data:
  batch_size: 16
  num_workers: 1
explore_table:
  n_plans: 3
  n_rooms: 5
  n_starts: 1
  strategies: [greedy, rh, frontier, oracle]
