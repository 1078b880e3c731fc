# BoxMap training: `python -m boxmap.train [group=option ...] [key=value ...]`
# Groups: model (small|paper), loss (matched|paper|hybrid), data (stream), trainer (cpu|gpu|ddp|ddp_cpu),
# logger (tensorboard|none), callbacks (default), experiment (smoke|pretrain|paper|finetune|main),
# hparams_search (boxmap_optuna).
defaults:
  - _self_
  - paths: default
  - model: small
  - loss: matched
  - data: stream
  - trainer: cpu
  - logger: tensorboard
  - callbacks: default
  - hydra: default
  - experiment: null
  - hparams_search: null

task_name: train
# checkpoints and TensorBoard events live in ${paths.run_dir}: stable across launches, so
# `ckpt_path=last` finds ${paths.ckpt_dir}/last.ckpt
run_name: ${model.name}-${loss.mode}
seed: 0
# torch threads of the training process: auto = the CPUs it may use (affinity, cgroup quota); or a number
torch_threads: auto
ckpt_path: null
# the metric an hparams search optimises (returned by train())
optimized_metric: val/room_f1
test: false
