"""Pictures of occupancy maps: walls, unknown, free space, labelled rooms coloured, the world's room boxes
and doors (:func:`~boxmap.world.formats.map_world.map_world`), in metres of the BoxMap frame (y down, the
ROS map frame's -y)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from boxmap.world.formats.map_world import map_world
from boxmap.world.formats.occupancy import OccupancyMap
from boxmap.world.grid import DEFAULT_RESOLUTION, FREE, UNKNOWN
from boxmap.world.raster import Raster
from boxmap.world.render import ROOM_COLORS

WALL_GREY, UNKNOWN_GREY = 0.2, 0.62
DOOR_COLOR = "crimson"


def map_image(m: OccupancyMap) -> np.ndarray:
    """RGB float image ``[H, W, 3]`` of ``m`` at its own resolution: walls dark, unknown grey, free white,
    each labelled room's free cells in a colour of :data:`ROOM_COLORS` (by label)."""
    img = np.full(m.shape + (3,), WALL_GREY)
    img[m.grid == UNKNOWN] = UNKNOWN_GREY
    free = m.grid == FREE
    img[free] = 1.0
    if m.rooms is not None:
        lab = m.rooms
        room = free & (lab > 0)
        img[room] = ROOM_COLORS[(lab[room] - 1) % len(ROOM_COLORS)]
    return img


def draw_map(ax, m: OccupancyMap, world: Raster, labels: bool = True) -> None:
    """Draw ``m`` with ``world``'s room boxes and doors on a matplotlib axis, in metres."""
    from matplotlib.patches import Patch, Rectangle  # deferred: matplotlib is heavy and only drawing needs it

    x0, y0, x1, y1 = m.spec.extent
    ax.imshow(map_image(m), interpolation="nearest", extent=(x0, x1, y1, y0))
    spec = world.spec
    for box in world.room_boxes:
        bx0, by0, bx1, by1 = _to_world(spec, box)
        ax.add_patch(Rectangle((bx0, by0), bx1 - bx0, by1 - by0, fill=False, lw=0.6, ls="--", ec="0.3"))
    for box in world.door_boxes:
        bx0, by0, bx1, by1 = _to_world(spec, box)
        ax.add_patch(Rectangle((bx0, by0), bx1 - bx0, by1 - by0, fill=True, alpha=0.55, lw=1.0,
                               ec=DOOR_COLOR, fc=DOOR_COLOR))
    if labels:
        for k in np.unique(world.room_box_room).tolist():
            boxes = world.room_boxes[world.room_box_room == k]
            big = boxes[np.argmax((boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1]))]
            bx0, by0, bx1, by1 = _to_world(spec, big)
            ax.text((bx0 + bx1) / 2, (by0 + by1) / 2, str(k), ha="center", va="center", fontsize=6)
    handles = [
        Patch(fc=str(WALL_GREY), label="wall / outside"),
        Patch(fc=str(UNKNOWN_GREY), label="unknown"),
        Patch(fc="white", ec="0.5", label="free, no room"),
        Patch(fc=ROOM_COLORS[0], label="room (colour per label)"),
        Patch(fill=False, ls="--", ec="0.3", label="room box"),
        Patch(fc=DOOR_COLOR, alpha=0.55, ec=DOOR_COLOR, label="door"),
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y1, y0)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m, BoxMap frame = -ROS y)")


def _to_world(spec, box) -> tuple[float, float, float, float]:
    (a, b), (c, d) = spec.pixel_to_world([box[0], box[1]]), spec.pixel_to_world([box[2], box[3]])
    return float(a), float(b), float(c), float(d)


def render_map(m: OccupancyMap, out, resolution: float = DEFAULT_RESOLUTION,
               world: Raster | None = None) -> Path:
    """Write a PNG of map ``m`` and its world at ``resolution`` (rooms, boxes, doors; ``world`` when
    already made), titled, with a legend."""
    import matplotlib  # deferred: matplotlib is heavy and only drawing needs it

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    world = world if world is not None else map_world(m, resolution)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    x0, y0, x1, y1 = m.spec.extent
    aspect = (y1 - y0) / max(x1 - x0, 1e-9)
    width = 9.0
    fig, ax = plt.subplots(figsize=(width, max(3.0, width * 0.78 * aspect)), dpi=150)
    draw_map(ax, m, world)
    n_rooms = len(np.unique(world.room_box_room))
    ax.set_title(
        f"{m.name or 'map'}: {n_rooms} rooms, {len(world.door_boxes)} doors, {x1 - x0:.1f} x {y1 - y0:.1f} m "
        f"(map {m.resolution:g} m/px, world {world.spec.resolution:g} m/px)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out
