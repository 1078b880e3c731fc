"""``train(cfg)``: build the data, net, criterion, module, loggers and trainer from a composed config and fit.

Checkpoints live in ``${paths.ckpt_dir}`` (``runs/train/<run_name>/checkpoints``), the same directory at
every launch, so ``ckpt_path=last`` resumes a killed run where it stopped. Resuming a run that already
reached ``trainer.max_steps`` trains ``trainer.max_steps`` more steps (said on the console); the global step
continues either way. A run stopped by SIGTERM or SIGINT saves ``last.ckpt`` first and raises
:class:`~boxmap.training.interrupts.TrainingInterrupted` (:mod:`boxmap.training.interrupts`).
"""

from __future__ import annotations

import copy
from pathlib import Path

import hydra
import lightning.pytorch as pl
import torch
from omegaconf import DictConfig, OmegaConf, open_dict

from boxmap.configs import eval_views
from boxmap.errors import BoxMapError
from boxmap.explore.batch import evaluate_plans
from boxmap.explore.settings import conf_settings
from boxmap.mapping.predictors import ModelPredictor
from boxmap.model.safe_load import unsafe_allowed
from boxmap.model.weights import Predictor
from boxmap.training.checkpoints import check_fits, checkpoint_of
from boxmap.training.interrupts import InterruptCheckpoint, TrainingInterrupted
from boxmap.training.threads import set_training_threads
from boxmap.world.plans import load_plans


def resolve_ckpt(cfg: DictConfig) -> str | None:
    """``ckpt_path``: ``null``, ``last`` (the run's last.ckpt, which must exist) or a path (must exist)."""
    ck = cfg.get("ckpt_path")
    if ck in (None, "", "null"):
        return None
    path = Path(cfg.paths.ckpt_dir) / "last.ckpt" if ck == "last" else Path(ck)
    if not path.is_file():
        raise BoxMapError(f"{path}: checkpoint not found (ckpt_path={ck}); train without ckpt_path first")
    return str(path)


def _instantiate_list(node) -> list:
    if not node:
        return []
    return [hydra.utils.instantiate(v) for v in node.values() if v is not None and "_target_" in v]


def train(cfg: DictConfig) -> dict[str, float]:
    """Fit (and optionally test) the model described by ``cfg``; return the final metrics."""
    pl.seed_everything(int(cfg.seed), workers=True, verbose=False)  # stderr: errors only
    set_training_threads(cfg.get("torch_threads", "auto"))
    if torch.cuda.is_available():  # on CPUs "medium" routes matmuls through slow bf16 paths
        torch.set_float32_matmul_precision("medium")
    ckpt = resolve_ckpt(cfg)
    resumed = checkpoint_of(ckpt) if ckpt is not None else None
    if ckpt is not None:
        step = int(resumed["global_step"])
        if step >= int(cfg.trainer.max_steps):
            with open_dict(cfg):
                cfg.trainer.max_steps = step + int(cfg.trainer.max_steps)
            print(
                f"resuming {ckpt} at step {step}: it reached max_steps, "
                f"training on to {cfg.trainer.max_steps}"
            )
        else:
            print(f"resuming {ckpt} at step {step} of {cfg.trainer.max_steps}")

    datamodule = hydra.utils.instantiate(cfg.data)
    net = hydra.utils.instantiate(cfg.model.net)
    criterion = hydra.utils.instantiate(cfg.loss)
    model_cfg = OmegaConf.to_container(cfg.model, resolve=True)
    net_config = {k: v for k, v in model_cfg.pop("net").items() if k != "_target_"}  # else Hydra builds it
    module = hydra.utils.instantiate(model_cfg, net=net, criterion=criterion, net_config=net_config)
    if resumed is not None:
        check_fits(ckpt, resumed, module)

    loggers = _instantiate_list(cfg.get("logger"))
    callbacks = _instantiate_list(cfg.get("callbacks"))
    if not loggers:  # nothing to monitor the learning rate into
        callbacks = [c for c in callbacks if not isinstance(c, pl.callbacks.LearningRateMonitor)]
    # the stop on SIGINT is raised at the end of a batch: after every other callback has seen it
    callbacks.sort(key=lambda c: isinstance(c, InterruptCheckpoint))
    trainer: pl.Trainer = hydra.utils.instantiate(cfg.trainer, logger=loggers or False, callbacks=callbacks)
    if loggers:
        for lg in loggers:
            lg.log_hyperparams(OmegaConf.to_container(cfg, resolve=True))
    run_dir = Path(cfg.paths.run_dir)
    print(f"run directory: {run_dir}  (tensorboard --logdir {run_dir})")
    fit(trainer, module, datamodule, ckpt)
    metrics = {k: float(v) for k, v in trainer.callback_metrics.items() if v.numel() == 1}
    if cfg.get("test"):
        trainer.test(module, datamodule=datamodule)
        metrics.update({k: float(v) for k, v in trainer.callback_metrics.items() if v.numel() == 1})
    metrics["global_step"] = float(trainer.global_step)
    if cfg.get("explore_table") and trainer.is_global_zero:
        table = exploration_table(module, cfg.explore_table, run_dir / "explore")
        print("\nexploration with the model just trained (R1 steps, R2 updates; lower is better):\n" + table)
    return metrics


def fit(trainer: pl.Trainer, module, datamodule, ckpt: str | None) -> None:
    """``trainer.fit``; a fit stopped by SIGTERM or SIGINT (Lightning exits the fit with ``SystemExit``
    then) -> :class:`TrainingInterrupted` naming the checkpoint its :class:`InterruptCheckpoint` saved."""
    stoppers = [c for c in trainer.callbacks if isinstance(c, InterruptCheckpoint)]
    try:
        trainer.fit(module, datamodule=datamodule, ckpt_path=ckpt, weights_only=not unsafe_allowed())
    except BaseException as e:  # SIGTERMException is a SystemExit; SIGINT ends in one too
        stopped = next((c.stopped for c in stoppers if c.stopped), None)
        if stopped is None:
            raise
        raise TrainingInterrupted(*stopped, trainer.global_step, trainer.global_rank) from e


def exploration_table(module, tcfg, out: Path) -> str:
    """A short exploration evaluation (:func:`boxmap.explore.batch.evaluate_plans`) with ``module``'s net
    on ``tcfg`` (``explore_table`` of the config: ``n_plans``, ``n_rooms``, ``n_starts``, ``strategies``,
    ``mode`` of the graph strategies), every strategy with its ``conf/strategy`` settings as
    ``python -m boxmap.evaluate`` runs it; returns its Table-I markdown."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # batch-1 inference: more threads only contend
    try:
        net = copy.deepcopy(module.net).cpu().eval()
        views = int(tcfg.get("views") or eval_views())
        predictor = ModelPredictor(Predictor(net, gamma_px=module.gamma_px, views=views))
        plans = load_plans(None, int(tcfg.n_plans), int(tcfg.n_rooms))
        mode = str(tcfg.get("mode", "grid"))
        strategies = list(tcfg.strategies)
        evaluate_plans(
            plans,
            strategies,
            int(tcfg.n_starts),
            predictor,
            out=out,
            strategy_kwargs={s: conf_settings(s, mode=mode) for s in strategies},
            progress=True,
            figures=True,
            mode=mode,
        )
    finally:
        torch.set_num_threads(threads)
    return (out / "table.md").read_text()
