"""Procedural RPLAN-like residential floorplans, deterministic by seed.

The generator works on the pixel lattice of the target resolution, so every wall and door edge falls on
a pixel boundary and the raster is exact. Steps:

1. A rectangular footprint whose area suits the room count, split recursively (a slicing floorplan) into
   leaves of 2-7 m a side (before walls);
2. with probability ``p_notch`` a corner leaf is dropped, giving an L-shaped outline;
3. some pairs of neighbouring leaves, one of whose sides lies within the other's, merge into one L- or
   T-shaped room (a multi-box: the two maximal rectangles of its shape, crossing each other);
4. interior walls of ``wall_px`` (1 or 2) pixels are cut between the remaining rooms;
5. doors (square, 0.8-1.0 m) are placed on the walls of a random spanning tree of the room-adjacency graph,
   plus each remaining adjacency with probability ``p_loop`` (occasional loops).

Every plan passes :meth:`Floorplan.validate`: no overlaps between rooms, doors on shared walls, every
room reachable.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from boxmap.errors import FloorplanError
from boxmap.world.floorplan import Box, Door, Floorplan, Room
from boxmap.world.grid import DEFAULT_RESOLUTION


@dataclass(frozen=True)
class GeneratorConfig:
    """Parameters of :func:`generate` (lengths in metres unless named ``_px``)."""

    n_rooms: int = 5
    resolution: float = DEFAULT_RESOLUTION
    max_extent: float = 16.8
    """Largest footprint side; the default fits a 128-px crop at 0.14 m/px with a 4-px margin."""
    min_room: float = 2.0
    max_room: float = 7.0
    room_area: tuple[float, float] = (9.0, 20.0)
    """Range of the mean leaf area that sizes the footprint, m^2."""
    p_multibox: float = 0.3
    """Chance that each room is an L/T-shaped multi-box (when a fitting neighbour exists)."""
    p_notch: float = 0.4
    p_loop: float = 0.15
    wall_px: tuple[int, ...] = (1, 2)
    door: tuple[float, float] = (0.8, 1.0)

    def __post_init__(self) -> None:
        if not 1 <= self.n_rooms <= 12:
            raise ValueError(f"n_rooms must be within 1..12 (RPLAN-like plans have 3-10), got {self.n_rooms}")
        if self.min_room >= self.max_room:
            raise ValueError("min_room must be smaller than max_room")


def generate(seed: int, n_rooms: int = 5, config: GeneratorConfig | None = None, **overrides) -> Floorplan:
    """One floorplan, the same for the same ``seed`` and parameters on any machine.

    Args:
        seed: the RNG seed.
        n_rooms: number of rooms (3-10 for RPLAN-like plans).
        config: the parameters (``n_rooms`` and ``overrides`` replace its fields).
    """
    cfg = config or GeneratorConfig()
    cfg = GeneratorConfig(**{**asdict(cfg), "n_rooms": n_rooms, **overrides})
    rng = np.random.default_rng(seed)
    for attempt in range(2000):
        plan = _try_generate(rng, cfg)
        if plan is not None:
            rooms, doors, wall = plan
            res = cfg.resolution
            meta = {
                "source": "generator",
                "seed": int(seed),
                "attempt": attempt,
                "wall_px": wall,
                "generator": asdict(cfg),
            }
            try:
                return Floorplan(
                    rooms=tuple(
                        Room(tuple(Box(*(v * res for v in b)) for b in boxes), cat) for boxes, cat in rooms
                    ),
                    doors=tuple(Door(Box(*(v * res for v in b)), rr) for b, rr in doors),
                    name=f"gen-{seed}-{n_rooms}",
                    meta=meta,
                )
            except FloorplanError:  # pragma: no cover - the construction is valid by design
                continue
    raise FloorplanError(f"could not generate a {n_rooms}-room plan with {cfg} (seed {seed})")


# --- internals: everything in integer pixels -------------------------------------------------------------
def _try_generate(rng: np.random.Generator, cfg: GeneratorConfig):
    """One attempt, the module docstring's steps in order: footprint and leaves, an optional notch, merged
    L/T rooms, walls, doors. ``(rooms, doors, wall_px)`` in pixels, or ``None`` when a step fails."""
    wall = int(rng.choice(cfg.wall_px))
    n = cfg.n_rooms
    n_merge = int(rng.binomial(n, cfg.p_multibox))
    n_notch = int(rng.random() < cfg.p_notch) if n >= 3 else 0
    footprint = _footprint(rng, cfg, wall, n + n_merge + n_notch)
    if footprint is None:
        return None
    w, h, leaves = footprint
    if n_notch:
        leaves = _drop_corner(rng, leaves, w, h)
        if leaves is None:
            return None
    groups, merges = _merge(rng, leaves, n_merge)
    if len(groups) != n:
        return None
    boxes = _cut_walls(leaves, merges, w, h, wall)
    s = _door_side(rng, cfg, wall)
    if s is None:
        return None
    room_of = {leaf: r for r, g in enumerate(groups) for leaf in g}
    best = _door_walls(leaves, boxes, room_of, s)
    edges = list(best)
    if len(groups) > 1 and not _connected(len(groups), edges):
        return None
    chosen = _random_spanning_tree(rng, len(groups), edges)
    chosen |= {e for e in edges if e not in chosen and rng.random() < cfg.p_loop}
    doors = _place_doors(rng, best, chosen, s, wall)
    rooms = [([tuple(boxes[leaf]) for leaf in g], "") for g in groups]
    return _name_rooms(rooms, cfg.resolution), doors, wall


def _footprint(rng, cfg: GeneratorConfig, wall: int, n_leaves: int):
    """A footprint ``w x h`` px whose area suits ``n_leaves``, split into leaves of the allowed sizes:
    ``(w, h, leaves)``, or ``None``."""
    res = cfg.resolution
    min_px = math.ceil(cfg.min_room / res) + wall
    max_px = math.floor(cfg.max_room / res)
    ext_px = math.floor(cfg.max_extent / res)
    area = n_leaves * rng.uniform(*cfg.room_area) / res**2
    aspect = rng.uniform(0.7, 1.45)
    w = int(round(min(math.sqrt(area * aspect), ext_px)))
    h = int(round(min(area / max(w, 1), ext_px)))
    if min(w, h) < min_px:
        return None
    leaves = _split(rng, [(0, 0, w, h)], n_leaves, min_px, max_px)
    if leaves is None or any(max(r[2] - r[0], r[3] - r[1]) > max_px for r in leaves):
        return None
    return w, h, leaves


def _drop_corner(rng, leaves, w: int, h: int):
    """The leaves without one random corner leaf whose removal keeps them connected (an L-shaped
    outline), or ``None`` when no corner can go."""
    corners = [i for i, r in enumerate(leaves) if (r[0] == 0 or r[2] == w) and (r[1] == 0 or r[3] == h)]
    rng.shuffle(corners)
    for i in corners:
        rest = leaves[:i] + leaves[i + 1 :]
        if _connected(len(rest), _touching(rest)):
            return rest
    return None


def _merge(rng, leaves, n_merge: int):
    """Up to ``n_merge`` random pairs of leaves merged into L/T rooms (b's touching side lies within a's):
    the rooms as groups of leaves, and the merges ``(a, b, side)``."""
    groups = [[i] for i in range(len(leaves))]
    owner = list(range(len(leaves)))
    pairs = [(a, b, side) for a, b, side in _containment_pairs(leaves)]
    order = rng.permutation(len(pairs))
    merged = 0
    merges: list[tuple[int, int, str]] = []
    for k in order:
        if merged == n_merge:
            break
        a, b, side = pairs[k]
        if len(groups[owner[a]]) > 1 or len(groups[owner[b]]) > 1:
            continue
        ga, gb = owner[a], owner[b]
        groups[ga] = groups[ga] + groups[gb]
        groups[gb] = []
        owner[b] = ga
        merges.append((a, b, side))
        merged += 1
    return [g for g in groups if g], merges


def _cut_walls(leaves, merges, w: int, h: int, wall: int) -> list[list[int]]:
    """The leaves' boxes with walls cut (right/bottom sides interior to the footprint shrunk by ``wall``),
    the second box of each L/T room extended across the wall and all of the first.

    An L/T room is the two maximal rectangles of its shape: a whole, and b extended across the wall and
    all of a (b's side lies strictly within a's, so that strip is free). Every edge of both then lies on a
    wall, and the pair is a function of the room's shape alone, not of how it was built (the readers'
    decomposition, :func:`boxmap.geometry.rectangles.decompose_region`, gives the same boxes).
    """
    boxes = [[x0, y0, x1 - wall if x1 < w else x1, y1 - wall if y1 < h else y1] for x0, y0, x1, y1 in leaves]
    for a, b, side in merges:
        bb, ba = boxes[b], boxes[a]
        if side == "right":  # b lies right of a
            bb[0] = ba[0]
        elif side == "left":
            bb[2] = ba[2]
        elif side == "below":
            bb[1] = ba[1]
        else:  # above
            bb[3] = ba[3]
    return boxes


def _door_side(rng, cfg: GeneratorConfig, wall: int) -> int | None:
    """A random door side in pixels within ``cfg.door`` that spans the wall symmetrically, or ``None``."""
    res = cfg.resolution
    door_px = [
        s for s in range(math.ceil(cfg.door[0] / res - 1e-9), math.floor(cfg.door[1] / res + 1e-9) + 1)
    ]
    door_px = [s for s in door_px if (s - wall) % 2 == 0 and s > wall]
    if not door_px:
        return None
    return int(rng.choice(door_px))


def _door_walls(leaves, boxes, room_of, s: int) -> dict[tuple[int, int], tuple[int, tuple]]:
    """Door candidates: for each pair of rooms, the facing leaf pair with the longest usable wall,
    ``(span, (axis, lo, hi, pos))``; walls shorter than the door ``s`` are left out."""
    best: dict[tuple[int, int], tuple[int, tuple]] = {}
    for i, j, axis, lo, hi, pos in _touching(leaves, with_segments=True):
        ri, rj = room_of[i], room_of[j]
        if ri == rj:
            continue
        # usable span along the wall: the overlap of the two shrunk boxes, 1 px clear of the corners
        bi, bj = boxes[i], boxes[j]
        if axis == "x":
            lo, hi = max(bi[1], bj[1]), min(bi[3], bj[3])
        else:
            lo, hi = max(bi[0], bj[0]), min(bi[2], bj[2])
        span = hi - lo - 2
        if span < s:
            continue
        key = (min(ri, rj), max(ri, rj))
        if key not in best or span > best[key][0]:
            best[key] = (span, (axis, lo + 1, hi - 1, pos))
    return best


def _place_doors(rng, best, chosen, s: int, wall: int):
    """Door squares of side ``s`` at random places along the chosen walls: ``[(box, (room_a, room_b))]``."""
    a = (s - wall) // 2
    doors = []
    for key in sorted(chosen):
        axis, lo, hi, pos = best[key][1]
        c0 = int(rng.integers(lo, hi - s + 1))
        # the wall occupies [pos - wall, pos) across it; the door square spans it with `a` px each side
        across = (pos - wall - a, pos + a)
        box = (across[0], c0, across[1], c0 + s) if axis == "x" else (c0, across[0], c0 + s, across[1])
        doors.append((box, key))
    return doors


def _split(rng, rects, target, min_px, max_px):
    """Split the largest-weighted rectangles until ``target``; too-long ones (> max_px) go first."""
    rects = list(rects)
    while len(rects) < target:
        sides = [max(r[2] - r[0], r[3] - r[1]) for r in rects]
        ok = [i for i, sd in enumerate(sides) if sd >= 2 * min_px]
        ok = [i for i in ok if sides[i] > max_px] or ok
        if not ok:
            return None
        weights = np.array([(rects[i][2] - rects[i][0]) * (rects[i][3] - rects[i][1]) for i in ok], float)
        i = ok[int(rng.choice(len(ok), p=weights / weights.sum()))]
        x0, y0, x1, y1 = rects.pop(i)
        wdt, hgt = x1 - x0, y1 - y0
        vertical = wdt >= 2 * min_px and (hgt < 2 * min_px or rng.random() < wdt / (wdt + hgt))
        if vertical:
            cut = int(rng.integers(x0 + min_px, x1 - min_px + 1))
            rects += [(x0, y0, cut, y1), (cut, y0, x1, y1)]
        else:
            cut = int(rng.integers(y0 + min_px, y1 - min_px + 1))
            rects += [(x0, y0, x1, cut), (x0, cut, x1, y1)]
    return rects


def _touching(rects, with_segments=False):
    """Pairs of rectangles sharing a side segment of positive length.

    With ``with_segments``: ``(i, j, axis, lo, hi, pos)`` where ``axis == "x"`` for a vertical shared
    side at column ``pos`` (i left of j), ``"y"`` for a horizontal one at row ``pos`` (i above j).
    """
    out = []
    for i, a in enumerate(rects):
        for j, b in enumerate(rects):
            if i == j:
                continue
            if a[2] == b[0]:
                lo, hi = max(a[1], b[1]), min(a[3], b[3])
                if hi > lo:
                    out.append((i, j, "x", lo, hi, a[2]) if with_segments else (min(i, j), max(i, j)))
            if a[3] == b[1]:
                lo, hi = max(a[0], b[0]), min(a[2], b[2])
                if hi > lo:
                    out.append((i, j, "y", lo, hi, a[3]) if with_segments else (min(i, j), max(i, j)))
    return out


def _containment_pairs(rects):
    """``(a, b, side)`` where b's side touching a lies strictly within a's; ``side`` is where b is."""
    out = []
    for i, j, axis, _lo, _hi, _ in _touching(rects, with_segments=True):
        a, b = rects[i], rects[j]
        # strictly shorter: two boxes sharing a whole side would just make a rectangle
        if axis == "x":
            if b[1] >= a[1] and b[3] <= a[3] and b[3] - b[1] < a[3] - a[1]:
                out.append((i, j, "right"))
            elif a[1] >= b[1] and a[3] <= b[3] and a[3] - a[1] < b[3] - b[1]:
                out.append((j, i, "left"))
        else:
            if b[0] >= a[0] and b[2] <= a[2] and b[2] - b[0] < a[2] - a[0]:
                out.append((i, j, "below"))
            elif a[0] >= b[0] and a[2] <= b[2] and a[2] - a[0] < b[2] - b[0]:
                out.append((j, i, "above"))
    return out


def _find(parent: list[int], x: int) -> int:
    """Union-find root of ``x`` with path halving."""
    while parent[x] != x:
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x


def _connected(n, edges) -> bool:
    parent = list(range(n))
    for a, b in edges:
        parent[_find(parent, a)] = _find(parent, b)
    return len({_find(parent, i) for i in range(n)}) == 1


def _random_spanning_tree(rng, n, edges) -> set[tuple[int, int]]:
    """Kruskal's algorithm on random weights: a uniformly shuffled spanning tree."""
    parent = list(range(n))
    tree = set()
    for k in rng.permutation(len(edges)):
        a, b = edges[k]
        ra, rb = _find(parent, a), _find(parent, b)
        if ra != rb:
            parent[ra] = rb
            tree.add(edges[k])
    return tree


def _name_rooms(rooms, res):
    """Plausible categories by size: the largest is the living room, the smallest ones bathrooms."""
    areas = [sum((b[2] - b[0]) * (b[3] - b[1]) for b in boxes) * res**2 for boxes, _ in rooms]
    order = np.argsort(areas)[::-1]
    names = [""] * len(rooms)
    names[order[0]] = "living"
    rest = [
        "kitchen",
        "bedroom",
        "bedroom",
        "study",
        "bedroom",
        "dining",
        "storage",
        "bedroom",
        "guest",
        "study",
    ]
    k = 0
    for idx in order[1:]:
        if areas[idx] < 7.0:
            names[idx] = "bathroom"
        else:
            names[idx] = rest[k % len(rest)]
            k += 1
    return [(boxes, names[i]) for i, (boxes, _) in enumerate(rooms)]
