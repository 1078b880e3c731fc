"""What a graph strategy's decision records for the Fig. 4-like progression (:mod:`boxmap.explore.figures`):
the network's input and crop prediction, Ĝ^topo and Ĝ^nav after the update, and the rendering of Ĝ^topo."""

from __future__ import annotations

import numpy as np


def door_position(nav, box):
    """Ĝ^nav's position of the door nearest to room box ``box``, or None when it has none."""
    d = nav.nearest_door(box)
    return nav.pos.get(("door", d)) if d is not None else None


def decision_info(topo, inputs, pred, nav, visited, render: np.ndarray) -> dict:
    """The progression's record of one decision (``render``: ``topo`` rendered; the graph is copied, as it
    changes at every step)."""
    return {
        "kind": "topo",
        "inputs": inputs,
        "pred_rooms": np.asarray(pred.room_boxes, np.float32).copy(),
        "pred_doors": np.asarray(pred.door_boxes, np.float32).copy(),
        "rooms": {k: r.box.copy() for k, r in topo.rooms.items()},
        "doors": {k: (d.box.copy(), d.rooms, d.open) for k, d in topo.doors.items()},
        "groups": nav.groups,
        "visited": visited,
        "nav_pos": dict(nav.pos),
        "nav_edges": list(nav.graph.edges()),
        "render": render,
    }
