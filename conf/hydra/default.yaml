# Hydra's own files go under the run directory; the working directory is not changed.
run:
  dir: ${paths.run_dir}/hydra/${now:%Y-%m-%d_%H-%M-%S}
sweep:
  dir: ${paths.output_dir}/multirun/${now:%Y-%m-%d_%H-%M-%S}
  subdir: ${hydra.job.num}
job:
  chdir: false
help:
  app_name: boxmap.train
  header: |
    python -m boxmap.train [group=option ...] [key=value ...]: train BoxMapNet (Hydra + Lightning).

    Examples:
      python -m boxmap.train experiment=main                      # the README's main job
      python -m boxmap.train experiment=smoke                     # 30 steps: checkpoint + TensorBoard
      python -m boxmap.train experiment=smoke ckpt_path=last      # resume (runs/train/<run_name>/checkpoints)
      python -m boxmap.train experiment=pretrain loss=paper       # the paper's label-free objective
      python -m boxmap.train experiment=finetune model.pretrained=PATH
      python -m boxmap.train -m hparams_search=boxmap_optuna      # Optuna sweep (sweeps/README.md)
  footer: |
    Runs write to runs/train/<run_name>/ (checkpoints/, tb/); `tensorboard --logdir runs/train`.
    SIGTERM or Ctrl+C: last.ckpt after the current batch, exit 143 / 130 and the command that resumes.
    trainer=ddp_cpu: 2 processes on CPU (gloo); callbacks.sample_log.path=FILE records each step's samples.
    Use --cfg job to print the composed config.
