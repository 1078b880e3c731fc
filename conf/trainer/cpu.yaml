_target_: lightning.pytorch.Trainer
accelerator: cpu
devices: 1
max_steps: 3000
# the training stream is endless: validate every N steps, not per epoch
val_check_interval: 250
check_val_every_n_epoch: null
limit_val_batches: 1.0
log_every_n_steps: 20
gradient_clip_val: 0.1
# 32-true, or bf16-mixed (autocast to bfloat16: faster where the CPU has AVX-512 BF16 or AMX; python -m boxmap.bench model --precisions)
precision: 32-true
num_sanity_val_steps: 0
default_root_dir: ${paths.run_dir}
