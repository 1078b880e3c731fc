# @package _global_
# pre-training on occupancy crops (paper §IV-D): the defaults (small model, matched loss, a CPU-sized run)
run_name: pretrain-${model.name}-${loss.mode}
