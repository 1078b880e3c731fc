"""``python -m boxmap.train [overrides]``: train BoxMapNet from the Hydra configs in ``conf/``.

Examples::

    python -m boxmap.train experiment=smoke                 # 30 steps, a checkpoint, TensorBoard events
    python -m boxmap.train experiment=smoke ckpt_path=last  # resume runs/train/smoke/checkpoints/last.ckpt
    python -m boxmap.train model=paper loss=paper trainer.max_steps=2
    python -m boxmap.train --help                           # Hydra's help: groups and options

Checkpoints live in ``${paths.ckpt_dir}`` (``runs/train/<run_name>/checkpoints``), the same directory at
every launch, so ``ckpt_path=last`` resumes a killed run where it stopped. Resuming a run that already
reached ``trainer.max_steps`` trains ``trainer.max_steps`` more steps (said on the console); the global step
continues either way. SIGTERM or SIGINT saves ``last.ckpt`` at the end of the current batch and exits
with 143 or 130 and one line giving the command that resumes (:mod:`boxmap.training.interrupts`).
:func:`boxmap.training.run.train` is separate from this entry point so tests can call it.
"""

from __future__ import annotations

import shlex
import sys

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from boxmap import cli
from boxmap.configs import CONF_DIR
from boxmap.training.interrupts import TrainingInterrupted
from boxmap.training.run import train


def resume_command(checkpoint) -> str:
    """``python -m boxmap.train <this run's overrides> ckpt_path=<checkpoint>``."""
    overrides = [o for o in HydraConfig.get().overrides.task if not o.lstrip("+~").startswith("ckpt_path=")]
    return " ".join(["python -m boxmap.train", *map(shlex.quote, overrides), f"ckpt_path={checkpoint}"])


@hydra.main(version_base="1.3", config_path=CONF_DIR, config_name="config")
def main(cfg: DictConfig) -> float | None:
    try:
        metrics = train(cfg)
    except TrainingInterrupted as e:
        if e.rank == 0:
            where = (f"saved {e.checkpoint}; resume: {resume_command(shlex.quote(str(e.checkpoint)))}"
                     if e.checkpoint else "no checkpoint saved")
            print(f"interrupted by {e.signal_name} at step {e.step}: {where}", file=sys.stderr, flush=True)
        sys.exit(e.exit_code)
    except Exception as e:  # a BoxMapError, or one raised inside a _target_ Hydra built (its cause)
        err = cli.boxmap_error_of(e)
        if err is None:
            raise
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)
    value = metrics.get(cfg.get("optimized_metric") or "", None)
    return value


if __name__ == "__main__":
    sys.exit(cli.run_hydra(main, "conf/config.yaml"))
