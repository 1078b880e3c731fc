# Hydra's own files go under the run directory; the working directory is not changed.
run:
  dir: ${paths.run_dir}/hydra/${now:%Y-%m-%d_%H-%M-%S}
sweep:
  dir: ${paths.output_dir}/multirun/${now:%Y-%m-%d_%H-%M-%S}
  subdir: ${hydra.job.num}
job:
  chdir: false
