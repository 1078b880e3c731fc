"""``graph.json`` of ``python -m boxmap.segment``: rooms with boxes in metres, doors, adjacency (the
label image is written by :func:`boxmap.world.formats.map_image.write_labels`, the overlay by
:mod:`.figure`).

Metres are BoxMap world coordinates (:mod:`boxmap.world.grid`): ``x = ox + column * resolution``,
``y = oy + row * resolution`` with ``(ox, oy)`` the map's origin (the image's top-left corner).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from boxmap.geometry.rectangles import decompose_region
from boxmap.segmentation.labels import boundaries
from boxmap.world.grid import GridSpec


def _metres(spec: GridSpec, box_px) -> list[float]:
    """A pixel box ``(x0, y0, x1, y1)`` of the input image in metres, rounded to the millimetre."""
    b = np.asarray(box_px, dtype=np.float64)
    corners = np.concatenate([spec.pixel_to_world(b[:2]), spec.pixel_to_world(b[2:])])
    return [round(float(v), 3) for v in corners]


def room_records(labels: np.ndarray, spec: GridSpec, max_boxes: int = 8) -> list[dict]:
    """One record per room: ``id``, ``area_m2``, ``bbox`` and ``boxes`` (its largest maximal rectangles,
    at most ``max_boxes``, :func:`boxmap.geometry.rectangles.decompose_region`) in metres."""
    out = []
    res = spec.resolution
    for k in range(1, int(labels.max(initial=0)) + 1):
        ii, jj = np.nonzero(labels == k)
        if len(ii) == 0:
            continue
        r0, r1, c0, c1 = ii.min(), ii.max() + 1, jj.min(), jj.max() + 1
        region = labels[r0:r1, c0:c1] == k
        boxes = decompose_region(region, max_boxes=max_boxes, coverage=0.9, min_side=1)
        out.append({
            "id": k,
            "area_m2": round(float(len(ii) * res * res), 3),
            "bbox": _metres(spec, np.array([c0, r0, c1, r1], float)),
            "boxes": [_metres(spec, np.array([c0 + b[1], r0 + b[0], c0 + b[3], r0 + b[2]], float))
                      for b in boxes],
        })
    return out


def door_records(doors_px: np.ndarray, labels: np.ndarray, spec: GridSpec) -> list[dict]:
    """Doors (pixel boxes of the input image) between two different rooms: ``box`` in metres and the
    ``rooms`` it joins (the labels found across its square, the most frequent two)."""
    out = []
    h, w = labels.shape
    for box in np.asarray(doors_px, dtype=np.float64).reshape(-1, 4):
        x0, y0, x1, y1 = box
        pad = max(x1 - x0, y1 - y0) / 2 + 2
        sl = (slice(int(max(y0 - pad, 0)), int(min(y1 + pad, h))),
              slice(int(max(x0 - pad, 0)), int(min(x1 + pad, w))))
        ids, counts = np.unique(labels[sl], return_counts=True)
        keep = ids > 0
        ids, counts = ids[keep], counts[keep]
        if len(ids) < 2:
            continue
        a, b = sorted(int(v) for v in ids[np.argsort(-counts)[:2]])
        out.append({"box": _metres(spec, box), "rooms": [a, b]})
    return out


def graph_record(labels: np.ndarray, doors_px: np.ndarray, spec: GridSpec, meta: dict) -> dict:
    """The ``graph.json`` content: ``meta``, ``rooms``, ``doors`` and ``adjacency`` (room pairs whose free
    space touches, with the length of the boundary in metres and whether a door joins them)."""
    doors = door_records(doors_px, labels, spec)
    with_door = {tuple(d["rooms"]) for d in doors}
    adjacency = [{"rooms": [a, b], "boundary_m": round(n * spec.resolution, 3), "door": (a, b) in with_door}
                 for (a, b), n in sorted(boundaries(labels).items())]
    return dict(meta, rooms=room_records(labels, spec), doors=doors, adjacency=adjacency)


def write_graph(record: dict, path) -> Path:
    path = Path(path)
    path.write_text(json.dumps(record, indent=1) + "\n")
    return path
