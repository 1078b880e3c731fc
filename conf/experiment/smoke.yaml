# @package _global_
# end to end on 2 CPU cores in well under 3 minutes: a checkpoint and TensorBoard events
run_name: smoke
trainer:
  max_steps: 30
  val_check_interval: 15
  limit_val_batches: 2
  log_every_n_steps: 5
model:
  image_every_n_steps: 10
data:
  batch_size: 4
  num_workers: 0
  n_rooms: [3, 4]
  explore:
    max_updates: 8
  train:
    n_plans: 8
  val:
    n_plans: 2
    length: 8
  test:
    n_plans: 2
    length: 8
callbacks:
  model_checkpoint:
    every_n_train_steps: 10
  exploration_eval:
    every_n_val: 2      # the second validation explores 2 plans: explore/table in TensorBoard
