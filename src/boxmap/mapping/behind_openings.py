"""A door has a room on each side: boxes across a measured opening are cut at its wall, and an opening with
a room box on one side only gets a placeholder room behind it (:func:`rooms_behind_openings`)."""

from __future__ import annotations

import numpy as np

from boxmap.mapping.openings import boxes_joined_by_door, points_across_door, shut_components


def rooms_behind_openings(
    rooms: np.ndarray,
    scores: np.ndarray,
    measured: np.ndarray,
    openings: tuple[np.ndarray, np.ndarray, np.ndarray],
    placeholder_score: float = 0.5,
    min_area: int = 20,
    min_side: float = 2.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Room boxes (normalised) completed by what the measured doors imply: a door has a room on each
    side.

    * One box on both sides of an opening (a box bleeding through a doorway) is cut at the wall: it
      keeps the side it has more of and the other side becomes a new box.
    * An opening with a room box on one side and none on the other leads to a room the network missed
      (typically one only seen through the door): a placeholder box, the bounding box of the measured
      free space behind the door (doors shut, :func:`~boxmap.mapping.openings.shut_components`), joins
      with ``placeholder_score``, so the graph strategies go and look.

    Existing rows keep their index (new boxes are appended). Returns ``(rooms, scores)``.
    """
    s = measured.shape[0]
    rb = [np.asarray(b, dtype=np.float64) * s for b in np.asarray(rooms).reshape(-1, 4)]
    sc = [float(v) for v in np.asarray(scores).reshape(-1)]
    boxes, axes, walls = openings
    labels = stats = None
    for box, axis, wall in zip(boxes, axes, walls, strict=True):
        p, q = points_across_door(box, axis)
        i, _ = boxes_joined_by_door(np.array(rb).reshape(-1, 4), p, q)
        if i >= 0:
            continue  # two rooms: snap_doors makes it their door
        inside = [k for k in range(len(rb)) if _inside(rb[k], p, 1.0) or _inside(rb[k], q, 1.0)]
        both = [k for k in inside if _inside(rb[k], p, 1.0) and _inside(rb[k], q, 1.0)]
        if both:  # a box across the doorway: cut it at the wall
            _cut_at_wall(rb, sc, both[0], axis, wall, min_side)
            continue
        if len(inside) != 1:
            continue
        # one side has a room; behind the other lies measured free space nobody predicted
        far = q if _inside(rb[inside[0]], p, 1.0) else p
        if labels is None:
            labels, stats = shut_components(measured, walls)
        behind = _free_box_at(labels, stats, far, s, min_area, min_side)
        if behind is not None:
            rb.append(behind)
            sc.append(float(placeholder_score))
    out = np.array(rb, dtype=np.float64).reshape(-1, 4) / s
    return out.astype(np.float32), np.asarray(sc, dtype=np.float32)


def _cut_at_wall(rb: list, sc: list, k: int, axis: int, wall, min_side: float) -> None:
    """Cut box ``rb[k]`` at the opening's ``wall``: it keeps its larger side, the other is appended (with
    its score) when both sides keep sides of ``min_side``."""
    lo_part, hi_part = rb[k].copy(), rb[k].copy()
    lo_part[axis + 2] = wall[axis]  # up to the wall (axis 0: x, 1: y)
    hi_part[axis] = wall[axis + 2]  # from behind it
    parts = [t for t in (lo_part, hi_part) if min(t[2] - t[0], t[3] - t[1]) >= min_side]
    if len(parts) == 2:
        big = int(np.argmax([(t[2] - t[0]) * (t[3] - t[1]) for t in parts]))
        rb[k] = parts[big]
        rb.append(parts[1 - big])
        sc.append(sc[k])


def _free_box_at(labels, stats, pt, s: int, min_area: int, min_side: float) -> np.ndarray | None:
    """The bounding box (px) of the shut free component at point ``pt`` of an ``[s, s]`` map, or None when
    there is none or it is smaller than ``min_area`` pixels or ``min_side`` across."""
    r, col = int(np.floor(pt[1])), int(np.floor(pt[0]))
    if not (0 <= r < s and 0 <= col < s) or labels[r, col] == 0:
        return None
    x, y, bw, bh, area = (int(v) for v in stats[labels[r, col]])
    if area < min_area or min(bw, bh) < min_side:
        return None
    return np.array([x, y, x + bw, y + bh], dtype=np.float64)


def _inside(box_px: np.ndarray, pt: np.ndarray, tol: float) -> bool:
    return bool(box_px[0] - tol <= pt[0] <= box_px[2] + tol and box_px[1] - tol <= pt[1] <= box_px[3] + tol)
