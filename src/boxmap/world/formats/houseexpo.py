"""HouseExpo JSON (TeaganLi/HouseExpo, the format PseudoSLAM loads): reader and writer.

A HouseExpo file has ``verts``: one closed polygon, in metres, outlining the free space (walls are
everything outside it; door openings are only narrowings of the outline), ``room_category``
``{type: [[x1, y1, x2, y2], ...]}`` room bounding boxes, ``bbox`` ``{"min", "max"}``, ``room_num`` and
``id``. There are no explicit rooms or doors.

Reader (:func:`read`):

1. rasterise the polygon at ``resolution`` (0.05 m/px): a pixel is free when its centre is inside;
2. segment rooms on the distance transform ``D`` of the free space (distance to the nearest wall):
   watershed of ``-D`` from its h-maxima (``h`` = 0.1 m) gives one region per "bulge", then adjacent
   regions are merged, most open pair first, while the opening between them is not a constriction:
   ``saddle / min(peak_a, peak_b) > merge_ratio`` (``saddle`` = the largest ``D`` on their common
   border, half the opening's width; ``peak`` = a region's largest ``D``, half its inscribed width), or the
   opening is wider than ``max_door`` (an open-plan junction, not a door), or one region is smaller than
   ``min_room_area``. What remains separated by narrow openings are the rooms;
3. each room's pixel region becomes a few overlapping boxes
   (:func:`~boxmap.geometry.rectangles.decompose_region`); the 1-pixel border between two touching rooms
   becomes a door mask, and each connected piece of it a square door box straddling the wall between the
   two rooms (:func:`~.openings.door_box`);
4. categories: a room takes the name (lower-cased) of the ``room_category`` box with the highest IoU
   with its region when that IoU is at least 0.5, else ``"room"``.

The ``room_category`` boxes are *not* used as segmentation seeds: in several files of the dataset they
are in a shifted frame or much larger than the rooms (e.g. ``3a977bda...``: a "Dining_Room"/"Office" box
spans the whole house), so seeding from them splits rooms wrongly; they only label. Non-rectilinear rooms
become staircase multi-boxes; ``meta["room_iou"]``/``meta["min_room_iou"]`` give the IoU of each room's
box union against its region and ``meta["conversion_error"]`` is ``1 - IoU`` of the plan's free space
against the polygon's, both at ``resolution``.

Writer (:func:`write`): the free space (union of room and door boxes) is traced exactly on the grid of
the boxes' own edge coordinates (no resampling error); holes (wall islands) are joined to the outline
by zero-width bridges so that the result is one polygon, as HouseExpo expects. ``room_category`` gets
each room's bounding box. Like the dataset, coordinates are shifted so that the outline's minimum is
``(0.1, 0.1)``; the shift is stored under ``"boxmap_offset"``, which the reader undoes.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from boxmap.errors import FormatError
from boxmap.geometry.rectangles import iou
from boxmap.world.floorplan import Floorplan
from boxmap.world.formats.common import load_json, numbers, parse_json, require
from boxmap.world.formats.labels import plan_from_labels

FORMAT_NAME = "houseexpo"
DEFAULT_RESOLUTION = 0.05
MAX_PIXELS = 4e7
"""Largest raster of the outline a reader makes (a bigger outline is refused, not rasterised)."""


# ------------------------------------------------------------------------------------------------------
# reader
# ------------------------------------------------------------------------------------------------------
def is_houseexpo(data) -> bool:
    return isinstance(data, dict) and "verts" in data


def read(
    path,
    resolution: float = DEFAULT_RESOLUTION,
    merge_ratio: float = 0.8,
    max_door: float = 1.6,
    min_room_area: float = 1.0,
    max_boxes: int = 8,
    min_box: float = 0.3,
) -> Floorplan:
    """Read a HouseExpo JSON file into a :class:`Floorplan` (see the module docstring)."""
    return from_dict(
        load_json(path),
        path,
        resolution=resolution,
        merge_ratio=merge_ratio,
        max_door=max_door,
        min_room_area=min_room_area,
        max_boxes=max_boxes,
        min_box=min_box,
    )


def loads(data: bytes | str, path="<bytes>", **kw) -> Floorplan:
    """:func:`read` of a file's contents (``path`` names it in messages; ``kw`` as for :func:`read`)."""
    return from_dict(parse_json(data, path), path, **kw)


def from_dict(
    data,
    path="<dict>",
    resolution: float = DEFAULT_RESOLUTION,
    merge_ratio: float = 0.8,
    max_door: float = 1.6,
    min_room_area: float = 1.0,
    max_boxes: int = 8,
    min_box: float = 0.3,
    max_pixels: float = MAX_PIXELS,
) -> Floorplan:
    """A :class:`Floorplan` from a parsed HouseExpo dictionary: parse and validate the outline and the
    category boxes, rasterise the free space, segment the rooms, then build (see the module docstring)."""
    verts, cat_boxes = _parse(data, path)
    res = float(resolution)
    free_mask, origin = _free_space(path, verts, res, max_pixels)
    regions = segment_rooms(
        free_mask, res, merge_ratio=merge_ratio, max_door=max_door, min_room_area=min_room_area
    )
    labels, door, n_rooms = _rooms_and_doors(regions)
    categories = _categories(labels, n_rooms, cat_boxes, free_mask, origin, res)
    name = data.get("id", Path(str(path)).stem)
    return plan_from_labels(
        path,
        labels,
        categories,
        door,
        res,
        origin,
        source=FORMAT_NAME,
        name=str(name),
        free_mask=free_mask,
        max_boxes=max_boxes,
        min_box=min_box,
        min_room_area=min_room_area,
        min_door=0.3,
        meta={"room_num": data.get("room_num")},
    )


def _parse(data, path):
    """The outline ``float [N, 2]`` and the ``(category, box)`` pairs, both in metres with
    ``boxmap_offset`` undone; :class:`FormatError` for a malformed dictionary."""
    if not isinstance(data, dict):
        raise FormatError(path, "top level must be a JSON object")
    raw = require(path, data, "verts", list)
    if len(raw) < 3:
        raise FormatError(path, f"'verts' needs at least 3 vertices, got {len(raw)}")
    verts = np.array([numbers(path, v, 2, f"vertex {k} of 'verts'") for k, v in enumerate(raw)])
    offset = np.zeros(2)
    if "boxmap_offset" in data:
        offset = np.array(numbers(path, data["boxmap_offset"], 2, "'boxmap_offset'"))
    verts = verts - offset
    cats = data.get("room_category", {}) or {}
    if not isinstance(cats, dict):
        raise FormatError(path, "'room_category' must be an object")
    cat_boxes = []
    for name, boxes in cats.items():
        if not isinstance(boxes, list):
            raise FormatError(path, f"'room_category'[{name!r}] must be a list of boxes")
        for b in boxes:
            x0, y0, x1, y1 = numbers(path, b, 4, f"a {name!r} box of 'room_category'")
            cat_boxes.append(
                (str(name).lower(), (x0 - offset[0], y0 - offset[1], x1 - offset[0], y1 - offset[1]))
            )
    return verts, cat_boxes


def _free_space(path, verts: np.ndarray, res: float, max_pixels: float = MAX_PIXELS):
    """The outline's free space ``bool [H, W]`` at ``res`` m/px (its largest 4-connected part) and the
    raster's origin; :class:`FormatError` when too large or empty."""
    # deferred: scikit-image is slow to import and only this reader needs it
    from skimage.draw import polygon as draw_polygon

    margin = 3 * res
    ox = float(np.floor((verts[:, 0].min() - margin) / res) * res)
    oy = float(np.floor((verts[:, 1].min() - margin) / res) * res)
    cols = int(np.ceil((verts[:, 0].max() + margin - ox) / res))
    rows = int(np.ceil((verts[:, 1].max() + margin - oy) / res))
    if rows * cols > max_pixels:
        raise FormatError(path, f"outline too large to rasterise at {res} m/px ({rows} x {cols} px)")
    # pixel (i, j) is free when its centre ((j + 0.5) res, (i + 0.5) res) is inside the polygon (even-odd
    # rule, so zero-width bridges cancel); cv2.fillPoly would also fill pixels the outline only touches
    free = np.zeros((rows, cols), dtype=np.uint8)
    rr, cc = draw_polygon((verts[:, 1] - oy) / res - 0.5, (verts[:, 0] - ox) / res - 0.5, free.shape)
    free[rr, cc] = 1
    # keep the largest 4-connected free component (slivers of the polygon thinner than a pixel break off)
    n, comp, stats, _ = cv2.connectedComponentsWithStats(free, connectivity=4)
    if n < 2:
        raise FormatError(path, "the 'verts' outline encloses no free space")
    big = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return comp == big, (ox, oy)


def _rooms_and_doors(regions: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Label image (``-1`` outside rooms), door mask and number of rooms: the border between touching rooms
    (one pixel, on the lower/right side) becomes door pixels."""
    ids = [int(i) for i in np.unique(regions) if i > 0]
    labels = np.full(regions.shape, -1, dtype=np.int64)
    for k, i in enumerate(ids):
        labels[regions == i] = k
    door = np.zeros(labels.shape, dtype=bool)
    for a, b, sl_b in (
        (labels[:, :-1], labels[:, 1:], (slice(None), slice(1, None))),
        (labels[:-1, :], labels[1:, :], (slice(1, None), slice(None))),
    ):
        touch = (a >= 0) & (b >= 0) & (a != b)
        door[sl_b] |= touch
    labels[door] = -1
    return labels, door, len(ids)


def _categories(labels, n_rooms, cat_boxes, free_mask, origin, res) -> list[str]:
    """Each room's category: the ``room_category`` box of highest IoU with its region if >= 0.5, else
    ``"room"``."""
    ox, oy = origin
    categories = []
    for k in range(n_rooms):
        m = labels == k
        best, best_iou = "room", 0.5
        for name, (x0, y0, x1, y1) in cat_boxes:
            bm = np.zeros_like(m)
            c0, c1 = int(round((x0 - ox) / res)), int(round((x1 - ox) / res))
            r0, r1 = int(round((y0 - oy) / res)), int(round((y1 - oy) / res))
            bm[max(r0, 0) : max(r1, 0), max(c0, 0) : max(c1, 0)] = True
            v = iou(m, bm & free_mask)
            if v > best_iou:
                best, best_iou = name, v
        categories.append(best)
    return categories


def segment_rooms(
    free: np.ndarray,
    resolution: float,
    merge_ratio: float = 0.8,
    max_door: float = 1.6,
    min_room_area: float = 1.0,
    h: float = 0.1,
) -> np.ndarray:
    """Room regions (``int``, 0 = not free, ``1..n``) of a free-space mask; see the module docstring."""
    # deferred: scikit-image is slow to import and only this reader needs it
    from skimage.morphology import h_maxima
    from skimage.segmentation import watershed

    free = np.asarray(free, dtype=bool)
    dist = cv2.distanceTransform(free.astype(np.uint8), cv2.DIST_L2, 5)
    peaks = h_maxima(dist, h / resolution) > 0
    n, markers = cv2.connectedComponents(peaks.astype(np.uint8), connectivity=8)
    regions = watershed(-dist, markers, mask=free).astype(np.int64)
    min_px = min_room_area / resolution**2
    while True:
        ids = [int(i) for i in np.unique(regions) if i > 0]
        if len(ids) < 2:
            return regions
        peak = {i: float(dist[regions == i].max()) for i in ids}
        area = {i: int((regions == i).sum()) for i in ids}
        saddle: dict[tuple[int, int], float] = {}
        for a, b, da, db in (
            (regions[:, :-1], regions[:, 1:], dist[:, :-1], dist[:, 1:]),
            (regions[:-1], regions[1:], dist[:-1], dist[1:]),
        ):
            m = (a > 0) & (b > 0) & (a != b)
            if not m.any():
                continue
            lo, hi = np.minimum(a[m], b[m]), np.maximum(a[m], b[m])
            s = np.minimum(da[m], db[m])
            for x, y, v in zip(lo.tolist(), hi.tolist(), s.tolist(), strict=True):
                if v > saddle.get((x, y), -1.0):
                    saddle[(x, y)] = v
        best = None
        for (a, b), s in saddle.items():
            score = s / max(min(peak[a], peak[b]), 1e-9)
            if 2 * s * resolution > max_door or min(area[a], area[b]) < min_px:
                score += 10.0
            if best is None or score > best[0]:
                best = (score, a, b)
        if best is None or best[0] <= merge_ratio:
            return regions
        _, a, b = best
        regions[regions == b] = a


# ------------------------------------------------------------------------------------------------------
# writer
# ------------------------------------------------------------------------------------------------------
def outline(plan: Floorplan) -> list[tuple[float, float]]:
    """The free space of ``plan`` (union of room and door boxes) as one polygon, in metres.

    Traced on the grid of the boxes' edge coordinates, so exact. Holes are joined to the outline by
    zero-width bridges. When the free space has several parts (it should not: doors connect rooms) the
    largest is returned.
    """
    boxes = [b for _, b in plan.boxes] + [d.box for d in plan.doors]
    xs = np.array(sorted({v for b in boxes for v in (b.x0, b.x1)}))
    ys = np.array(sorted({v for b in boxes for v in (b.y0, b.y1)}))
    cx, cy = (xs[:-1] + xs[1:]) / 2, (ys[:-1] + ys[1:]) / 2
    cell = np.zeros((len(cy), len(cx)), dtype=bool)
    for b in boxes:
        cell[np.ix_((cy > b.y0) & (cy < b.y1), (cx > b.x0) & (cx < b.x1))] = True
    loops = _trace_loops(cell)
    outers = [lp for lp in loops if _area(lp) > 0]
    holes = [lp for lp in loops if _area(lp) < 0]
    loops = _bridge_holes(cell, outers, holes)
    main = max(loops, key=_area)

    def coord(v, grid):  # lattice coordinate -> metres; half-integers are cell centres (bridges)
        k = int(np.floor(v))
        return float(grid[k]) if v == k else float((grid[k] + grid[k + 1]) / 2)

    return [(coord(j, xs), coord(i, ys)) for i, j in main]


def _trace_loops(cell: np.ndarray) -> list[list[tuple[int, int]]]:
    """Closed boundary loops of a cell mask on its corner lattice, vertices ``(i, j)`` (row, col).

    Each free cell's boundary sides are directed edges going clockwise on screen (y down) around the
    free cells: outlines come out with positive shoelace area, holes negative. At a vertex where two
    loops touch diagonally the tracer turns right, so diagonal neighbours stay separate.
    """
    h, w = cell.shape
    pad = np.pad(cell, 1)
    out: dict[tuple[int, int], list[tuple[int, int]]] = {}

    def add(a, b):
        out.setdefault(a, []).append(b)

    for i, j in zip(*np.nonzero(cell), strict=True):
        i, j = int(i), int(j)
        if not pad[i, j + 1]:  # top
            add((i, j), (i, j + 1))
        if not pad[i + 1, j + 2]:  # right
            add((i, j + 1), (i + 1, j + 1))
        if not pad[i + 2, j + 1]:  # bottom
            add((i + 1, j + 1), (i + 1, j))
        if not pad[i + 1, j]:  # left
            add((i + 1, j), (i, j))
    loops = []
    while out:
        start = next(iter(out))
        loop = [start]
        prev, cur = start, out[start].pop()
        if not out[start]:
            del out[start]
        while cur != start:
            cands = out[cur]
            if len(cands) == 1:
                nxt = cands.pop()
            else:  # a pinch vertex: turn right (clockwise on screen, towards the interior)
                d = (cur[0] - prev[0], cur[1] - prev[1])
                want = (cur[0] + d[1], cur[1] - d[0])
                nxt = want if want in cands else cands[0]
                cands.remove(nxt)
            if not cands:
                del out[cur]
            loop.append(cur)
            prev, cur = cur, nxt
        loops.append(_simplify(loop))
    return loops


def _simplify(loop: list[tuple[int, int]]) -> list[tuple[int, int]]:
    n = len(loop)
    out = []
    for k in range(n):
        a, b, c = loop[k - 1], loop[k], loop[(k + 1) % n]
        if (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]) != 0:
            out.append(b)
    return out


def _area(loop) -> float:
    """Shoelace area in (x, y) = (col, row) coordinates."""
    s = 0.0
    n = len(loop)
    for k in range(n):
        (i0, j0), (i1, j1) = loop[k], loop[(k + 1) % n]
        s += j0 * i1 - j1 * i0
    return s / 2


def _bridge_holes(cell, outers, holes):
    """Join each hole to the loop just above it with a zero-width vertical bridge through free cells."""
    loops = [list(lp) for lp in outers] + [list(lp) for lp in holes]
    alive = [True] * len(loops)
    order = sorted(range(len(outers), len(loops)), key=lambda k: -min(i for i, _ in loops[k]))
    for k in order:
        hole = loops[k]
        top = min(i for i, _ in hole)
        # a top edge of the hole: horizontal edge on row `top`; the cell above it is free
        m = next(q for q in range(len(hole)) if hole[q][0] == top and hole[(q + 1) % len(hole)][0] == top)
        (_, ja), (_, jb) = hole[m], hole[(m + 1) % len(hole)]
        col = min(ja, jb)  # the bridge runs up the middle of cell column `col`
        i = top - 1
        while i >= 0 and cell[i, col]:
            i -= 1
        stop = i + 1  # lattice row where the bridge meets a horizontal edge of another loop
        xb = col + 0.5
        target = None
        for t, lp in enumerate(loops):
            if t == k or not alive[t]:
                continue
            for q in range(len(lp)):
                a, b = lp[q], lp[(q + 1) % len(lp)]
                if a[0] == b[0] == stop and min(a[1], b[1]) < xb < max(a[1], b[1]):
                    target = (t, q)
                    break
            if target:
                break
        if target is None:  # cannot happen for a consistent cell mask; leave the hole out
            alive[k] = False
            continue
        t, q = target
        p_l, p_h = (stop, xb), (top, xb)
        rotated = hole[m + 1 :] + hole[: m + 1]
        lp = loops[t]
        loops[t] = lp[: q + 1] + [p_l, p_h] + rotated + [p_h, p_l] + lp[q + 1 :]
        alive[k] = False
    return [lp for t, lp in enumerate(loops) if alive[t] and t < len(outers)]


def to_dict(plan: Floorplan, margin: float | None = 0.1) -> dict:
    """HouseExpo dictionary of ``plan`` (see the module docstring)."""
    poly = outline(plan)
    pts = np.array(poly, dtype=np.float64)
    off = np.zeros(2) if margin is None else margin - pts.min(axis=0)
    pts = pts + off
    cats: dict[str, list[list[float]]] = {}
    for r in plan.rooms:
        bb = r.bbox
        key = "_".join(w.capitalize() for w in r.category.split("_")) or "Room"
        cats.setdefault(key, []).append([bb.x0 + off[0], bb.y0 + off[1], bb.x1 + off[0], bb.y1 + off[1]])
    return {
        "verts": pts.tolist(),
        "id": plan.name or "boxmap",
        "room_category": cats,
        "room_num": len(plan.rooms),
        "bbox": {"min": pts.min(axis=0).tolist(), "max": pts.max(axis=0).tolist()},
        "boxmap_offset": off.tolist(),
    }


def write(plan: Floorplan, path, margin: float | None = 0.1) -> Path:
    """Write ``plan`` as HouseExpo JSON (loadable by PseudoSLAM); returns the path."""
    path = Path(path)
    path.write_text(json.dumps(to_dict(plan, margin)) + "\n", encoding="utf-8")
    return path
