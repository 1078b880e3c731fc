"""Pictures of exploration episodes: one panel per measurement update (map, path, frontiers, goal)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN

MAP_COLORS = {UNKNOWN: (0.62, 0.66, 0.72), FREE: (1.0, 1.0, 1.0), OCCUPIED: (0.1, 0.1, 0.1)}


def map_image(grid: np.ndarray) -> np.ndarray:
    """RGB image of an occupancy grid: unknown grey-blue, free white, occupied black."""
    img = np.zeros(grid.shape + (3,))
    for code, col in MAP_COLORS.items():
        img[grid == code] = col
    return img


TRACK = {"frontier": {"marker": "o", "ls": "none", "color": "tab:orange"},
         "path": {"ls": "-", "color": "tab:blue"},
         "goal": {"marker": "*", "ls": "none", "color": "red"},
         "robot": {"marker": "o", "ls": "none", "color": "purple"},
         "poses": {"marker": ".", "ls": "none", "color": "tab:green"}}
"""Line styles of the marks every progression figure draws over its maps; :func:`track_legend` names them,
so the drawing and the legend read the same table."""

TRACK_LABELS = {"frontier": "frontier cell", "path": "A* path", "goal": "goal", "robot": "robot",
                "poses": "measurement poses so far"}


def track_legend(frontiers: bool = False) -> tuple[list, list[str]]:
    """Legend entries of the :data:`TRACK` marks: the frontier cells when ``frontiers``, the A* path, the
    goal, the robot and the measurement poses so far."""
    from matplotlib.lines import Line2D  # deferred: see pyplot

    size = {"frontier": {"ms": 4}, "path": {"lw": 1.2}, "goal": {"ms": 9}, "robot": {"ms": 5},
            "poses": {"ms": 6}}
    keys = [k for k in TRACK_LABELS if frontiers or k != "frontier"]
    return [Line2D([], [], **TRACK[k], **size[k]) for k in keys], [TRACK_LABELS[k] for k in keys]


MAP_LEGEND = "maps: white free, black wall, grey unknown"


def spread_indices(n: int, k: int) -> list[int]:
    """Up to ``k`` indices of ``range(n)`` spread evenly, first and last included."""
    if n <= k:
        return list(range(n))
    return sorted(set(np.linspace(0, n - 1, k).round().astype(int).tolist()))


def progression_figure(result, world, out: str | Path, max_panels: int = 11) -> Path:
    """Write a PNG with a panel per update (chosen evenly when there are many) and a ground-truth panel."""
    plt = pyplot()
    snaps = result.snapshots
    idx = spread_indices(len(snaps), max_panels)
    n = len(idx) + 1
    cols = min(n, 4)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.1 * cols, 3.2 * rows), dpi=110, squeeze=False)
    trail = np.array(result.poses)
    for ax, k in zip(axes.flat, idx, strict=False):
        s = snaps[k]
        ax.imshow(map_image(s.grid), interpolation="nearest")
        if s.candidates:
            c = np.array(s.candidates)
            frontier = TRACK["frontier"]
            ax.scatter(c[:, 1], c[:, 0], s=14, c=frontier["color"], marker=frontier["marker"], lw=0,
                       label="frontiers")
        if s.path is not None:
            ax.plot(s.path[:, 1], s.path[:, 0], **TRACK["path"], lw=1.2)
        if s.goal is not None:
            ax.plot(s.goal[1], s.goal[0], **TRACK["goal"], ms=10)
        ax.plot(trail[: k + 1, 1], trail[: k + 1, 0], **TRACK["poses"], ms=4)
        ax.plot(s.pose[1], s.pose[0], **TRACK["robot"], ms=6)
        ax.set_title(f"update {s.update}", fontsize=8)
    ax = axes.flat[len(idx)]
    ax.imshow(map_image(world.occupancy), interpolation="nearest")
    for s in snaps:
        if s.path is not None:
            ax.plot(s.path[:, 1], s.path[:, 0], **TRACK["path"], lw=1.0)
    ax.plot(trail[:, 1], trail[:, 0], **TRACK["poses"], ms=6)
    ax.set_title("ground truth, path and measurement poses", fontsize=8)
    for a in axes.flat:
        a.set_xticks([])
        a.set_yticks([])
    for a in list(axes.flat)[n:]:
        a.axis("off")
    handles, labels = track_legend(frontiers=True)
    title = (f"{result.strategy} on {result.plan}: {result.steps} steps, {result.updates} updates, "
             f"coverage {result.coverage:.1%}, stop: {result.stop_reason} ({MAP_LEGEND})")
    return save_with_legend(fig, plt, out, handles, labels, title=title, base=0.02, per_row=0.03)


def save_figure(fig, plt, out: str | Path, rect=(0.0, 0.0, 1.0, 1.0)) -> Path:
    """Lay ``fig`` out within ``rect`` (figure fraction: left, bottom, right, top; room left outside it for
    a figure legend), write it to ``out`` (folders made), close it; returns the path."""
    fig.tight_layout(rect=rect)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out


def save_with_legend(fig, plt, out, handles, labels, title: str = "", base: float = 0.06,
                     per_row: float = 0.04) -> Path:
    """:func:`save_figure` with one figure legend below the panels (four entries a row; ``base`` plus
    ``per_row`` per row of figure height kept for it) and ``title`` above them."""
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 4), fontsize=9)
    if title:
        fig.suptitle(title, fontsize=11)
    bottom = base + per_row * ((len(labels) + 3) // 4) if handles else 0.0
    return save_figure(fig, plt, out, rect=(0.0, bottom, 1.0, 1.0))


def pyplot():
    """matplotlib's pyplot on the Agg backend (files only, no screen)."""
    import matplotlib  # deferred: matplotlib is only needed to draw, and must get the Agg backend first

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
