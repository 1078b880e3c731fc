# @package _global_
# The README's main job: pre-train the small model on generated plans, then a short exploration table
# (test plans) with the model it just trained.
run_name: main
trainer:
  val_check_interval: 500
explore_table:
  n_plans: 3
  n_rooms: 5
  n_starts: 1
  strategies: [greedy, rh, frontier, oracle]
