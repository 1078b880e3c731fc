"""Synthetic office buildings: rows of offices on both sides of corridors, deterministic by seed.

The generator of :mod:`boxmap.world.generate` makes homes of up to 12 rooms within 16.8 m; offices have
30-150 rooms over 100-200 m. :func:`office_plan` lays ``n_corridors`` parallel corridors (each a room), joined
at their west ends by a hall, with offices of random widths along both sides of every corridor, each with
one door onto its corridor. Everything lies on the pixel lattice of ``resolution``, so the raster is exact.
It is the large test world of the exploration (its tests and ``python -m boxmap.bench explore``).
"""

from __future__ import annotations

import numpy as np

from boxmap.world.floorplan import Box, Door, Floorplan, Room
from boxmap.world.grid import DEFAULT_RESOLUTION


def _offices_along(rng, length_px: int, min_px: int, max_px: int) -> list[tuple[int, int]]:
    """``[(start, end)]`` pixel spans of offices filling ``length_px`` (widths in ``[min_px, max_px]``)."""
    spans, x = [], 0
    while length_px - x >= min_px:
        w = int(rng.integers(min_px, max_px + 1))
        if length_px - x - w < min_px:  # the last office takes the rest
            w = length_px - x
        spans.append((x, x + w))
        x += w
    return spans


def office_plan(seed: int = 0, n_rooms: int = 40, resolution: float = DEFAULT_RESOLUTION,
                corridor: float = 1.96, depth: float = 4.2, width: tuple[float, float] = (2.8, 5.6),
                wall_px: int = 1, door: float = 0.84) -> Floorplan:
    """An office of about ``n_rooms`` rooms (offices, corridors and the hall; lengths in metres).

    Corridors run along x; each holds offices of depth ``depth`` on both sides; a hall along the west side
    joins them. The corridor length is chosen so the room count comes close to ``n_rooms``.
    """
    rng = np.random.default_rng(seed)
    px = lambda m: max(int(round(m / resolution)), 1)  # noqa: E731
    cw, dp, w0, w1, s, dw = px(corridor), px(depth), px(width[0]), px(width[1]), wall_px, px(door)
    dw += (dw - s) % 2  # the door straddles the wall by whole pixels on both sides
    cw += (cw - dw) % 2  # and the hall's door is centred on its corridor
    n_corr = max(1, int(round(np.sqrt(n_rooms / 12))))
    per_side = max(1, int(round((n_rooms - 1 - n_corr) / (2 * n_corr))))
    length = int(per_side * (w0 + w1) / 2 + (per_side - 1) * s)
    band = dp + s + cw + s + dp  # offices, wall, corridor, wall, offices
    hall_w = cw
    rooms: list[Room] = []
    doors: list[Door] = []
    box = lambda u0, v0, u1, v1: Box(u0 * resolution, v0 * resolution, u1 * resolution, v1 * resolution)  # noqa: E731
    total_h = n_corr * band + (n_corr - 1) * s
    rooms.append(Room((box(0, 0, hall_w, total_h),), "hall"))
    x0 = hall_w + s
    for k in range(n_corr):
        y = k * (band + s)
        cy0, cy1 = y + dp + s, y + dp + s + cw
        ci = len(rooms)
        rooms.append(Room((box(x0, cy0, x0 + length, cy1),), "corridor"))
        doors.append(Door(box(x0 - s - (dw - s) // 2, cy0 + (cw - dw) // 2,
                              x0 + (dw - s) // 2, cy0 + (cw + dw) // 2), (0, ci)))
        for v0, v1, wall_v in ((y, y + dp, y + dp), (cy1 + s, cy1 + s + dp, cy1)):
            for a, b in _offices_along(rng, length, w0, w1):
                oi = len(rooms)
                rooms.append(Room((box(x0 + a, v0, x0 + b - s, v1),), "office"))
                mid = x0 + (a + b - s) // 2
                doors.append(Door(box(mid - dw // 2, wall_v - (dw - s) // 2, mid - dw // 2 + dw,
                                      wall_v + s + (dw - s) // 2), (ci, oi)))
    return Floorplan(tuple(rooms), tuple(doors), name=f"office-{seed}-{len(rooms)}",
                     meta={"source": "office_plan", "seed": seed, "n_rooms": n_rooms})


OFFICE_ROOMS = (8, 40)
"""Room counts of the office plans of the held-out office crops (``predict score --generator office``)."""


def random_office(seed: int, n_rooms: int = 20, resolution: float = DEFAULT_RESOLUTION) -> Floorplan:
    """:func:`office_plan` with its dimensions drawn from ``seed`` too: corridors 1.4-2.8 m wide, offices
    3-6 m deep and 2.4-6 m wide, walls of 1 or 2 pixels (the training mix of ``data.mix_generated``)."""
    rng = np.random.default_rng([seed, 1])
    w0 = float(rng.uniform(2.4, 4.0))
    return office_plan(seed, n_rooms, resolution, corridor=float(rng.uniform(1.4, 2.8)),
                       depth=float(rng.uniform(3.0, 6.0)), width=(w0, float(rng.uniform(w0 + 0.6, 6.0))),
                       wall_px=int(rng.integers(1, 3)))
