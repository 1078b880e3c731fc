"""Crop predictors for the graph strategies: the trained network, a ground-truth "oracle" stand-in, or none.

All three answer ``predict(inputs [2, S, S], pose_rc) -> CropPrediction`` (boxes normalised over the crop,
``door_rooms`` indexing ``room_boxes``), so a strategy does not care which it holds.

:class:`OraclePredictor` returns the ground-truth boxes of the crop exactly as the training targets are cut
(:func:`boxmap.world.grid.crop_boxes`, as :class:`boxmap.data.crops.CropMaker` does: boxes with at least
``min_visible`` of their area inside the crop, clipped to it), whatever the inputs: a test double for the
graph code, and the upper bound of BoxMap with a perfect network (strategies ``greedy_gt`` / ``rh_gt``).
It reads the plan, so only the ground-truth strategies hold one
(:func:`boxmap.explore.episode.hand_ground_truth`).
With ``true_pose`` (a callable giving the robot's true cell) the crop is cut at the true cell while the
strategy places it at the believed one: the boxes land where a perfect network would put them under
odometry drift, moved with the scan (axis-aligned, so a heading error is not followed).
"""

from __future__ import annotations

import numpy as np

from boxmap.geometry.pixel_boxes import point_box_distance
from boxmap.model.postprocess import CropPrediction
from boxmap.model.weights import Predictor
from boxmap.world.grid import crop_boxes
from boxmap.world.raster import Raster


class OraclePredictor:
    """Ground-truth boxes of the crop at ``pose_rc`` (see the module docstring)."""

    def __init__(self, world: Raster, min_visible: float = 0.3, size: int = 128, true_pose=None):
        self.world = world
        self.min_visible = float(min_visible)
        self.size = size
        self.true_pose = true_pose

    def predict(self, inputs, pose_rc) -> CropPrediction:
        w = self.world
        if self.true_pose is not None:
            pose_rc = self.true_pose()
        rb, rkeep = crop_boxes(w.room_boxes, pose_rc, self.size, self.min_visible)
        db, dkeep = crop_boxes(w.door_boxes, pose_rc, self.size, self.min_visible)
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
                dist = [point_box_distance(c, w.room_boxes[box_idx[n]]) for n in cand]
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


class NullPredictor:
    """Predicts no room and no door: with refinement on, the graph is what the measurements alone give
    (rooms seen whole, doors seen through, placeholder rooms behind them), the ablation that shows what the
    network adds (``eval.predictor=none``)."""

    def predict(self, inputs, pose_rc) -> CropPrediction:
        z4, z2 = np.zeros((0, 4), np.float32), np.zeros((0, 2), np.int64)
        return CropPrediction(z4, np.zeros(0, np.float32), z4, z2, np.zeros(0, np.float32))


class ModelPredictor:
    """A :class:`boxmap.model.weights.Predictor` behind the ``predict(inputs, pose_rc)`` interface."""

    def __init__(self, predictor):
        self.predictor = predictor

    def predict(self, inputs, pose_rc) -> CropPrediction:
        return self.predictor.predict(np.asarray(inputs, np.float32)[None])[0]


def load_predictor(path=None, threshold: float = 0.5, device: str = "cpu", views: int = 1) -> Predictor:
    """:class:`boxmap.model.weights.Predictor` from a weights file or checkpoint (default: the shipped
    model), each crop predicted in ``views`` mirror images (:mod:`boxmap.model.tta`)."""
    return Predictor.load(path, threshold=threshold, device=device, views=views)
