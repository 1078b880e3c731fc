"""Paper baseline C4: frontier exploration whose information gain is counted on a *completed* map.

Completion model: the BoxMap network itself, used as a map completer. At each measurement it sees the
accumulated occupancy map before this scan (channel 0) and the scan (channel 1), exactly its
pre-training input, and predicts the crop's room and door boxes; their union (pixel centres inside) is
the predicted free space :math:`\\hat M^{occ}_t`. (The paper used the completion network of Wang et al.
2023; ours is the model this project trains, so C4 gets no knowledge the graph methods lack.)

Gain (paper: "all the connected pixels that are unknown in the current map but free according to the
completed map"): the cells unknown in :math:`M^{occ}_t` and predicted free form 8-connected components;
``I(p_f)`` is the number of cells of the components touching frontier ``f`` (within one pixel of one of
its cells) that lie within sensor range of ``p_f``. Frontiers with ``I(p_f) < min_gain`` are no candidates
(the completed map says nothing is behind them: a glancing view into a corner, the outside); among the
others the reward ``lam * I(p_f) - ||p_f - p_t||_2`` ranks, the best reachable one wins, goals already
measured from are skipped, and the episode stops when no candidate frontier remains, as for C3
(:mod:`.frontier`).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from boxmap.explore.episode import Decision, EpisodeState
from boxmap.explore.strategies.frontier import choose_frontier
from boxmap.geometry.pixel_boxes import box_cells
from boxmap.mapping.inputs import network_input
from boxmap.mapping.predictors import OraclePredictor
from boxmap.pathing import DEFAULT_MIN_FRONTIER, find_frontiers
from boxmap.world.grid import CROP_SIZE, FREE, UNKNOWN, crop_to_world


def completed_free(shape, pred, pose_rc, size: int = CROP_SIZE) -> np.ndarray:
    """``bool [H, W]``: cells inside the predicted room and door boxes of a crop prediction at ``pose_rc``."""
    free = np.zeros(shape, bool)
    for b in np.concatenate([crop_to_world(pred.room_boxes, pose_rc, size),
                             crop_to_world(pred.door_boxes, pose_rc, size)]):
        free[box_cells(b, shape)] = True
    return free


def completion_gain(grid: np.ndarray, pred_free: np.ndarray, frontiers, radius_px: float) -> np.ndarray:
    """``I(p_f)`` of each frontier (see the module docstring)."""
    gain_mask = ((grid == UNKNOWN) & pred_free).astype(np.uint8)
    out = np.zeros(len(frontiers))
    if not gain_mask.any() or not frontiers:
        return out
    _, lab = cv2.connectedComponents(gain_mask, connectivity=8)
    h, w = grid.shape
    rr, cc = np.mgrid[0:h, 0:w]
    for n, f in enumerate(frontiers):
        cells = f.cells
        near = set()
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                r = np.clip(cells[:, 0] + dr, 0, h - 1)
                c = np.clip(cells[:, 1] + dc, 0, w - 1)
                near.update(np.unique(lab[r, c]).tolist())
        near.discard(0)
        if not near:
            continue
        g = f.goal
        disk = (rr - g[0]) ** 2 + (cc - g[1]) ** 2 <= radius_px**2
        out[n] = float(np.count_nonzero(np.isin(lab, list(near)) & disk))
    return out


@dataclass
class FrontierNNStrategy:
    predictor: object = None
    """``predict(inputs, pose_rc) -> CropPrediction`` (:mod:`boxmap.mapping.predictors`) or ``"oracle"``."""
    lam: float = 0.2
    min_frontier: int = DEFAULT_MIN_FRONTIER
    sensor_radius_px: float = 64.0
    revisit_px: float = 2.0
    min_gain: float = 20.0
    """Frontiers whose completed-map gain (pixels) is below this are no candidates (0: every frontier)."""
    name: str = "frontier_nn"

    @property
    def uses_ground_truth(self) -> bool:
        """``predictor="oracle"``: ground-truth boxes as the completion (an upper bound), from the plan."""
        return isinstance(self.predictor, str)

    def see_ground_truth(self, world, true_pose=None) -> None:
        """The plan (and the true cell, ``true_pose()``), for the ground-truth completion only."""
        self._pred = OraclePredictor(world, true_pose=true_pose)

    def reset(self, spec, rng, start=None) -> None:
        if isinstance(self.predictor, str):
            self._pred = None  # handed over by see_ground_truth
        elif self.predictor is None:
            raise ValueError("frontier_nn needs a predictor (the completion model)")
        else:
            self._pred = self.predictor
        self._prev = np.zeros(spec.shape, np.uint8)
        self._free = np.zeros(spec.shape, bool)

    def completion(self, grid: np.ndarray) -> np.ndarray:
        """The completed map: the accumulated one, with predicted-free unknown cells FREE."""
        out = grid.copy()
        out[(grid == UNKNOWN) & self._free] = FREE
        return out

    def decide(self, state: EpisodeState) -> Decision:
        grid = state.map.grid
        pose = state.robot.cell
        x = network_input(self._prev, state.last_local, pose)
        pred = self._pred.predict(x, pose)
        self._free = completed_free(grid.shape, pred, pose)
        self._prev = grid.copy()
        info = {"kind": "frontier_nn", "inputs": x, "pred_rooms": np.asarray(pred.room_boxes).copy(),
                "pred_doors": np.asarray(pred.door_boxes).copy(), "completion": self.completion(grid)}
        frontiers = find_frontiers(grid, min_size=self.min_frontier)
        gain = completion_gain(grid, self._free, frontiers, self.sensor_radius_px)
        if self.min_gain > 0:
            keep = gain >= self.min_gain
            frontiers = [f for f, k in zip(frontiers, keep, strict=True) if k]
            gain = gain[keep]
        if not frontiers:
            return Decision(None, "done", info=info)
        dist = np.array([np.hypot(f.goal[0] - pose[0], f.goal[1] - pose[1]) for f in frontiers])
        rewards = self.lam * gain - dist
        d = choose_frontier(state, frontiers, rewards, self.revisit_px, info)
        if d.goal is not None:
            d.info["gain"] = float(gain[d.info["frontier"]])
        return d

