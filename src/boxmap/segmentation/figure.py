"""The overlay picture of a segmentation: the map in grey, each room in its own colour with its id, the
doors as red squares, axes in metres."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from matplotlib.patches import Patch, Rectangle

from boxmap.world.grid import FREE, OCCUPIED, GridSpec


def _pyplot():
    """matplotlib's pyplot on the Agg backend (files only, no screen)."""
    import matplotlib  # deferred: the Agg backend must be chosen before pyplot is imported

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def room_colours(n: int, seed: int = 0) -> np.ndarray:
    """``float [n + 1, 3]`` distinct-looking colours; row 0 (no room) unused."""
    rng = np.random.default_rng(seed)
    hues = (np.arange(n + 1) * 0.618034) % 1.0
    cmap = _pyplot().get_cmap("hsv")
    out = np.array([cmap(h)[:3] for h in hues]) * rng.uniform(0.6, 1.0, (n + 1, 1))
    return np.clip(out * 0.8 + 0.2, 0, 1)


def draw_segmentation(ax, grid: np.ndarray, labels: np.ndarray, spec: GridSpec, doors: list[dict],
                      title: str, ids: bool = True, wall_px: int = 2) -> None:
    """One panel: ``grid`` (occupancy codes of the input map; walls: OCCUPIED and whatever is not free
    within ``wall_px`` of free space), ``labels`` over it, ``doors`` (records with a ``box`` in metres) on
    top."""
    x0, y0, x1, y1 = spec.extent
    free = grid == FREE
    near = cv2.dilate(free.astype(np.uint8), np.ones((2 * wall_px + 1,) * 2, np.uint8)).astype(bool)
    base = np.full(grid.shape + (3,), 0.55)
    base[free] = 1.0
    base[(grid == OCCUPIED) | (near & ~free)] = 0.1
    n = int(labels.max(initial=0))
    colours = room_colours(n)
    img = base.copy()
    room = labels > 0
    img[room] = 0.45 * base[room] + 0.55 * colours[labels[room]]
    ax.imshow(img, extent=(x0, x1, y1, y0), interpolation="nearest")
    for d in doors:
        bx0, by0, bx1, by1 = d["box"]
        ax.add_patch(Rectangle((bx0, by0), bx1 - bx0, by1 - by0, fill=False, ec="red", lw=1.2))
    if ids and n:
        res = spec.resolution
        for k in range(1, n + 1):
            ii, jj = np.nonzero(labels == k)
            if len(ii) * res * res < 1.0:
                continue
            m = len(ii) // 2
            order = np.lexsort((jj, ii))
            r, c = ii[order[m]], jj[order[m]]
            ax.text(x0 + (c + 0.5) * res, y0 + (r + 0.5) * res, str(k), fontsize=6, ha="center", va="center")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y1, y0)


def legend_handles() -> list:
    return [Patch(fc=(0.9, 0.6, 0.3), ec="none", label="room (one colour each, id)"),
            Patch(fc="none", ec="red", label="door"),
            Patch(fc=(0.1, 0.1, 0.1), label="wall"),
            Patch(fc=(0.55, 0.55, 0.55), label="outside / unknown")]


def overlay_figure(grid: np.ndarray, labels: np.ndarray, spec: GridSpec, doors: list[dict], title: str,
                   out) -> Path:
    """Write the overlay PNG of one segmentation to ``out``."""
    h, w = grid.shape
    fig_w = 9.0
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(fig_w, max(3.0, fig_w * h / w * 0.9 + 0.8)), dpi=110)
    draw_segmentation(ax, grid, labels, spec, doors, title)
    ax.legend(handles=legend_handles(), loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7)
    fig.tight_layout()
    out = Path(out)
    fig.savefig(out)
    plt.close(fig)
    return out


def panels_figure(panels: list[tuple], out, title: str, cols: int = 2, dpi: int = 80) -> Path:
    """Several segmentations side by side: ``panels`` of ``(grid, labels, spec, doors, title)`` (as
    :func:`draw_segmentation` takes them), ``cols`` per row, one legend, written to ``out``."""
    plt = _pyplot()
    rows = (len(panels) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(6.0 * cols, 5.0 * rows), dpi=dpi, squeeze=False)
    for ax, (grid, labels, spec, doors, sub) in zip(axes.ravel(), panels, strict=False):
        draw_segmentation(ax, grid, labels, spec, doors, sub, ids=False)
    for ax in axes.ravel()[len(panels):]:
        ax.axis("off")
    fig.suptitle(title, fontsize=11)
    fig.legend(handles=legend_handles(), loc="lower center", ncol=4, fontsize=8)
    fig.tight_layout(rect=(0, 0.04, 1, 0.96))
    out = Path(out)
    fig.savefig(out)
    plt.close(fig)
    return out
