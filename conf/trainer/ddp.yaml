# several GPUs with Lightning's DDP: each rank streams its own share of the plans (boxmap.data.stream)
defaults:
  - cpu
  - _self_
accelerator: gpu
devices: 2
strategy: ddp
sync_batchnorm: true
precision: 16-mixed
