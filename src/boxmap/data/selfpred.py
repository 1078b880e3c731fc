"""Fine-tuning data: crops whose channel 0 is the model's own previous prediction (paper §IV-D).

Along a frontier-exploration episode the model is rolled out: at each measurement it sees
``[render(G_{t-1}) cropped at p_t, scan_t]``, predicts rooms and doors in the crop, and its graph is updated
in the world frame with :class:`boxmap.mapping.topo.TopoGraph`, exactly as the BoxMap strategies do when they
explore (so the fine-tuned model sees at training time the inputs it will see at run time). Each sample
carries that input with the ground truth of the crop, so the model learns to correct its own mistakes
carried over from the previous step. The graph renders as an occupancy map (free in boxes and open doors,
occupied on the ring around them, unknown elsewhere), the codes of pre-training's channel 0.

Rollouts (``rollout``): along frontier episodes (``frontier``, the default: every part of a plan gets
measured), along the paper-mode Greedy episodes the model itself drives (``greedy``: the graph is the
strategy's own, so the inputs are exactly those of ``eval.mode=paper``, including where the robot stops too
early), or the two in turn by episode (``alternate``).

Refresh: rollouts must come from the model being trained, not the one it started from, or it would learn
to fix errors it no longer makes. The training process writes its current weights to ``weights_path``
every ``refresh_every`` steps (:class:`RolloutWeights` callback); each data worker checks the file's
modification time before every episode and reloads when it changed. Every 200 steps by default: a
reload is cheap next to an episode, and the model moves little in 200 steps at fine-tuning learning rates.
"""

from __future__ import annotations

import os
from pathlib import Path

import lightning.pytorch as pl
import numpy as np
import torch

from boxmap.data.crops import CropMaker
from boxmap.data.stream import ExplorationCrops, data_explorer
from boxmap.explore.episode import ExploreConfig, run_episode
from boxmap.explore.settings import conf_settings
from boxmap.explore.strategies import make_strategy
from boxmap.mapping.inputs import input_channel
from boxmap.mapping.predictors import ModelPredictor
from boxmap.mapping.step import graph_step
from boxmap.mapping.topo import TopoGraph
from boxmap.model.weights import Predictor, weights_path_of
from boxmap.world.grid import CROP_SIZE, UNKNOWN, crop_centered
from boxmap.world.raster import rasterize


class RolloutModel:
    """A predictor that reloads its weights when the file they come from changes."""
    def __init__(self, weights_path: str | None, fallback: str | None, threshold: float = 0.5,
                 views: int = 1):
        self.weights_path = weights_path
        self.fallback = fallback
        self.threshold = threshold
        self.views = int(views)
        self._mtime = None
        self._source = None
        self.predictor = None

    def refresh(self):

        path = self.weights_path if self.weights_path and os.path.exists(self.weights_path) else self.fallback
        path = str(weights_path_of(path))
        mtime = os.path.getmtime(path) if os.path.exists(path) else None
        if self.predictor is None or path != self._source or mtime != self._mtime:
            torch.set_num_threads(1)
            self.predictor = Predictor.load(path, threshold=self.threshold, views=self.views)
            self._source, self._mtime = path, mtime
        return self.predictor


def selfpred_samples(
    plan,
    plan_id: int,
    rng,
    gamma_px: float,
    model: RolloutModel,
    explore: dict | None = None,
    labels: dict | None = None,
    refine: bool = True,
    greedy: dict | None = None,
):
    """Samples of one episode where channel 0 is the rendering of the model's previous graph: a frontier
    episode with the graph updated alongside, or with ``greedy`` (the keywords of a paper-mode
    :class:`~boxmap.explore.strategies.GreedyStrategy`) the episode the model drives, on its own graph."""
    world = rasterize(plan)
    maker = CropMaker(world, gamma_px=gamma_px, **(labels or {}))
    predictor = ModelPredictor(model.refresh())
    if greedy is not None:
        strategy = make_strategy("greedy", predictor=predictor, **greedy)
    else:
        strategy, topo = data_explorer(), TopoGraph(tuple(world.occupancy.shape))
    samples: list[dict] = []

    def grab(prev, local, pose):
        graph = strategy.topo if greedy is not None else topo  # the greedy strategy updates its own next
        s = maker.sample(prev, local, pose, plan_id, ch0=input_channel(graph.render(), pose))
        # refined and checked on what has been measured, this scan included (as when exploring)
        measured = np.where(local != UNKNOWN, local, prev)
        s["measured"] = crop_centered(measured, pose, CROP_SIZE)  # channel 0 is not: refined metrics
        if greedy is None:
            graph_step(topo, predictor, s["input"], pose, measured, refine)
        samples.append(s)

    run_episode(
        world,
        strategy,
        seed=int(rng.integers(2**31)),
        config=ExploreConfig(**(explore or {})),
        keep_snapshots=False,
        on_measurement=grab,
    )
    return samples


class SelfPredictionCrops(ExplorationCrops):
    """:class:`ExplorationCrops` whose channel 0 comes from rolling the model out (see the module doc).

    Args (beyond :class:`ExplorationCrops`):
        weights_path: the file the training process refreshes (:class:`RolloutWeights`).
        fallback_weights: used until ``weights_path`` exists (the pretrained model).
        threshold: existence threshold of the rollout predictions.
        views: mirror images each rollout crop is predicted in (:mod:`boxmap.model.tta`).
        refine: refine the rollout predictions on the measured map (as exploration does).
        rollout: ``frontier``, ``greedy`` (paper mode, the strategy's ``conf/`` settings) or ``alternate``
            (greedy on odd plan indices).
    """
    ROLLOUTS = ("frontier", "greedy", "alternate")

    def __init__(
        self,
        *args,
        weights_path: str | None = None,
        fallback_weights: str | None = None,
        threshold: float = 0.5,
        views: int = 1,
        refine: bool = True,
        rollout: str = "frontier",
        **kw,
    ):
        super().__init__(*args, **kw)
        if rollout not in self.ROLLOUTS:
            known = ", ".join(self.ROLLOUTS)
            raise ValueError(f"data.selfpred.rollout must be one of {known}, got {rollout!r}")
        self.model = RolloutModel(weights_path, fallback_weights, threshold, views)
        self.refine = bool(refine)
        self.rollout = rollout
        self._greedy: dict | None = None

    def greedy_settings(self) -> dict:
        """The paper-mode Greedy keywords from ``conf/`` (composed once per process)."""
        if self._greedy is None:
            self._greedy = conf_settings("greedy", None, "paper")
        return self._greedy

    def episode(self, plan, k: int, rng) -> list[dict]:
        greedy = self.rollout == "greedy" or (self.rollout == "alternate" and k % 2 == 1)
        return selfpred_samples(
            plan, k, rng, self.gamma_px, self.model, self.explore, self.labels, refine=self.refine,
            greedy=self.greedy_settings() if greedy else None,
        )


class RolloutWeights(pl.Callback):
    """Write the module's current net to ``path`` at the start and every ``every_n_steps`` training steps."""
    def __init__(self, path: str, every_n_steps: int = 200):
        self.path = str(path)
        self.every_n_steps = int(every_n_steps)

    def _write(self, pl_module) -> None:
        cfg = pl_module.hparams.get("net_config")
        if not cfg:
            return
        tmp = Path(self.path + ".tmp")
        tmp.parent.mkdir(parents=True, exist_ok=True)
        state = {k: v.detach().cpu().clone() for k, v in pl_module.net.state_dict().items()}
        torch.save(
            {
                "format": "boxmap-weights",
                "version": 1,
                "net": dict(cfg),
                "state_dict": state,
                "gamma_px": float(pl_module.gamma_px),
                "card": {},
            },
            tmp,
        )
        os.replace(tmp, self.path)  # atomic: workers never read a half-written file

    def on_fit_start(self, trainer, pl_module) -> None:
        if trainer.is_global_zero:
            self._write(pl_module)

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        if trainer.is_global_zero and trainer.global_step % self.every_n_steps == 0:
            self._write(pl_module)
