# 2 processes on CPU with Lightning's DDP over gloo (no GPU needed): each rank streams its own share of
# the plans (boxmap.data.stream); checkpoints hold both ranks' stream positions (boxmap.data.datamodule)
defaults:
  - cpu
  - _self_
accelerator: cpu
devices: 2
strategy:
  _target_: lightning.pytorch.strategies.DDPStrategy
  process_group_backend: gloo
