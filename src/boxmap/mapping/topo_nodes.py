"""The nodes of Ĝ^topo: room boxes and door boxes in world pixels, with what the update keeps of them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class RoomBox:
    box: np.ndarray
    score: float = 1.0
    updated: int = 0
    """Index of the update that last predicted it."""
    exact: bool = False
    """Measured whole (:func:`boxmap.mapping.whole_rooms.closed_rooms`): kept until the map contradicts it."""
    measured: float = 0.0
    """Share of the box one scan showed free (the largest over the updates that placed it; 0 without the
    scan: :attr:`boxmap.mapping.topo.TopoGraph.keep_measured`)."""


@dataclass
class DoorBox:
    box: np.ndarray
    rooms: tuple[int, int]
    score: float = 1.0
    open: bool = True
    updated: int = 0
