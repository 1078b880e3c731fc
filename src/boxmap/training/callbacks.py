"""Lightning callbacks: a small exploration evaluation during training.

:class:`ExplorationEvalCallback` runs :func:`boxmap.explore.batch.evaluate_plans` at the end of a validation
(every ``every_n_val`` validations, or every ``every_n_epochs`` epochs when ``every_n_val`` is not given)
with a copy of the module's current net, on generated plans of the *validation* split (never the test
plans), and logs to TensorBoard: the Table I markdown as text (``explore/table``), per-strategy scalars
(``explore/<strategy>/steps``, ``.../updates``, ``.../coverage``, ``.../room_recall``, ``.../ssim``,
``.../hamming``; a metric a strategy does not define is left out), the violin
plot and the progression figures as images. Without a logger it still runs and keeps the result in
:attr:`last_summary` (and prints nothing); only global rank 0 evaluates. Outputs also go to
``<log_dir or default_root_dir>/exploration/step<global_step>/``.

Hydra (``conf/callbacks/default.yaml``)::

    exploration_eval:
      _target_: boxmap.training.callbacks.ExplorationEvalCallback
      every_n_val: 2
      n_plans: 2
      n_starts: 1
      strategies: [greedy, frontier]
"""

from __future__ import annotations

import copy
from pathlib import Path

import cv2
import lightning.pytorch as pl
import numpy as np
import torch

from boxmap.configs import eval_views
from boxmap.explore.batch import evaluate_plans
from boxmap.explore.summary import table_markdown
from boxmap.geometry.conventions import GAMMA_PX
from boxmap.mapping.predictors import ModelPredictor
from boxmap.model.weights import Predictor
from boxmap.world.plans import load_plans


class ExplorationEvalCallback(pl.Callback):
    def __init__(
        self,
        every_n_epochs: int = 1,
        every_n_val: int | None = None,
        n_plans: int = 2,
        n_starts: int = 1,
        strategies=("greedy", "frontier"),
        n_rooms: int = 5,
        max_updates: int = 30,
        figures: bool = True,
        threshold: float = 0.5,
        views: int | None = None,
    ):
        self.every_n_epochs = int(every_n_epochs) if every_n_epochs else 0
        self.every_n_val = int(every_n_val) if every_n_val else 0
        self.n_plans = int(n_plans)
        self.n_starts = int(n_starts)
        self.strategies = list(strategies)
        self.n_rooms = int(n_rooms)
        self.max_updates = int(max_updates)
        self.figures = bool(figures)
        self.threshold = float(threshold)
        self.views = views
        """Mirror images each crop is predicted in (:mod:`boxmap.model.tta`); None: ``eval.views``."""
        self._n_val = 0
        self._last_epoch = None
        self.last_summary: dict | None = None
        self.last_table: str | None = None

    def _due(self, trainer) -> bool:
        if self.every_n_val:
            return self._n_val % self.every_n_val == 0
        if self.every_n_epochs and trainer.current_epoch % self.every_n_epochs == 0:
            if self._last_epoch != trainer.current_epoch:
                self._last_epoch = trainer.current_epoch
                return True
        return False

    def plans(self):
        return load_plans(None, self.n_plans, self.n_rooms, split="val")

    def on_validation_end(self, trainer, pl_module) -> None:
        if getattr(trainer, "sanity_checking", False) or not trainer.is_global_zero:
            return
        self._n_val += 1
        if not self._due(trainer):
            return
        self.run(trainer, pl_module)

    def run(self, trainer, pl_module) -> dict:
        net = copy.deepcopy(pl_module.net).cpu().eval()
        gamma = getattr(pl_module, "gamma_px", GAMMA_PX)
        views = int(self.views or eval_views())
        predictor = ModelPredictor(Predictor(net, threshold=self.threshold, gamma_px=gamma, views=views))
        root = Path(trainer.log_dir or trainer.default_root_dir or ".")
        out = root / "exploration" / f"step{trainer.global_step:06d}"
        threads = torch.get_num_threads()
        torch.set_num_threads(1)  # batch-1 inference
        try:
            _, summary, figs = evaluate_plans(
                self.plans(), self.strategies, self.n_starts, predictor, out=out,
                explore={"max_updates": self.max_updates}, progress=False, figures=self.figures,
            )
        finally:
            torch.set_num_threads(threads)
        self.last_summary = summary
        self.last_table = table_markdown(summary)
        self._log(trainer, summary, figs)
        return summary

    def _log(self, trainer, summary, figs) -> None:
        loggers = getattr(trainer, "loggers", None) or []
        step = int(trainer.global_step)
        scalars = {f"explore/{s}/{k}": float(v[k]) for s, v in summary["strategies"].items() if v["episodes"]
                   for k in ("steps", "updates", "coverage", "room_recall", "ssim", "hamming")
                   if v[k] is not None}
        for lg in loggers:
            try:
                lg.log_metrics(scalars, step=step)
            except Exception:  # noqa: BLE001 - a logger that cannot take them is no reason to stop training
                pass
            exp = getattr(lg, "experiment", None)
            if exp is None:
                continue
            if hasattr(exp, "add_text"):
                exp.add_text("explore/table", self.last_table, step)
            if hasattr(exp, "add_image"):
                for name, path in figs.items():
                    img = _read_png(path)
                    if img is not None:
                        exp.add_image(f"explore/{name}", img, step, dataformats="HWC")


def _read_png(path):
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        return None
    return np.ascontiguousarray(img[:, :, ::-1])
