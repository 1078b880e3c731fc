"""The network's input at a robot cell: the one place it is built (exploration, training crops, rollouts).

``[2, S, S] float32`` centred on the robot: channel 0 is the map before this measurement (the rendering of
Ĝ^topo_{t-1} for BoxMap, the accumulated occupancy map for pre-training crops and the occupancy
baselines), channel 1 the scan's local map; free +1, occupied -1, unknown 0 (docs/design.md, "Conventions").
"""

from __future__ import annotations

import numpy as np

from boxmap.world.grid import CROP_SIZE, crop_centered, occupancy_to_channel


def input_channel(grid: np.ndarray, pose_rc, size: int = CROP_SIZE) -> np.ndarray:
    """One input channel ``[S, S]``: the occupancy ``grid`` cropped at ``pose_rc`` (unknown outside it)."""
    return occupancy_to_channel(crop_centered(grid, pose_rc, size))


def network_input(before: np.ndarray, local: np.ndarray, pose_rc, size: int = CROP_SIZE) -> np.ndarray:
    """``[2, S, S] float32`` from the world map before the measurement and the scan's world-frame local
    map."""
    channels = [input_channel(before, pose_rc, size), input_channel(local, pose_rc, size)]
    return np.stack(channels).astype(np.float32)
