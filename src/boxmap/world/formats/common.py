"""Helpers shared by the raster-based readers: boxes from pixel regions, doors from openings, plan assembly.

Every raster-based reader (HouseExpo, RPLAN PNG, House-GAN++, R2V) ends in the same pipeline:

1. a *label image* (``int``, ``-1`` where no room is, ``0..n-1`` room indices) and a *door mask* (pixels,
   outside every room, that open the wall between two rooms) on a grid of known resolution and origin;
2. :func:`decompose_region` turns each room's pixel region into a few overlapping axis-aligned boxes
   (greedy maximal rectangles, see its docstring), measuring the error as the IoU of the union of the
   boxes against the region;
3. :func:`find_openings` finds, for each door pixel, the nearest room on either side of it across a wall
   (scanning left/right and up/down through at most ``max_gap`` non-room pixels), groups the pixels by
   the pair of rooms and into connected pieces: one opening per piece, with its centre, width and the
   wall's orientation;
4. :func:`door_box` snaps each opening to a square door box straddling the wall between a box of each
   room, so that it passes :meth:`Floorplan.validate`;
5. :func:`plan_from_labels` assembles the :class:`Floorplan`: rooms no chain of doors reaches from the
   largest connected group of rooms are dropped (listed in ``meta["dropped_rooms"]``) because the plan
   must be connected; ``meta["conversion_error"]`` is ``1 - IoU`` of the plan's rasterised free space
   against the source's free space on the same grid, ``meta["room_iou"]`` the per-room box-union IoU.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from boxmap.errors import FloorplanError, FormatError
from boxmap.world.floorplan import MAX_WALL, Box, Door, Floorplan, Room, shared_wall
from boxmap.world.grid import FREE, GridSpec
from boxmap.world.raster import rasterize

PixelBox = tuple[int, int, int, int]
"""``(r0, c0, r1, c1)``: rows ``r0..r1-1`` and columns ``c0..c1-1`` (half-open)."""


# ------------------------------------------------------------------------------------------------------
# file helpers
# ------------------------------------------------------------------------------------------------------
def load_json(path) -> object:
    """Parse a JSON file, turning every failure into :class:`FormatError`."""
    p = Path(path)
    if not p.is_file():
        raise FormatError(path, "no such file")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise FormatError(path, f"cannot read file: {e}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise FormatError(path, f"invalid JSON: {e}") from None


def require(path, data: dict, key: str, kind: type | tuple[type, ...], where: str = "") -> object:
    """``data[key]`` checked for presence and type, else :class:`FormatError`."""
    if not isinstance(data, dict) or key not in data:
        raise FormatError(path, f"missing key {key!r}{where}")
    val = data[key]
    if not isinstance(val, kind):
        raise FormatError(path, f"key {key!r}{where} has the wrong type ({type(val).__name__})")
    return val


def numbers(path, seq, n: int | None, what: str, limit: float = 1e6) -> list[float]:
    """A list of ``n`` finite numbers of magnitude at most ``limit`` (any length when ``n`` is None)."""
    if not isinstance(seq, (list, tuple)) or (n is not None and len(seq) != n):
        raise FormatError(path, f"{what} must be a list of {n} numbers, got {seq!r:.80}")
    out = []
    for v in seq:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise FormatError(path, f"{what} must hold finite numbers, got {seq!r:.80}")
        if abs(v) > limit:
            raise FormatError(path, f"{what} holds an implausible coordinate {v!r}")
        out.append(float(v))
    return out


def build_plan(path, rooms, doors=(), name: str = "", meta: dict | None = None) -> Floorplan:
    """Construct (and so validate) a :class:`Floorplan`, turning :class:`FloorplanError` into FormatError."""
    try:
        return Floorplan(tuple(rooms), tuple(doors), name, dict(meta or {}))
    except FloorplanError as e:
        raise FormatError(path, f"not a valid floorplan: {e}") from None


# ------------------------------------------------------------------------------------------------------
# boxes from a pixel region
# ------------------------------------------------------------------------------------------------------
def _maximal_rectangles(mask: np.ndarray, min_h: int, min_w: int):
    """Every maximal all-True rectangle of ``mask`` with at least ``min_h`` rows and ``min_w`` columns.

    Row-by-row histogram + stack algorithm, O(H * W): for each bottom row, each rectangle as wide as its
    height allows. Any all-True rectangle lies inside one of these, so size constraints can be applied
    to the candidates. Yields ``(area, (r0, c0, r1, c1))``.
    """
    h_, w_ = mask.shape
    heights = np.zeros(w_ + 1, dtype=np.int64)
    for r in range(h_):
        heights[:w_] = np.where(mask[r], heights[:w_] + 1, 0)
        if heights.max() < min_h:
            continue
        hs = heights.tolist()
        stack: list[tuple[int, int]] = []
        for c, h in enumerate(hs):
            start = c
            while stack and stack[-1][1] >= h:
                s, sh = stack.pop()
                if sh >= min_h and c - s >= min_w:
                    yield sh * (c - s), (r - sh + 1, s, r + 1, c)
                start = s
            stack.append((start, h))


def _largest_rectangle(mask: np.ndarray, min_h: int, min_w: int) -> PixelBox | None:
    """Largest-area all-True rectangle of ``mask`` with sides of at least ``min_h`` x ``min_w`` pixels."""
    best_area, best = 0, None
    for area, rect in _maximal_rectangles(mask, min_h, min_w):
        if area > best_area:
            best_area, best = area, rect
    return best


def _summed(mask: np.ndarray) -> np.ndarray:
    out = np.zeros((mask.shape[0] + 1, mask.shape[1] + 1), dtype=np.int64)
    out[1:, 1:] = mask.astype(np.int64).cumsum(0).cumsum(1)
    return out


def _rect_sum(integral: np.ndarray, r0: int, c0: int, r1: int, c1: int) -> int:
    return int(integral[r1, c1] - integral[r0, c1] - integral[r1, c0] + integral[r0, c0])


def _extend_maximal(box: PixelBox, integral: np.ndarray) -> PixelBox:
    """Grow ``box`` one row/column at a time while it stays inside the region (summed-area table)."""
    rows, cols = integral.shape[0] - 1, integral.shape[1] - 1

    def full(r0, c0, r1, c1):
        s = integral[r1, c1] - integral[r0, c1] - integral[r1, c0] + integral[r0, c0]
        return s == (r1 - r0) * (c1 - c0)

    r0, c0, r1, c1 = box
    changed = True
    while changed:
        changed = False
        while r0 > 0 and full(r0 - 1, c0, r0, c1):
            r0 -= 1
            changed = True
        while r1 < rows and full(r1, c0, r1 + 1, c1):
            r1 += 1
            changed = True
        while c0 > 0 and full(r0, c0 - 1, r1, c0):
            c0 -= 1
            changed = True
        while c1 < cols and full(r0, c1, r1, c1 + 1):
            c1 += 1
            changed = True
    return (r0, c0, r1, c1)


def _overlap(a: PixelBox, b: PixelBox) -> bool:
    return min(a[2], b[2]) > max(a[0], b[0]) and min(a[3], b[3]) > max(a[1], b[1])


def decompose_region(
    mask: np.ndarray, max_boxes: int = 8, coverage: float = 0.98, min_side: int = 3
) -> list[PixelBox]:
    """A few overlapping axis-aligned boxes whose union approximates a binary region from inside.

    Greedy maximal rectangles: repeatedly take the largest rectangle of still-uncovered region pixels
    whose sides are at least ``min_side`` pixels (narrower slivers are never taken), grow it to be
    maximal inside the whole region (so consecutive boxes overlap), until ``coverage`` of the region is
    covered, ``max_boxes`` boxes are taken, or no rectangle of the minimum size is left. A room's boxes
    must form one overlapping group: groups of boxes that do not overlap the first box's group (parts of
    the region joined through a gap narrower than themselves) get a bridge box, the largest rectangle of
    the region overlapping both (beyond ``max_boxes``); groups that no bridge reaches are dropped.
    Boxes lie inside the region, so the IoU of their union with the region is the fraction covered
    (:func:`boxes_iou`). Rectilinear regions are covered exactly with few boxes;
    slanted walls become staircases and leave the corners uncovered.

    Args:
        mask: ``bool [H, W]`` region (need not be connected; only the part reached from the first box
            is kept).
        max_boxes: cap on the number of boxes.
        coverage: stop once this fraction of the region is covered.
        min_side: minimum box side, pixels.

    Returns:
        ``(r0, c0, r1, c1)`` half-open pixel boxes in ``mask``'s frame; empty when no box fits.
    """
    mask = np.asarray(mask, dtype=bool)
    total = int(mask.sum())
    if total == 0:
        return []
    rr, cc = np.nonzero(mask)
    R0, C0, R1, C1 = rr.min(), cc.min(), rr.max() + 1, cc.max() + 1
    sub = mask[R0:R1, C0:C1]
    integral = np.zeros((sub.shape[0] + 1, sub.shape[1] + 1), dtype=np.int64)
    integral[1:, 1:] = sub.astype(np.int64).cumsum(0).cumsum(1)
    uncovered = sub.copy()
    boxes: list[PixelBox] = []
    covered = 0
    while len(boxes) < max_boxes and covered < coverage * total:
        rect = _largest_rectangle(uncovered, min_side, min_side)
        if rect is None:
            break
        rect = _extend_maximal(rect, integral)
        r0, c0, r1, c1 = rect
        covered += int(uncovered[r0:r1, c0:c1].sum())
        uncovered[r0:r1, c0:c1] = False
        boxes.append(rect)
    boxes = _connect(sub, boxes, min_side)
    return [(b[0] + R0, b[1] + C0, b[2] + R0, b[3] + C0) for b in boxes]


def _groups(boxes: Sequence[PixelBox]) -> list[list[int]]:
    """Indices of ``boxes`` grouped by chains of overlaps, the group of box 0 first."""
    left, out = set(range(len(boxes))), []
    while left:
        seed = min(left)
        group, stack = {seed}, [seed]
        while stack:
            p = stack.pop()
            for q in list(left - group):
                if _overlap(boxes[p], boxes[q]):
                    group.add(q)
                    stack.append(q)
        left -= group
        out.append(sorted(group))
    return out


def _connect(region: np.ndarray, boxes: list[PixelBox], min_side: int) -> list[PixelBox]:
    """Make the boxes one overlapping group: add bridge boxes, drop what cannot be bridged.

    Boxes can end up apart when the region joins two parts through an opening narrower than the parts
    (a wide gap in a wall). A bridge is the largest maximal rectangle of the region that overlaps a box
    of the first group and a box of another; groups no bridge reaches are dropped.
    """
    boxes = list(boxes)
    if not boxes:
        return []
    for _ in range(len(boxes)):
        groups = _groups(boxes)
        if len(groups) < 2:
            break
        sums = []
        for g in groups:
            m = np.zeros(region.shape, dtype=bool)
            for k in g:
                r0, c0, r1, c1 = boxes[k]
                m[r0:r1, c0:c1] = True
            sums.append(_summed(m))
        best_area, best = 0, None
        for area, rect in _maximal_rectangles(region, min_side, min_side):
            if area <= best_area or _rect_sum(sums[0], *rect) == 0:
                continue
            if any(_rect_sum(sm, *rect) > 0 for sm in sums[1:]):
                best_area, best = area, rect
        if best is None:
            break
        boxes.append(best)  # maximal already: extending it cannot reach further
    main = _groups(boxes)[0]
    return [boxes[k] for k in main]


def boxes_mask(shape: tuple[int, int], boxes: Sequence[PixelBox]) -> np.ndarray:
    out = np.zeros(shape, dtype=bool)
    for r0, c0, r1, c1 in boxes:
        out[r0:r1, c0:c1] = True
    return out


def iou(a: np.ndarray, b: np.ndarray) -> float:
    union = int(np.logical_or(a, b).sum())
    return float(np.logical_and(a, b).sum()) / union if union else 1.0


def boxes_iou(mask: np.ndarray, boxes: Sequence[PixelBox]) -> float:
    """IoU of the union of ``boxes`` against the region ``mask``."""
    return iou(np.asarray(mask, dtype=bool), boxes_mask(mask.shape, boxes))


# ------------------------------------------------------------------------------------------------------
# doors
# ------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Opening:
    """An opening between rooms ``a`` and ``b`` found in a raster.

    Attributes:
        rooms: ``(a, b)`` with ``a < b``.
        center: ``(x, y)`` in metres.
        width: extent along the wall, metres.
        axis: ``"x"`` when the rooms lie left/right of a vertical wall, ``"y"`` when above/below.
    """
    rooms: tuple[int, int]
    center: tuple[float, float]
    width: float
    axis: str


def find_openings(
    labels: np.ndarray,
    door_mask: np.ndarray,
    resolution: float,
    origin: tuple[float, float] = (0.0, 0.0),
    max_gap: float = MAX_WALL,
    min_width: float = 0.0,
) -> list[Opening]:
    """Openings between two rooms through the pixels of ``door_mask`` (see the module docstring).

    A door pixel joins rooms ``a`` and ``b`` across x when the nearest room pixel to its left (within
    ``max_gap`` metres) belongs to one and the nearest to its right to the other; likewise across y. When
    both apply, the axis with the thinner wall wins. Pixels are grouped by room pair, then into
    8-connected pieces; each piece is an opening whose width is its extent along the wall.
    """
    labels = np.asarray(labels)
    door = np.asarray(door_mask, dtype=bool) & (labels < 0)
    h, w = labels.shape
    kmax = max(1, int(math.ceil(max_gap / resolution)) + 1)
    padded = np.pad(labels, kmax, constant_values=-1)

    def nearest(dr: int, dc: int):
        lab = np.full((h, w), -1, dtype=np.int64)
        dist = np.full((h, w), np.inf)
        for k in range(1, kmax + 1):
            sh = padded[kmax + dr * k : kmax + dr * k + h, kmax + dc * k : kmax + dc * k + w]
            new = door & (lab < 0) & (sh >= 0)
            lab[new] = sh[new]
            dist[new] = k
        return lab, dist

    best_pair = np.full((h, w, 2), -1, dtype=np.int64)
    best_axis = np.zeros((h, w), dtype=np.int8)  # 1 = x, 2 = y
    best_gap = np.full((h, w), np.inf)
    for axis_code, (d0, d1) in ((1, ((0, -1), (0, 1))), (2, ((-1, 0), (1, 0)))):
        la, da = nearest(*d0)
        lb, db = nearest(*d1)
        ok = door & (la >= 0) & (lb >= 0) & (la != lb)
        gap = np.where(ok, da + db, np.inf)
        better = ok & (gap < best_gap)
        best_gap[better] = gap[better]
        best_axis[better] = axis_code
        best_pair[better, 0] = np.minimum(la, lb)[better]
        best_pair[better, 1] = np.maximum(la, lb)[better]

    out: list[Opening] = []
    assigned = best_axis > 0
    if not assigned.any():
        return out
    pairs = {tuple(p) for p in best_pair[assigned].tolist()}
    for a, b in sorted(pairs):
        m = assigned & (best_pair[..., 0] == a) & (best_pair[..., 1] == b)
        n, comp = cv2.connectedComponents(m.astype(np.uint8), connectivity=8)
        for k in range(1, n):
            rr, cc = np.nonzero(comp == k)
            axes = best_axis[rr, cc]
            axis = "x" if (axes == 1).sum() >= (axes == 2).sum() else "y"
            extent = (rr.max() - rr.min() + 1) if axis == "x" else (cc.max() - cc.min() + 1)
            width = float(extent) * resolution
            if width < min_width:
                continue
            cx = origin[0] + (float(cc.mean()) + 0.5) * resolution
            cy = origin[1] + (float(rr.mean()) + 0.5) * resolution
            out.append(Opening((int(a), int(b)), (cx, cy), width, axis))
    return out


def door_box(
    room_a: Room,
    room_b: Room,
    center: tuple[float, float],
    width: float,
    axis: str | None = None,
    max_offset: float = 1.5,
    min_side: float = 0.3,
    max_wall: float = MAX_WALL,
) -> Box | None:
    """A square door box for an opening at ``center``, snapped to straddle the wall shared by the rooms.

    Among the pairs of facing boxes (one of each room, :func:`shared_wall`, wall orientation ``axis`` when
    given) the door goes to the pair whose snapped door lies nearest ``center``: centred across the wall
    (half in each room), along it at ``center`` clamped so that the door lies within the overlap of the
    two facing edges. Its side is ``width``, reduced to fit that overlap and so that it does not reach
    past the far side of either facing box, and at least the wall's thickness (so that it spans the gap)
    and ``min_side``. ``None`` when no pair of boxes admits a door within ``max_offset`` metres of
    ``center``.
    """
    best, best_d = None, math.inf
    for a in room_a.boxes:
        for b in room_b.boxes:
            wall = shared_wall(a, b, max_wall)
            if wall is None:
                continue
            ax, w0, w1, s0, s1 = wall
            if axis is not None and ax != axis:
                continue
            if ax == "x":
                low, high = (a, b) if a.x1 <= b.x0 + 1e-9 else (b, a)
                far_lo, far_hi, c_across, c_along = low.x0, high.x1, center[0], center[1]
            else:
                low, high = (a, b) if a.y1 <= b.y0 + 1e-9 else (b, a)
                far_lo, far_hi, c_across, c_along = low.y0, high.y1, center[1], center[0]
            mid = (w0 + w1) / 2
            side = min(width, s1 - s0, 2 * (mid - far_lo), 2 * (far_hi - mid))
            if side < max(min_side, (w1 - w0) + 1e-3):
                continue
            along = min(max(c_along, s0 + side / 2), s1 - side / 2)
            d = math.hypot(mid - c_across, along - c_along)
            if d < best_d:
                lo, hi = mid - side / 2, mid + side / 2
                al, ah = along - side / 2, along + side / 2
                best_d = d
                best = Box(lo, al, hi, ah) if ax == "x" else Box(al, lo, ah, hi)
    return best if best_d <= max_offset else None


# ------------------------------------------------------------------------------------------------------
# assembling a plan from a label image
# ------------------------------------------------------------------------------------------------------
def plan_from_labels(
    path,
    labels: np.ndarray,
    categories: Sequence[str],
    door_mask: np.ndarray,
    resolution: float,
    origin: tuple[float, float] = (0.0, 0.0),
    *,
    source: str,
    name: str = "",
    free_mask: np.ndarray | None = None,
    openings: Sequence[Opening] | None = None,
    max_boxes: int = 8,
    coverage: float = 0.98,
    min_box: float = 0.3,
    min_room_area: float = 0.5,
    min_door: float = 0.3,
    max_door: float | None = None,
    max_gap: float = MAX_WALL,
    meta: dict | None = None,
) -> Floorplan:
    """Rooms, doors and provenance from a label image (see the module docstring).

    Args:
        path: the source file, for messages and ``meta["path"]``.
        labels: ``int [H, W]``, ``-1`` outside rooms, else an index into ``categories``.
        categories: category of each label.
        door_mask: ``bool [H, W]`` door pixels (only those outside rooms count).
        resolution, origin: the grid frame of ``labels`` (metres per pixel, world position of pixel
            (0, 0)'s corner).
        source: format name for ``meta["source"]``.
        free_mask: the source's free space for ``meta["conversion_error"]`` (default: rooms and doors).
        openings: precomputed openings (default :func:`find_openings` on ``labels`` and ``door_mask``).
        max_boxes, coverage, min_box: :func:`decompose_region` parameters (``min_box`` in metres).
        min_room_area: rooms smaller than this (m²) are dropped.
        min_door: openings narrower than this (metres) are ignored.
        max_door: cap on a door's side (metres), ``None`` for no cap.
        max_gap: widest wall a door may cross (metres).
        meta: extra provenance merged into the plan's ``meta``.
    """
    labels = np.asarray(labels)
    door_mask = np.asarray(door_mask, dtype=bool)
    ox, oy = origin
    min_side = max(1, int(round(min_box / resolution)))
    dropped: list[dict] = []
    rooms: list[Room] = []
    room_iou: list[float] = []
    label_of: list[int] = []
    for k, cat in enumerate(categories):
        m = labels == k
        area = float(m.sum()) * resolution**2
        if area < min_room_area:
            if area > 0:
                dropped.append({"category": cat, "area": round(area, 3), "reason": "too small"})
            continue
        pboxes = decompose_region(m, max_boxes=max_boxes, coverage=coverage, min_side=min_side)
        if not pboxes:
            dropped.append({"category": cat, "area": round(area, 3), "reason": "too narrow for a box"})
            continue
        boxes = tuple(
            Box(ox + c0 * resolution, oy + r0 * resolution, ox + c1 * resolution, oy + r1 * resolution)
            for r0, c0, r1, c1 in pboxes
        )
        rooms.append(Room(boxes, str(cat)))
        room_iou.append(boxes_iou(m, pboxes))
        label_of.append(k)
    if not rooms:
        raise FormatError(path, "no room could be recovered")
    index = {lab: i for i, lab in enumerate(label_of)}

    if openings is None:
        openings = find_openings(labels, door_mask, resolution, origin, max_gap=max_gap, min_width=min_door)
    doors: list[Door] = []
    unplaced = 0
    for op in openings:
        a, b = op.rooms
        if a not in index or b not in index or op.width < min_door:
            unplaced += 1
            continue
        ia, ib = index[a], index[b]
        width = op.width if max_door is None else min(op.width, max_door)
        box = door_box(rooms[ia], rooms[ib], op.center, width, op.axis, max_wall=max_gap)
        if box is None:
            box = door_box(rooms[ia], rooms[ib], op.center, width, None, max_wall=max_gap)
        if box is None or any(d.rooms == (min(ia, ib), max(ia, ib)) and d.box.overlaps(box) for d in doors):
            unplaced += 1
            continue
        doors.append(Door(box, (ia, ib)))

    rooms, doors, room_iou, lost = _keep_connected(rooms, doors, room_iou)
    dropped.extend(lost)
    plan = build_plan(path, rooms, doors, name)

    # conversion error: rasterise the plan on the source grid

    spec = GridSpec(labels.shape, resolution, origin)
    plan_free = rasterize(plan, spec).occupancy == FREE
    src_free = (labels >= 0) | door_mask if free_mask is None else np.asarray(free_mask, dtype=bool)
    info = {
        "source": source,
        "path": str(path),
        "resolution": resolution,
        "conversion_error": round(1.0 - iou(plan_free, src_free), 6),
        "room_iou": [round(v, 6) for v in room_iou],
        "min_room_iou": round(min(room_iou), 6),
        "dropped_rooms": dropped,
        "unplaced_openings": unplaced,
    }
    info.update(meta or {})
    plan.meta.update(info)
    return plan


def _keep_connected(rooms, doors, room_iou):
    """The group of rooms, connected by doors, with the largest total area; the others as dropped notes."""
    n = len(rooms)
    parent = list(range(n))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for d in doors:
        parent[find(d.rooms[0])] = find(d.rooms[1])
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    best = max(groups.values(), key=lambda g: (sum(rooms[i].area for i in g), -g[0]))
    keep = sorted(best)
    if len(keep) == n:
        return rooms, doors, room_iou, []
    new = {old: k for k, old in enumerate(keep)}
    lost = [
        {"category": rooms[i].category, "area": round(rooms[i].area, 3), "reason": "unreachable"}
        for i in range(n)
        if i not in new
    ]
    kept_doors = [Door(d.box, (new[d.rooms[0]], new[d.rooms[1]])) for d in doors if d.rooms[0] in new]
    return [rooms[i] for i in keep], kept_doors, [room_iou[i] for i in keep], lost
