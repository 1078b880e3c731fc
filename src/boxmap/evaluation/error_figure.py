"""The error analysis's figure: the worst episodes, their rooms coloured by class, both runs' paths."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from boxmap.evaluation.room_errors import ROOM_CLASSES
from boxmap.explore.plots import map_image, pyplot

CLASS_COLOURS = dict(zip(ROOM_CLASSES, ("#4daf4a", "#b3de69", "#984ea3", "#ff7f00", "#ffd92f", "#a65628",
                                        "#e41a1c", "#f781bf", "#377eb8"), strict=True))


def _extent(world) -> list[float]:
    rows, cols = world.occupancy.shape
    r = world.spec.resolution
    return [0, cols * r, rows * r, 0]


def _path(ax, res, world, colour: str, label: str) -> None:
    p = np.asarray(res.poses, dtype=np.float64).reshape(-1, 2)
    r = world.spec.resolution
    ax.plot((p[:, 1] + 0.5) * r, (p[:, 0] + 0.5) * r, "-", color=colour, lw=1.2, label=label)
    ax.plot((p[0, 1] + 0.5) * r, (p[0, 0] + 0.5) * r, "o", color=colour, ms=5)


def _rooms_by_class(ax, world, classes: list[str]) -> None:
    img = np.ones((*world.occupancy.shape, 3))
    img[world.occupancy != 1] = 0.25
    for g, c in enumerate(classes):
        rgb = np.array([int(CLASS_COLOURS[c][i:i + 2], 16) / 255 for i in (1, 3, 5)])
        img[world.room_id == g] = rgb
    ax.imshow(img, extent=_extent(world), interpolation="nearest")


def _boxes(ax, plt, graph, world, colour: str) -> None:
    r = world.spec.resolution
    for room in graph.rooms.values():
        u0, v0, u1, v1 = np.asarray(room.box) * r
        ax.add_patch(plt.Rectangle((u0, v0), u1 - u0, v1 - v0, fill=False, ec=colour, lw=1.0))


WORST_TITLE = "Greedy, paper protocol: worst episodes of the network against ground-truth boxes"


def worst_figure(rows, out: str | Path, title: str = WORST_TITLE) -> Path:
    """One row per ``(episode record, world, runs)``: the ground truth coloured by class with the network's
    path; the network's measured map with its final graph's boxes; the ground-truth-box run's path."""
    plt = pyplot()
    n = max(len(rows), 1)
    height = 3.6 * n + 1.4  # room below the panels for the legend
    fig, axes = plt.subplots(n, 3, figsize=(12, height), squeeze=False)
    for i, (ep, world, runs) in enumerate(rows):
        net_res, net_graph = runs["network"][1], runs["network"][2]
        gt_res = runs["ground truth"][1]
        ax = axes[i, 0]
        _rooms_by_class(ax, world, ep["rooms"])
        _path(ax, net_res, world, "black", "network run's path")
        ax.set_title(f"{ep['plan']} start {ep['start_index']}:\nground-truth rooms by class", fontsize=9)
        ax = axes[i, 1]
        ax.imshow(map_image(net_res.final_grid), extent=_extent(world), interpolation="nearest")
        _boxes(ax, plt, net_graph, world, "tab:orange")
        _path(ax, net_res, world, "tab:green", "path")
        ax.set_title(f"network: {ep['steps']['network']} steps,\n"
                     f"room recall {ep['room_recall']['network']:.2f}, SSIM {ep['ssim']['network']:.2f} "
                     "(measured map, final rooms)", fontsize=9)
        ax = axes[i, 2]
        ax.imshow(map_image(gt_res.final_grid), extent=_extent(world), interpolation="nearest")
        _path(ax, gt_res, world, "tab:blue", "path")
        ax.set_title(f"ground-truth boxes: {ep['steps']['ground truth']} steps,\n"
                     f"room recall {ep['room_recall']['ground truth']:.2f}, "
                     f"SSIM {ep['ssim']['ground truth']:.2f} (measured map)", fontsize=9)
        for a in axes[i]:
            a.set_xlabel("x (m)", fontsize=8)
            a.set_ylabel("y (m)", fontsize=8)
            a.tick_params(labelsize=7)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in CLASS_COLOURS.values()]
    fig.legend(handles, list(CLASS_COLOURS), loc="lower center", ncol=4, fontsize=8, title="room class")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 1.3 / height, 1, 1 - 0.4 / height))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)  # not save_figure: its tight_layout would take the legend's room back
    plt.close(fig)
    return out
