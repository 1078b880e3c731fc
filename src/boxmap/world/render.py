"""Pictures of floorplans: rooms coloured by instance, box outlines, doors, labels."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from boxmap.world.floorplan import Floorplan
from boxmap.world.grid import DEFAULT_RESOLUTION, FREE
from boxmap.world.raster import rasterize

ROOM_COLORS = np.array(
    [
        [0.65, 0.81, 0.89],
        [0.70, 0.87, 0.54],
        [0.98, 0.60, 0.60],
        [0.99, 0.75, 0.44],
        [0.79, 0.70, 0.84],
        [1.00, 1.00, 0.60],
        [0.85, 0.85, 0.85],
        [0.55, 0.83, 0.78],
        [0.97, 0.71, 0.85],
        [0.74, 0.73, 0.85],
        [0.80, 0.92, 0.77],
        [1.00, 0.93, 0.44],
    ]
)


def plan_image(plan: Floorplan, resolution: float = DEFAULT_RESOLUTION) -> tuple[np.ndarray, object]:
    """RGB float image ``[H, W, 3]`` (walls dark, rooms coloured, doors white) and the raster it shows."""
    ras = rasterize(plan, resolution=resolution)
    img = np.full(ras.occupancy.shape + (3,), 0.15)
    img[ras.occupancy == FREE] = 1.0
    for i in range(len(plan.rooms)):
        img[ras.room_id == i] = ROOM_COLORS[i % len(ROOM_COLORS)]
    return img, ras


def draw_plan(ax, plan: Floorplan, resolution: float = DEFAULT_RESOLUTION, labels: bool = True) -> None:
    """Draw ``plan`` on a matplotlib axis in pixel coordinates (x right, y down, as the grid)."""
    from matplotlib.patches import Rectangle  # deferred: matplotlib is heavy and only drawing needs it

    img, ras = plan_image(plan, resolution)
    ax.imshow(img, interpolation="nearest")
    for u0, v0, u1, v1 in ras.room_boxes:
        ax.add_patch(Rectangle((u0 - 0.5, v0 - 0.5), u1 - u0, v1 - v0, fill=False, lw=1.0, ls="--", ec="0.3"))
    for u0, v0, u1, v1 in ras.door_boxes:
        ax.add_patch(Rectangle((u0 - 0.5, v0 - 0.5), u1 - u0, v1 - v0, fill=False, lw=1.5, ec="crimson"))
    if labels:
        for i, room in enumerate(plan.rooms):
            cu, cv = ras.spec.world_to_pixel(room.center)
            tag = f"{i} {room.category}" if room.category and room.category != "room" else str(i)
            ax.text(cu - 0.5, cv - 0.5, tag, ha="center", va="center", fontsize=7)
    ax.set_xticks([])
    ax.set_yticks([])


def render_plan(plan: Floorplan, out: str | Path, resolution: float = DEFAULT_RESOLUTION) -> Path:
    """Write a PNG of ``plan`` with a title giving its size, rooms and doors."""
    import matplotlib  # deferred: matplotlib is heavy and only drawing needs it

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(5, 5), dpi=120)
    draw_plan(ax, plan, resolution)
    bb = plan.bbox
    multi = sum(len(r.boxes) > 1 for r in plan.rooms)
    ax.set_title(
        f"{plan.name or 'plan'}: {len(plan.rooms)} rooms ({multi} multi-box), {len(plan.doors)} doors, "
        f"{bb.width:.1f}x{bb.height:.1f} m",
        fontsize=8,
    )
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out
