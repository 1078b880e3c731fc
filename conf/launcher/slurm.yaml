# @package hydra.launcher
# SLURM through hydra-submitit-launcher (pip install hydra-submitit-launcher; not a default dependency):
#   python -m boxmap.train -m hparams_search=boxmap_optuna +launcher=slurm trainer=ddp \
#       hydra.launcher.partition=gpu hydra.launcher.gpus_per_node=2
# Each Optuna trial becomes one SLURM job; with trainer=ddp each job trains on its node's GPUs.
_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
timeout_min: 240
nodes: 1
tasks_per_node: ${trainer.devices}
gpus_per_node: ${trainer.devices}
cpus_per_task: 8
mem_gb: 64
partition: null
array_parallelism: 4
setup: []
