"""Fine-tuning data: crops whose channel 0 is the model's own previous prediction (paper §IV-D).

Along a frontier-exploration episode the model is rolled out: at each measurement it sees
``[render(G_{t-1}) cropped at p_t, scan_t]``, predicts rooms and doors in the crop, and its graph is updated
in the world frame (:class:`BoxMemory`: boxes predicted in this crop replace the ones that lay inside it,
boxes outside it are kept). Each sample carries that input with the ground truth of the crop, so the
fine-tuned model learns to correct its own mistakes carried over from the previous step.

Rendering (:func:`render_memory`): a pixel is free (+1) inside a remembered room or door box, occupied (-1)
elsewhere within the area the model has predicted for so far, unknown (0) beyond it — the same codes as the
occupancy channel of pre-training.

Refresh: rollouts must come from the model being trained, not the one it started from, or it would learn
to fix errors it no longer makes. The training process writes its current weights to ``weights_path``
every ``refresh_every`` steps (:class:`RolloutWeights` callback); each data worker checks the file's
modification time before every episode and reloads when it changed. Every 200 steps by default: a
reload costs ~20 ms per worker, an episode about 0.1-0.3 s, and the model moves little in 200 steps at
fine-tuning learning rates.
"""

from __future__ import annotations

import os
from pathlib import Path

import lightning.pytorch as pl
import numpy as np
import torch

from boxmap.data.crops import CropMaker
from boxmap.data.stream import ExplorationCrops
from boxmap.world.grid import CROP_SIZE


class BoxMemory:
    """World-frame room and door boxes (continuous pixels of the plan grid) and the area predicted so far."""

    def __init__(self, shape: tuple[int, int]):
        self.rooms = np.zeros((0, 4))
        self.doors = np.zeros((0, 4))
        self.covered = np.zeros(shape, dtype=bool)

    @staticmethod
    def _window(pose_rc, size: int) -> np.ndarray:
        r0, c0 = pose_rc[0] - size // 2, pose_rc[1] - size // 2
        return np.array([c0, r0, c0 + size, r0 + size], dtype=np.float64)

    def update(self, room_boxes: np.ndarray, door_boxes: np.ndarray, pose_rc, size: int = CROP_SIZE) -> None:
        """Replace what lay inside the crop at ``pose_rc`` by the crop's prediction (normalised boxes)."""
        win = self._window(pose_rc, size)

        def inside(b):
            if len(b) == 0:
                return np.zeros(0, bool)
            cx, cy = (b[:, 0] + b[:, 2]) / 2, (b[:, 1] + b[:, 3]) / 2
            return (cx >= win[0]) & (cx < win[2]) & (cy >= win[1]) & (cy < win[3])

        def to_world(b):
            return np.asarray(b, dtype=np.float64).reshape(-1, 4) * size + win[[0, 1, 0, 1]]

        self.rooms = np.concatenate([self.rooms[~inside(self.rooms)], to_world(room_boxes)])
        self.doors = np.concatenate([self.doors[~inside(self.doors)], to_world(door_boxes)])
        h, w = self.covered.shape
        r0, c0 = int(win[1]), int(win[0])
        self.covered[max(r0, 0) : max(min(r0 + size, h), 0), max(c0, 0) : max(min(c0 + size, w), 0)] = True


def render_memory(mem: BoxMemory, pose_rc, size: int = CROP_SIZE) -> np.ndarray:
    """Channel 0 ``float32 [size, size]``: +1 inside boxes, -1 elsewhere in the covered area, 0 beyond."""
    from boxmap.world.grid import crop_centered

    win = BoxMemory._window(pose_rc, size)
    out = np.where(crop_centered(mem.covered, pose_rc, size, fill=False), -1.0, 0.0).astype(np.float32)
    for b in np.concatenate([mem.rooms, mem.doors]):
        u0, v0, u1, v1 = b - win[[0, 1, 0, 1]]
        # pixel j is inside when u0 <= j + 0.5 < u1
        c0, c1 = int(np.ceil(u0 - 0.5)), int(np.ceil(u1 - 0.5))
        r0, r1 = int(np.ceil(v0 - 0.5)), int(np.ceil(v1 - 0.5))
        out[max(r0, 0) : max(min(r1, size), 0), max(c0, 0) : max(min(c1, size), 0)] = 1.0
    return out


class RolloutModel:
    """A predictor that reloads its weights when the file they come from changes."""

    def __init__(self, weights_path: str | None, fallback: str | None, threshold: float = 0.5):
        self.weights_path = weights_path
        self.fallback = fallback
        self.threshold = threshold
        self._mtime = None
        self._source = None
        self.predictor = None

    def refresh(self):
        from boxmap.predict import Predictor, weights_path_of

        path = self.weights_path if self.weights_path and os.path.exists(self.weights_path) else self.fallback
        path = str(weights_path_of(path))
        mtime = os.path.getmtime(path) if os.path.exists(path) else None
        if self.predictor is None or path != self._source or mtime != self._mtime:
            torch.set_num_threads(1)
            self.predictor = Predictor.load(path, threshold=self.threshold)
            self._source, self._mtime = path, mtime
        return self.predictor


def selfpred_samples(
    plan, plan_id: int, rng, gamma_px: float, model: RolloutModel, explore: dict | None = None
):
    """Samples of one frontier episode where channel 0 is the rendering of the model's previous graph."""
    from boxmap.explore.episode import ExploreConfig, run_episode
    from boxmap.explore.strategies.frontier import FrontierStrategy
    from boxmap.world.raster import rasterize

    world = rasterize(plan)
    maker = CropMaker(world, gamma_px=gamma_px)
    predictor = model.refresh()
    mem = BoxMemory(world.occupancy.shape)
    samples: list[dict] = []

    def grab(prev, local, pose):
        ch0 = render_memory(mem, pose) if samples else np.zeros((CROP_SIZE, CROP_SIZE), np.float32)
        s = maker.sample(None, local, pose, plan_id, ch0=ch0)
        pred = predictor.predict(s["input"])[0]
        mem.update(pred.room_boxes, pred.door_boxes, pose)
        samples.append(s)

    run_episode(
        world,
        FrontierStrategy(),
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
    """

    def __init__(
        self,
        *args,
        weights_path: str | None = None,
        fallback_weights: str | None = None,
        threshold: float = 0.5,
        **kw,
    ):
        super().__init__(*args, **kw)
        self.model = RolloutModel(weights_path, fallback_weights, threshold)

    def episode(self, plan, k: int, rng) -> list[dict]:
        return selfpred_samples(plan, k, rng, self.gamma_px, self.model, self.explore)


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
