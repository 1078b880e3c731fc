"""BoxMapLitModule: BoxMapNet + BoxMapCriterion, optimiser and scheduler from config, metrics and images.

Batches come from :func:`boxmap.data.stream.collate`: ``input [B, 2, S, S]``, ``tsdf [B, S, S]`` and
``targets`` (a list of per-sample box dicts). Logged:

* ``train/loss`` and every loss term ``train/<term>``; ``val/...`` likewise;
* the room existence gates ``q``: ``train/gate_mean`` (their mean), ``train/gates_open`` (queries with
  ``q >= 0.5`` per crop) and ``train/gates_undecided`` (share of queries with ``0.1 < q < 0.9``);
  ``val/...`` likewise. A collapse of the label-free objective shows here first: the gates close;
* ``val/room_f1`` (room boxes at IoU >= 0.5), ``val/door_f1``, ``val/room_precision``, ``val/room_recall``,
  ``val/tsdf_mae`` (predicted rooms and doors rendered with hard gates vs. the ground truth), accumulated
  over the whole validation set; ``train/room_f1`` and ``train/tsdf_mae`` on the batches that log images;
* TensorBoard images every ``image_every_n_steps`` training steps and at each validation: input channels,
  ground-truth TSDF, predicted TSDF, predicted boxes over the input (skipped without a logger).

With ``loss=paper`` the Hungarian matching serves these metrics only, never the loss.
"""

from __future__ import annotations

from collections.abc import Callable

import lightning.pytorch as pl
import numpy as np
import torch
from omegaconf import OmegaConf
from torch import nn

from boxmap.errors import BoxMapError
from boxmap.geometry.conventions import GAMMA_PX
from boxmap.mapping.refine import measured_of_input, refine_prediction
from boxmap.model.postprocess import door_candidates, outputs_to_predictions
from boxmap.model.weights import NEW_HEADS, load_net, load_weights
from boxmap.objectives.metrics import door_counts, f1_scores, predicted_tsdf, prediction_counts, room_counts
from boxmap.training.images import prediction_panel


@torch.no_grad()
def gate_stats(logits: torch.Tensor) -> dict[str, torch.Tensor]:
    """``gate_mean``, ``gates_open`` (queries with ``q >= 0.5`` per crop) and ``gates_undecided`` (share of
    queries with ``0.1 < q < 0.9``) of room existence logits ``[B, M]``."""
    q = logits.detach().sigmoid()
    return {
        "gate_mean": q.mean(),
        "gates_open": (q >= 0.5).sum(dim=-1).float().mean(),
        "gates_undecided": ((q > 0.1) & (q < 0.9)).float().mean(),
    }


class BoxMapLitModule(pl.LightningModule):
    """Args:
    net: the network (:class:`boxmap.model.BoxMapNet`).
    criterion: :class:`boxmap.objectives.losses.BoxMapCriterion`.
    optimizer: a partial ``torch.optim`` constructor (Hydra ``_partial_: true``) taking the parameters
        (``model.optimizer`` of ``conf/model/small.yaml``).
    scheduler: optional partial LR scheduler taking the optimiser; stepped every training step.
    gamma_px: TSDF truncation (the targets' and the rendering's).
    image_every_n_steps: TensorBoard images every N training steps (0: never).
    name: the model config's name (``conf/model/<name>.yaml``), logged as a hyper-parameter.
    net_config: the net's constructor kwargs, saved in checkpoints so :mod:`boxmap.predict` can rebuild it.
    pretrained: weights to start from (a weights file, a checkpoint, or ``"shipped"`` for the packaged
        model); their net must have the same architecture, but for the number of queries (the first
        queries are copied, :func:`boxmap.model.weights.load_weights`), and a head they lack
        (:data:`~boxmap.model.weights.NEW_HEADS`) starts from its initialisation.
    new_head_lr_factor: the learning rate of such a new head, as a multiple of the optimiser's (a head
        trained from scratch beside a pretrained net).
    train_only: parameter-name prefixes (e.g. ``["door_map_head."]``) to train; every other parameter is
        frozen and the modules holding only frozen parameters stay in eval mode (batch-norm statistics and
        dropout as loaded), so a head is added to a trained net without changing what the rest predicts.
        Empty: everything trains.
    """
    def __init__(
        self,
        net: nn.Module,
        criterion: nn.Module,
        optimizer: Callable,
        scheduler: Callable | None = None,
        gamma_px: float = GAMMA_PX,
        image_every_n_steps: int = 200,
        name: str = "",
        net_config: dict | None = None,
        pretrained: str | None = None,
        new_head_lr_factor: float = 1.0,
        train_only: list[str] | tuple[str, ...] | None = None,
    ):
        super().__init__()
        if net_config is not None and not isinstance(net_config, dict):  # a DictConfig from Hydra
            net_config = OmegaConf.to_container(net_config, resolve=True)
        self.save_hyperparameters(ignore=["net", "criterion", "optimizer", "scheduler"], logger=False)
        self.net = net
        self.criterion = criterion
        self.optimizer_factory = optimizer
        self.scheduler_factory = scheduler
        self.gamma_px = float(gamma_px)
        self.image_every_n_steps = int(image_every_n_steps)
        self._val_counts = None
        self.new_head_lr_factor = float(new_head_lr_factor)
        self._new_params: set[str] = set()
        if pretrained:
            src, _ = load_net(pretrained)
            try:
                loaded = load_weights(self.net, src.state_dict())
                self._new_params = {n for n in loaded if n.startswith(NEW_HEADS)}
            except RuntimeError as e:
                raise BoxMapError(
                    f"{pretrained}: pretrained weights do not fit model={name} ({str(e).splitlines()[0]})"
                ) from None
        self._frozen_modules: list[nn.Module] = []
        if train_only:
            self._freeze_all_but(tuple(str(t) for t in train_only))

    def _freeze_all_but(self, prefixes: tuple[str, ...]) -> None:
        named = dict(self.net.named_parameters())
        trained = [n for n in named if n.startswith(prefixes)]
        if not trained:
            raise BoxMapError(f"model.train_only={list(prefixes)}: no parameter of the net starts so "
                              f"(its heads: {sorted({n.split('.')[0] for n in named})})")
        for n, p in named.items():
            p.requires_grad_(n.startswith(prefixes))
        self._frozen_modules = [  # outside the trained heads, and holding nothing they train
            m for mn, m in self.net.named_modules()
            if mn and not (mn + ".").startswith(prefixes) and not any(p.requires_grad for p in m.parameters())
        ]

    def train(self, mode: bool = True):
        super().train(mode)
        self._keep_frozen_in_eval()
        return self

    def _keep_frozen_in_eval(self) -> None:
        for m in self._frozen_modules:  # frozen parts keep their loaded batch-norm statistics
            m.training = False

    def on_train_batch_start(self, batch, batch_idx) -> None:
        # Lightning sets modes without train(): it restores every submodule's captured mode after each
        # validation, so the frozen parts are put back in eval mode before every step
        self._keep_frozen_in_eval()

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        return self.net(x)

    # --- steps ---------------------------------------------------------------------------------------
    @staticmethod
    def targets_of(batch: dict) -> list[dict]:
        return [
            {**t, "tsdf": batch["tsdf"][b], "input": batch["input"][b]}
            for b, t in enumerate(batch["targets"])
        ]

    def _losses(self, batch, stage: str):
        out = self.net(batch["input"])
        losses = self.criterion(
            out, self.targets_of(batch), step=self.global_step if stage == "train" else None
        )
        bs = batch["input"].shape[0]
        logs = {f"{stage}/{k.split('/', 1)[1]}": v.detach() for k, v in losses.items() if k != "loss/total"}
        logs.update({f"{stage}/{k}": v for k, v in gate_stats(out["pred_logits"]).items()})
        on = {"on_step": stage == "train", "on_epoch": stage != "train", "batch_size": bs}
        self.log_dict(logs, prog_bar=False, **on)
        self.log(f"{stage}/loss", losses["loss/total"].detach(), prog_bar=True, **on)
        return out, losses["loss/total"]

    def training_step(self, batch, batch_idx):
        out, loss = self._losses(batch, "train")
        if not torch.isfinite(loss):
            raise FloatingPointError(f"non-finite training loss {float(loss)} at step {self.global_step}")
        if self.image_every_n_steps and self.global_step % self.image_every_n_steps == 0:
            counts = self._counts(out, batch)
            self.log_dict(
                {
                    "train/room_f1": f1_scores(*counts["room"])["f1"],
                    "train/tsdf_mae": counts["mae"] / counts["n"],
                },
                batch_size=batch["input"].shape[0],
            )
            self._log_images(out, batch, "train")
        return loss

    def on_validation_epoch_start(self) -> None:
        z = [0, 0, 0]
        self._val_counts = {"room": z, "door": z, "room_refined": z, "door_refined": z, "mae": 0.0, "n": 0}

    def validation_step(self, batch, batch_idx):
        out, _ = self._losses(batch, "val")
        c = self._counts(out, batch, refined=True)
        acc = self._val_counts
        for k in ("room", "door", "door_pairwise", "room_refined", "door_refined"):
            if k in c:  # door_pairwise: only a net with a door map has a second door head
                acc[k] = [a + b for a, b in zip(acc.get(k, [0, 0, 0]), c[k], strict=True)]
        acc["mae"] += c["mae"]
        acc["n"] += c["n"]
        if batch_idx == 0:
            self._log_images(out, batch, "val")

    def on_validation_epoch_end(self) -> None:
        acc = self._val_counts
        if not acc or acc["n"] == 0:
            return
        room, door = f1_scores(*acc["room"]), f1_scores(*acc["door"])
        self.log_dict(
            {
                "val/room_f1": room["f1"],
                "val/room_precision": room["precision"],
                "val/room_recall": room["recall"],
                "val/door_f1": door["f1"],
                "val/tsdf_mae": acc["mae"] / acc["n"],
            },
            prog_bar=True,
        )
        # the same after refinement on the measured map (boxmap.mapping.refine; doors: measured openings only)
        self.log_dict(
            {
                "val/room_f1_refined": f1_scores(*acc["room_refined"])["f1"],
                "val/door_f1_refined": f1_scores(*acc["door_refined"])["f1"],
            }
        )
        if "door_pairwise" in acc:  # the pairwise head of a net with a door map
            self.log("val/door_f1_pairwise", f1_scores(*acc["door_pairwise"])["f1"])

    def test_step(self, batch, batch_idx):
        return self.validation_step(batch, batch_idx)

    on_test_epoch_start = on_validation_epoch_start
    on_test_epoch_end = on_validation_epoch_end

    # --- metrics and pictures ------------------------------------------------------------------------
    @torch.no_grad()
    def _counts(self, out, batch, refined: bool = False) -> dict:
        """tp / predicted / ground-truth counts of rooms and doors, and the summed TSDF MAE; with
        ``refined`` also those of the predictions refined on the measured map (``batch["measured"]``
        when the data provide it, else the input's channels, exact in pre-training)."""
        room = list(room_counts(out, batch["targets"]))
        door = list(door_counts(out, batch["targets"]))
        h, w = batch["tsdf"].shape[-2:]
        pred = predicted_tsdf(out, h, w, self.gamma_px)
        mae = (pred - batch["tsdf"]).abs().mean(dim=(1, 2)).sum().item()
        c = {"room": room, "door": door, "mae": mae, "n": int(batch["tsdf"].shape[0])}
        if "door_map_logits" in out:  # the pairwise head beside it, for comparison
            pairwise = {k: v for k, v in out.items() if not k.startswith("door_map_")}
            c["door_pairwise"] = list(door_counts(pairwise, batch["targets"]))
        if refined:
            inputs = batch["input"].cpu().numpy()
            measured = batch.get("measured")
            preds = [
                refine_prediction(
                    p,
                    measured[b].cpu().numpy() if measured is not None else measured_of_input(inputs[b]),
                    keep_unmeasured=False,
                )
                for b, p in enumerate(outputs_to_predictions(out))
            ]
            rc = prediction_counts(preds, batch["targets"])
            c["room_refined"], c["door_refined"] = list(rc["room"]), list(rc["door"])
        return c

    @torch.no_grad()
    def _log_images(self, out, batch, stage: str, n: int = 4) -> None:
        exp = getattr(self.logger, "experiment", None) if self.logger is not None else None
        if exp is None or not hasattr(exp, "add_image"):
            return
        h, w = batch["tsdf"].shape[-2:]
        pred = predicted_tsdf(out, h, w, self.gamma_px).cpu().numpy()
        keep = (out["pred_logits"].sigmoid() >= 0.5).cpu().numpy()
        dboxes, dlogits = door_candidates(out)
        dboxes, dkeep = dboxes.cpu().numpy(), (dlogits.sigmoid() >= 0.5).cpu().numpy()
        rows = []
        for b in range(min(n, batch["input"].shape[0])):
            rows.append(
                prediction_panel(
                    batch["input"][b].cpu().numpy(),
                    batch["tsdf"][b].cpu().numpy(),
                    pred[b],
                    out["pred_boxes"][b].cpu().numpy()[keep[b]],
                    dboxes[b][dkeep[b]],
                    batch["targets"][b]["room_boxes"].cpu().numpy(),
                )
            )
        img = np.concatenate(rows, axis=0)
        exp.add_image(f"{stage}/predictions", img, self.global_step, dataformats="HWC")

    # --- optimisation --------------------------------------------------------------------------------
    def configure_optimizers(self):
        params = [p for p in self.parameters() if p.requires_grad]
        if self._new_params and self.new_head_lr_factor != 1.0:
            base = self.optimizer_factory.keywords["lr"]
            named = [(n, p) for n, p in self.net.named_parameters() if p.requires_grad]
            params = [
                {"params": [p for n, p in named if n not in self._new_params]},
                {"params": [p for n, p in named if n in self._new_params],
                 "lr": base * self.new_head_lr_factor},
            ]
            params = [g for g in params if g["params"]]
        opt = self.optimizer_factory(params=params)
        if self.scheduler_factory is None:
            return opt
        sched = self.scheduler_factory(optimizer=opt)
        return {"optimizer": opt, "lr_scheduler": {"scheduler": sched, "interval": "step", "frequency": 1}}
