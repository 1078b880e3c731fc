"""Refine a crop prediction on what the robot has measured: doors from openings, rooms onto walls.

The network sees the map at a 16-pixel feature stride, so its box edges land a pixel or three off the
walls, and a door is only 6-7 px wide: it misses its ground truth at IoU 0.5 with a 2-px error. What has
been measured pins both down, so :func:`refine_prediction` does, in this order:

1. **door openings** (:func:`~boxmap.mapping.openings.door_openings`): runs of measured free pixels
   through a straight 1-3 px wall, closed by wall at both ends, seen through to free space on both
   sides. On a fully measured generated plan these are exactly its doors, to the pixel, and nothing else
   (tested);
2. **room edges** (:func:`~boxmap.mapping.snapping.snap_box`, shared with
   :class:`boxmap.mapping.topo.TopoGraph`): each edge moves by up to ``snap_px`` to where the cells just
   outside are wall and those just inside free along most of its length; an edge without such evidence
   stays where the network put it. A box with less than ``min_seen_free`` of it measured free goes (a
   room is one the robot has seen some of, as in the training labels: the network otherwise puts rooms
   in the unseen outside);
3. **rooms seen whole** (``whole_rooms``, :mod:`boxmap.mapping.whole_rooms`): with the openings shut, a
   component of measured free space ringed by measured cells is a room whose boxes are known exactly
   (its maximal rectangles: one, or two for an L); each replaces the network box overlapping it most (or
   joins as a new room), network boxes inside it go and the others are trimmed out of it (rooms do not
   overlap);
4. **a door has a room on each side** (``behind_doors``, :mod:`boxmap.mapping.behind_openings`): a box
   across an opening is cut at the wall; an opening with a box on one side only leads into a room the
   network missed: the measured free space behind it becomes a placeholder room (score 0.5);
5. **doors** (:func:`~boxmap.mapping.openings.snap_doors`): every opening with room boxes on its two
   sides is the door of that pair (score 1); a network door near an opening is that door; a network door
   with no opening near it is dropped (``keep_unmeasured=False``, the default: the measured openings are
   the doors), or kept where nothing near it has been measured (``keep_unmeasured=True``).

Measured maps are occupancy grids (:data:`~boxmap.world.grid.FREE`, ``OCCUPIED``, ``UNKNOWN``); crop
boxes are normalised ``(x0, y0, x1, y1)`` over the crop, pixel boxes continuous (pixel ``i`` covers
``[i, i + 1)``). This module holds the orchestration; each step lives in the module named above, and the
names of ``__all__`` are importable from here.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from boxmap.geometry.pixel_boxes import observed_fraction
from boxmap.mapping.behind_openings import rooms_behind_openings
from boxmap.mapping.openings import door_openings, shut_components, snap_doors
from boxmap.mapping.snapping import snap_box, snap_room_boxes
from boxmap.mapping.whole_rooms import closed_rooms, mend_walls, merge_closed_rooms, trim_out
from boxmap.model.postprocess import CropPrediction
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN

__all__ = [
    "measured_of_input",
    "shut_components",
    "rooms_behind_openings",
    "closed_rooms",
    "mend_walls",
    "merge_closed_rooms",
    "trim_out",
    "snap_box",
    "snap_room_boxes",
    "door_openings",
    "snap_doors",
    "refine_prediction",
]


def measured_of_input(inputs: np.ndarray) -> np.ndarray:
    """The measured occupancy ``uint8 [S, S]`` of a pre-training input ``[2, S, S]`` (channels free +1,
    occupied -1, unknown 0): the scan (channel 1) where it measured, the accumulated map (channel 0)
    elsewhere."""
    inputs = np.asarray(inputs)
    if inputs.ndim != 3 or inputs.shape[0] != 2:
        raise ValueError(f"inputs must be [2, S, S], got {inputs.shape}")
    ch = np.where(inputs[1] != 0, inputs[1], inputs[0])
    return np.where(ch > 0.5, FREE, np.where(ch < -0.5, OCCUPIED, UNKNOWN)).astype(np.uint8)


def _reindex_doors(index: np.ndarray, boxes: np.ndarray, pairs: np.ndarray, scores: np.ndarray):
    """The network's doors after the room rows moved (``index``: new row of each old one, -1 gone):
    those whose two rooms are still there, with the new rows."""
    if len(pairs) == 0:
        return boxes, pairs, scores
    pairs = index[pairs]
    ok = (pairs >= 0).all(axis=1)
    return boxes[ok], pairs[ok], scores[ok]


def refine_prediction(
    pred: CropPrediction,
    measured: np.ndarray,
    whole_rooms: bool = True,
    behind_doors: bool = True,
    min_seen_free: float = 0.05,
    mend: bool = True,
    **kw,
) -> CropPrediction:
    """``pred`` refined on the measured crop ``[S, S]`` (occupancy codes): steps 1-5 of the module
    docstring. Keywords go to :func:`snap_box` (``snap_px``, ``min_share``, ``min_side``, ``min_seen``) and
    :func:`snap_doors` (``max_door_shift``, ``door_side``, ``max_wall``, ``min_known``,
    ``keep_unmeasured``)."""
    measured = np.asarray(measured)
    if measured.ndim != 2 or measured.shape[0] != measured.shape[1]:
        raise ValueError(f"measured map must be a square [S, S] crop, got {measured.shape}")
    room_kw = {k: kw[k] for k in ("snap_px", "min_share", "min_side", "min_seen") if k in kw}
    door_kw = {
        k: kw[k]
        for k in ("max_door_shift", "door_side", "max_wall", "min_known", "keep_unmeasured")
        if k in kw
    }
    openings = door_openings(measured, door_kw.get("door_side", (3, 12)), door_kw.get("max_wall", 3))
    walls = openings[2]
    rooms = snap_room_boxes(pred.room_boxes, measured, **room_kw)
    room_scores = np.asarray(pred.room_scores, dtype=np.float32)
    net_doors = np.asarray(pred.door_boxes, dtype=np.float32).reshape(-1, 4)
    net_pairs = np.asarray(pred.door_rooms, dtype=np.int64).reshape(-1, 2)
    net_scores = np.asarray(pred.door_scores, dtype=np.float32).reshape(-1)
    if min_seen_free > 0 and len(rooms):  # a room is one the robot has seen some of (the labels' rule)
        seen = observed_fraction(rooms, measured == FREE) >= min_seen_free
        index = np.where(seen, np.cumsum(seen) - 1, -1)
        rooms, room_scores = rooms[seen], room_scores[seen]
        net_doors, net_pairs, net_scores = _reindex_doors(index, net_doors, net_pairs, net_scores)
    exact = np.zeros(len(rooms), bool)
    if whole_rooms:
        closed = closed_rooms(measured, walls, mend=mend) / measured.shape[0]
        rooms, room_scores, index, exact = merge_closed_rooms(rooms, room_scores, closed)
        net_doors, net_pairs, net_scores = _reindex_doors(index, net_doors, net_pairs, net_scores)
    if behind_doors:
        n = len(rooms)
        rooms, room_scores = rooms_behind_openings(rooms, room_scores, measured, openings)
        exact = np.concatenate([exact, np.zeros(len(rooms) - n, bool)])  # cut parts, placeholders
    doors, pairs, scores = snap_doors(rooms, net_doors, net_pairs, net_scores, measured, **door_kw,
                                      openings=openings)
    return replace(
        pred,
        room_boxes=rooms,
        room_scores=room_scores,
        room_exact=exact,
        door_boxes=doors,
        door_rooms=pairs,
        door_scores=scores,
    )
