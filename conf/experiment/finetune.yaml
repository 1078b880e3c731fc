# @package _global_
# fine-tuning on the model's own predictions (paper §IV-D): channel 0 of every input is the rendering of
# the model's previous graph, rolled out along frontier episodes with the weights being trained
# (refreshed every callbacks.rollout_weights.every_n_steps steps; boxmap.data.selfpred)
run_name: finetune-${model.name}
model:
  pretrained: shipped          # or a weights file / checkpoint: model.pretrained=PATH
  optimizer:
    lr: 1.0e-4
  scheduler:
    warmup_steps: 20
trainer:
  max_steps: 1000
data:
  selfpred:
    weights_path: ${paths.run_dir}/rollout_weights.pt
    fallback_weights: ${model.pretrained}
    rollout: frontier          # frontier | greedy (paper mode, the model drives) | alternate
    views: 1                   # mirror images each rollout crop is predicted in (boxmap.model.tta; eval.views)
callbacks:
  rollout_weights:
    _target_: boxmap.data.selfpred.RolloutWeights
    path: ${paths.run_dir}/rollout_weights.pt
    every_n_steps: 200
