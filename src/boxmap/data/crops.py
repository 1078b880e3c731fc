"""Training samples: robot-centred 128 x 128 crops of a measurement, with ground truth in crop coordinates.

A sample (all tensors ``float32`` unless said otherwise)::

    input       [2, S, S]  channel 0: the map before this measurement (accumulated occupancy during
                            pre-training, the rendering of the model's previous graph when fine-tuning),
                            channel 1: this scan's local map; free +1, occupied -1, unknown 0
    tsdf        [S, S]     ground-truth TSDF of the plan, truncated at gamma_px and divided by it
    sdf         [S, S]     the untruncated signed distance in pixels (clipped at ±64), for gamma schedules
    room_boxes  [R, 4]     room boxes (x0, y0, x1, y1) normalised to [0, 1] over the crop, clipped to it
    room_ids    [R] int64  room index of each box (boxes of a multi-box room share it)
    door_boxes  [D, 4]     door boxes, normalised and clipped the same way
    door_rooms  [D, 2] int64  the two room indices of each door (values of room_ids)
    pose        [2] int64  robot cell (row, col) in the plan's grid
    plan_id     int        index of the plan in its source (seed or file order)

Boxes are kept when at least ``min_visible`` of their area (and 2 px of each side) lies inside the crop,
and, with ``min_observed`` (rooms) / ``min_observed_door`` (doors) > 0, when at least that share of their
pixels inside the crop is known in the input (either channel): a room nobody has seen any of cannot be
predicted from the input, so it is not a label (a room glimpsed through a door is). A door is kept only
when its two rooms are. With ``behind_doors``, a room that is not measured itself is still a label when a
door from a labelled room into it is: a measured doorway says a room lies behind it, and a robot that
stops measuring early needs the network to put one there (its extent is the ground truth, clipped to the
crop, as for every partly seen room).
"""

from __future__ import annotations

import numpy as np

from boxmap.geometry.conventions import GAMMA_PX
from boxmap.geometry.pixel_boxes import observed_fraction
from boxmap.mapping.inputs import input_channel
from boxmap.world.grid import CROP_SIZE, crop_boxes, crop_centered
from boxmap.world.raster import Raster, signed_distance

SDF_CLIP_PX = 64.0


class CropMaker:
    """Cuts samples out of one world; computes the plan's distance field once."""

    def __init__(
        self,
        world: Raster,
        gamma_px: float = GAMMA_PX,
        size: int = CROP_SIZE,
        min_visible: float = 0.3,
        min_observed: float = 0.0,
        min_observed_door: float = 0.0,
        behind_doors: bool = False,
    ):
        self.world = world
        self.gamma_px = float(gamma_px)
        self.size = int(size)
        self.min_visible = float(min_visible)
        self.min_observed = float(min_observed)
        self.min_observed_door = float(min_observed_door)
        self.behind_doors = bool(behind_doors)
        self.sdf = signed_distance(world.occupancy, SDF_CLIP_PX)

    def crop_boxes(self, boxes_px: np.ndarray, pose_rc) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-pixel world boxes -> (normalised clipped crop boxes, kept mask)."""
        return crop_boxes(boxes_px, pose_rc, self.size, self.min_visible)

    def _rooms_behind(self, rkeep: np.ndarray, dkeep: np.ndarray) -> np.ndarray:
        """Rooms reached through a kept door from a room that is a label by measurement."""
        labelled = set(self.world.room_box_room[rkeep].tolist())
        behind = [
            b if a in labelled else a
            for (a, b), keep in zip(self.world.door_rooms.tolist(), dkeep.tolist(), strict=True)
            if keep and (a in labelled) != (b in labelled)
        ]
        return np.asarray(behind, dtype=np.int64)

    def sample(
        self, prev_map: np.ndarray | None, scan_map: np.ndarray, pose_rc, plan_id: int = 0, ch0=None
    ) -> dict:
        """One sample from the map before the measurement and the measurement's world-frame local map.

        ``ch0``, when given, is channel 0 itself (``float [S, S]``, e.g. the rendering of the model's
        previous graph when fine-tuning) instead of the crop of ``prev_map``; what counts as observed for
        ``min_observed`` is then still ``prev_map`` (when given) and the scan, never the prediction.
        """
        s = self.size
        prev = input_channel(prev_map, pose_rc, s) if prev_map is not None else None
        if ch0 is None:
            ch0 = prev
        elif np.shape(ch0) != (s, s):
            raise ValueError(f"channel 0 must be [{s}, {s}], got {np.shape(ch0)}")
        ch1 = input_channel(scan_map, pose_rc, s)
        sdf = crop_centered(self.sdf, pose_rc, s, fill=-SDF_CLIP_PX)
        w = self.world
        rb, rkeep = self.crop_boxes(w.room_boxes, pose_rc)
        db, dkeep = self.crop_boxes(w.door_boxes, pose_rc)
        if self.min_observed > 0 or self.min_observed_door > 0:
            known = ((prev if prev is not None else ch0) != 0) | (ch1 != 0)  # measured, not predicted
            in_crop = rkeep.copy()
            if self.min_observed > 0:
                rkeep &= observed_fraction(rb, known) >= self.min_observed
            if self.min_observed_door > 0:
                dkeep &= observed_fraction(db, known) >= self.min_observed_door
            if self.behind_doors:
                rkeep |= in_crop & np.isin(w.room_box_room, self._rooms_behind(rkeep, dkeep))
        room_ids = w.room_box_room[rkeep]
        present = set(room_ids.tolist())
        dkeep &= np.array([a in present and b in present for a, b in w.door_rooms], dtype=bool).reshape(-1)
        return {
            "input": np.stack([ch0, ch1]).astype(np.float32),
            "tsdf": (np.clip(sdf, -self.gamma_px, self.gamma_px) / self.gamma_px).astype(np.float32),
            "sdf": sdf.astype(np.float32),
            "room_boxes": rb[rkeep],
            "room_ids": room_ids.astype(np.int64),
            "door_boxes": db[dkeep],
            "door_rooms": w.door_rooms[dkeep].astype(np.int64).reshape(-1, 2),
            "pose": np.asarray(pose_rc, dtype=np.int64),
            "plan_id": int(plan_id),
        }
