# @package _global_
# The README's main job: fine-tune the shipped small model on its own predictions (the paper's second
# training stage, experiment=finetune), then a short exploration table (test plans) with the model it
# just trained. Pre-training from scratch: experiment=pretrain.
defaults:
  - finetune
  - _self_
run_name: main
trainer:
  max_steps: 400
  val_check_interval: 200
explore_table:
  n_plans: 3
  n_rooms: 5
  n_starts: 3
  strategies: [greedy, rh, frontier, oracle]
  mode: paper     # the graph strategies' mode (eval.mode): paper | compact | grid
