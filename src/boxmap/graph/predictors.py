"""Crop predictors for the graph strategies: the trained network, a ground-truth "oracle" stand-in, or none.

Both answer ``predict(inputs [2, S, S], pose_rc) -> CropPrediction`` (boxes normalised over the crop,
``door_rooms`` indexing ``room_boxes``), so a strategy does not care which it holds.

:class:`OraclePredictor` returns the ground-truth boxes of the crop exactly as the training targets are cut
(:class:`boxmap.data.crops.CropMaker`: boxes with at least ``min_visible`` of their area inside the crop,
clipped to it), whatever the inputs: a test double for the graph code, and the upper bound of BoxMap with a
perfect network (strategies ``greedy_gt`` / ``rh_gt``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from boxmap.data.crops import CropMaker
from boxmap.predict import CropPrediction
from boxmap.world.raster import Raster


class OraclePredictor:
    """Ground-truth boxes of the crop at ``pose_rc`` (see the module docstring)."""

    def __init__(self, world: Raster, min_visible: float = 0.3, size: int = 128):
        self.world = world
        self.maker = CropMaker(world, min_visible=min_visible, size=size)
        self.size = size

    def predict(self, inputs, pose_rc) -> CropPrediction:
        w = self.world
        rb, rkeep = self.maker.crop_boxes(w.room_boxes, pose_rc)
        db, dkeep = self.maker.crop_boxes(w.door_boxes, pose_rc)
        box_idx = np.flatnonzero(rkeep)
        room_of = w.room_box_room[box_idx]
        door_boxes, door_rooms = [], []
        for d in np.flatnonzero(dkeep):
            db_ = w.door_boxes[d]
            c = np.array([(db_[0] + db_[2]) / 2, (db_[1] + db_[3]) / 2])
            pair = []
            for room in w.door_rooms[d]:
                cand = [n for n, r in enumerate(room_of) if r == room]
                if not cand:
                    break
                dist = [_point_box(c, w.room_boxes[box_idx[n]]) for n in cand]
                pair.append(cand[int(np.argmin(dist))])
            if len(pair) == 2:
                door_boxes.append(db[d])
                door_rooms.append(pair)
        n = len(box_idx)
        return CropPrediction(
            room_boxes=rb[rkeep].astype(np.float32).reshape(-1, 4),
            room_scores=np.ones(n, np.float32),
            door_boxes=np.array(door_boxes, np.float32).reshape(-1, 4),
            door_rooms=np.array(door_rooms, np.int64).reshape(-1, 2),
            door_scores=np.ones(len(door_boxes), np.float32),
        )


def _point_box(c, b) -> float:
    dx = max(b[0] - c[0], 0.0, c[0] - b[2])
    dy = max(b[1] - c[1], 0.0, c[1] - b[3])
    return float(np.hypot(dx, dy))


class NullPredictor:
    """Predicts no room and no door: with refinement on, the graph is what the measurements alone give
    (rooms seen whole, doors seen through, placeholder rooms behind them), the ablation that shows what the
    network adds (``eval.predictor=none``)."""

    def predict(self, inputs, pose_rc) -> CropPrediction:
        z4, z2 = np.zeros((0, 4), np.float32), np.zeros((0, 2), np.int64)
        return CropPrediction(z4, np.zeros(0, np.float32), z4, z2, np.zeros(0, np.float32))


class ModelPredictor:
    """A :class:`boxmap.predict.Predictor` behind the ``predict(inputs, pose_rc)`` interface."""

    def __init__(self, predictor):
        self.predictor = predictor

    def predict(self, inputs, pose_rc) -> CropPrediction:
        return self.predictor.predict(np.asarray(inputs, np.float32)[None])[0]


SMALL_CONF = Path(__file__).resolve().parents[3] / "conf" / "model" / "small.yaml"


def load_predictor(path=None, threshold: float = 0.5, device: str = "cpu"):
    """:class:`boxmap.predict.Predictor` from a weights file or checkpoint (default: the shipped model).

    Old Lightning checkpoints without a ``net_config`` hyper-parameter are rebuilt from
    ``conf/model/small.yaml``'s net (the preset they were trained with), with the number of queries and the
    door-offset output read off the weights.
    """
    from boxmap.errors import BoxMapError
    from boxmap.predict import Predictor

    try:
        return Predictor.load(path, threshold=threshold, device=device)
    except BoxMapError as e:
        if "net_config" not in str(e) or not SMALL_CONF.is_file():
            raise
    import torch
    import yaml

    from boxmap.model import BoxMapNet

    cfg = yaml.safe_load(SMALL_CONF.read_text())["net"]
    cfg = {k: v for k, v in cfg.items() if k != "_target_"}
    blob = torch.load(path, map_location="cpu", weights_only=False)
    state = {k[4:]: v for k, v in blob["state_dict"].items() if k.startswith("net.")}
    # the preset may have moved on since the checkpoint: take what the weights say
    if "query_embed.weight" in state:
        cfg["num_queries"] = int(state["query_embed.weight"].shape[0])
    door = sorted((int(k.split(".")[3]), k) for k in state
                  if k.startswith("door_head.box_embed.layers.") and k.endswith(".weight"))
    if door and int(state[door[-1][1]].shape[0]) == 2:
        cfg["door_max_offset"] = 0.0
    net = BoxMapNet(**cfg)
    try:
        net.load_state_dict(state)
    except RuntimeError as e:
        first = str(e).splitlines()[0]
        raise BoxMapError(f"{path}: weights do not fit conf/model/small.yaml ({first})") from None
    gamma = float(blob.get("hyper_parameters", {}).get("gamma_px", 4.0))
    return Predictor(net.eval(), threshold=threshold, gamma_px=gamma, device=device)
