"""Figures of the evaluation: a Fig. 4-like progression per episode and the Fig. 6 violin plots.

Progression (:func:`progression_fig4`), one column per measurement update (evenly chosen when there are
many). For the graph strategies (greedy, rh, hybrid) the rows are the paper's: (1) the network's channel 0
(the last graph instantiated as a map, or the accumulated map for Hybrid), (2) the scan, (3) the predicted
room (colours) and door (black) boxes over the input, (4) the plan: the rendered graph with visited rooms
shaded, Ĝ^nav edges, the robot (purple dot), the goal (red star) and the door it enters by (red diamond),
and the A* path, (5) the ground truth with the measurement poses so far (green dots). Frontier NN draws its
completion in row 3 and the frontiers in row 4. Other strategies (frontier, oracle) fall back to
:func:`boxmap.explore.plots.progression_figure`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from boxmap.explore.plots import (
    MAP_LEGEND,
    TRACK,
    map_image,
    progression_figure,
    pyplot,
    save_figure,
    save_with_legend,
    spread_indices,
    track_legend,
)

ROOM_COLORS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink",
               "tab:olive", "tab:cyan", "gold"]


def _signed(ax, x):
    ax.imshow(np.asarray(x), cmap="gray", vmin=-1, vmax=1, interpolation="nearest")


def _rect(ax, b, color, lw=1.2, fill=False, alpha=1.0, scale=1.0):
    from matplotlib.patches import Rectangle  # deferred: see _plt

    u0, v0, u1, v1 = (float(v) * scale for v in b)
    ax.add_patch(Rectangle((u0 - 0.5, v0 - 0.5), u1 - u0, v1 - v0, fill=fill, edgecolor=color,
                           facecolor=color if fill else "none", lw=lw, alpha=alpha))


def _draw_inputs(axes, col: int, info: dict, s_crop: int = 128) -> None:
    """Rows 1-3: the network's two channels and the predicted boxes over them."""
    x = info["inputs"]
    _signed(axes[0, col], x[0])
    _signed(axes[1, col], x[1])
    ax = axes[2, col]
    _signed(ax, 0.5 * x[0] + x[1])
    for n, b in enumerate(info.get("pred_rooms", [])):
        _rect(ax, b, ROOM_COLORS[n % len(ROOM_COLORS)], 1.4, scale=s_crop)
    for b in info.get("pred_doors", []):
        _rect(ax, b, "black", 1.6, scale=s_crop)


def _draw_graph_plan(ax, info: dict) -> None:
    """Row 4 of a graph strategy: the rendered graph, visited rooms shaded, doors, Ĝ^nav, the entry door."""
    ax.imshow(map_image(info["render"]), interpolation="nearest")
    rooms = info["rooms"]
    for gi, grp in enumerate(info["groups"]):
        for bid in grp:
            color = ROOM_COLORS[gi % len(ROOM_COLORS)]
            _rect(ax, rooms[bid], color, 1.0)
            if info["visited"][gi]:
                _rect(ax, rooms[bid], color, 0, fill=True, alpha=0.25)
    for bb, _, is_open in info["doors"].values():
        _rect(ax, bb, "black" if is_open else "grey", 1.2)
    pos = info["nav_pos"]
    for a, b in info["nav_edges"]:
        pa, pb = pos[a], pos[b]
        ax.plot([pa[0] - 0.5, pb[0] - 0.5], [pa[1] - 0.5, pb[1] - 0.5], "-", color="0.4", lw=0.5)
    if info.get("door") is not None:
        d = info["door"]
        ax.plot(d[0] - 0.5, d[1] - 0.5, "D", color="red", ms=5)


def _draw_completion(ax, snap) -> None:
    """Row 4 of Frontier NN: the accumulated map, the completion's free cells over it, the frontiers."""
    ax.imshow(map_image(snap.grid), interpolation="nearest")
    comp = snap.info["completion"]
    over = np.zeros(comp.shape + (4,))
    over[(comp == 1) & (snap.grid == 0)] = (0.2, 0.6, 1.0, 0.45)
    ax.imshow(over, interpolation="nearest")
    if snap.candidates:
        c = np.array(snap.candidates)
        ax.scatter(c[:, 1], c[:, 0], s=10, c=TRACK["frontier"]["color"], lw=0)


def _draw_column(axes, col: int, snap, kind: str, world, trail: np.ndarray, k: int) -> None:
    """One measurement update ``k`` (snapshot ``snap``), the five rows."""
    _draw_inputs(axes, col, snap.info)
    ax = axes[3, col]
    if kind == "topo":
        _draw_graph_plan(ax, snap.info)
    else:
        _draw_completion(ax, snap)
    if snap.path is not None:
        ax.plot(snap.path[:, 1], snap.path[:, 0], **TRACK["path"], lw=1.0)
    if snap.goal is not None:
        ax.plot(snap.goal[1], snap.goal[0], **TRACK["goal"], ms=9)
    ax.plot(snap.pose[1], snap.pose[0], **TRACK["robot"], ms=5)
    ax = axes[4, col]
    ax.imshow(map_image(world.occupancy), interpolation="nearest")
    ax.plot(trail[: k + 1, 1], trail[: k + 1, 0], **TRACK["poses"], ms=6)
    ax.plot(snap.pose[1], snap.pose[0], **TRACK["robot"], ms=5)
    axes[0, col].set_title(f"update {snap.update}", fontsize=8)


def _draw_final(axes, final_graph, world, trail: np.ndarray) -> None:
    """The last column: the final graph (exact rooms in red) above the ground truth with the whole trail."""
    for r in range(3):
        axes[r, -1].axis("off")
    ax = axes[3, -1]
    ax.imshow(map_image(final_graph.render(world.occupancy.shape)), interpolation="nearest")
    for r in final_graph.rooms.values():
        _rect(ax, r.box, "red" if r.exact else "tab:orange", 0.9)
    ax.set_title("final map", fontsize=8)
    ax = axes[4, -1]
    ax.imshow(map_image(world.occupancy), interpolation="nearest")
    ax.plot(trail[:, 1], trail[:, 0], **TRACK["poses"], ms=6)


def _label(fig, axes, kind: str, result) -> None:
    labels = (["graph as map" if kind == "topo" else "accumulated map", "scan", "predicted boxes",
               "plan" if kind == "topo" else "completion + frontiers", "ground truth"])
    for r, lab in enumerate(labels):
        axes[r, 0].set_ylabel(lab, fontsize=8)
    for a in axes.flat:
        a.set_xticks([])
        a.set_yticks([])


def _legend(kind: str, final: bool) -> tuple[list, list[str]]:
    """What the marks of the rows mean (rows 1-3: the network's 128 px input crops, 0.14 m/px)."""
    from matplotlib.lines import Line2D  # deferred: see boxmap.explore.plots.pyplot
    from matplotlib.patches import Patch

    def line(**kw):
        return Line2D([], [], **kw)

    handles = [Patch(fc="none", ec="tab:blue", lw=1.4), Patch(fc="none", ec="black", lw=1.6)]
    labels = ["predicted room (one colour each)", "door"]
    if kind == "topo":
        handles += [Patch(fc="tab:blue", alpha=0.25), line(color="0.4", lw=0.8),
                    line(marker="D", color="red", ls="none", ms=5)]
        labels += ["visited room (shaded)", "navigation graph edge", "door the robot enters by"]
    else:
        handles.append(Patch(fc=(0.2, 0.6, 1.0, 0.45)))
        labels.append("completion's free cells")
    track_h, track_l = track_legend(frontiers=kind != "topo")
    handles += track_h
    labels += track_l
    if final:
        handles += [Patch(fc="none", ec="red", lw=0.9), Patch(fc="none", ec="tab:orange", lw=0.9)]
        labels += ["final room measured whole", "final room, predicted"]
    return handles, labels


def progression_fig4(result, world, out: str | Path, max_cols: int = 6, final_graph=None) -> Path:
    """Write the progression PNG of one episode (see the module docstring). With ``final_graph`` (a
    :class:`~boxmap.mapping.topo.TopoGraph`: the graph strategies' final map) a last column shows it
    (rooms measured whole outlined in red) above the ground truth with the whole trail."""
    snaps = result.snapshots
    kind = snaps[0].info.get("kind") if snaps and snaps[0].info else None
    if kind not in ("topo", "frontier_nn"):
        return progression_figure(result, world, out)
    plt = pyplot()
    drawable = [k for k, s in enumerate(snaps) if s.info]  # the last update of a capped episode has none
    idx = [drawable[i] for i in spread_indices(len(drawable), max_cols)]
    rows = 5
    ncol = len(idx) + (final_graph is not None)
    # at least five columns wide: the title and the legend below need the room when an episode is short
    fig, axes = plt.subplots(rows, ncol, figsize=(2.3 * max(ncol, 5), 2.3 * rows), dpi=100, squeeze=False)
    trail = np.array(result.poses)
    for col, k in enumerate(idx):
        _draw_column(axes, col, snaps[k], kind, world, trail, k)
    if final_graph is not None:
        _draw_final(axes, final_graph, world, trail)
    _label(fig, axes, kind, result)
    handles, labels = _legend(kind, final_graph is not None)
    title = (f"{result.strategy} on {result.plan}: {result.steps} steps, {result.updates} updates, "
             f"stop: {result.stop_reason} ({MAP_LEGEND})")
    return save_with_legend(fig, plt, out, handles, labels, title=title, base=0.02, per_row=0.025)


def violin_figure(values: dict[str, dict[str, list[float]]], out: str | Path,
                  labels: dict | None = None) -> Path:
    """Fig. 6: violins (kernel density over a box plot) of steps and updates per strategy.

    ``values[strategy] = {"steps": [...], "updates": [...]}``.
    """
    plt = pyplot()
    names = [n for n in values if values[n]["steps"]]
    fig, axes = plt.subplots(1, 2, figsize=(max(6, 1.4 * len(names) * 2), 3.6), dpi=110)
    for ax, key, title in zip(axes, ("steps", "updates"), ("(a) total steps", "(b) measurement updates"),
                              strict=True):
        data = [np.asarray(values[n][key], dtype=float) for n in names]
        if data:
            pos = np.arange(1, len(names) + 1)
            ok = [d if d.std() > 0 else d + np.linspace(-1e-3, 1e-3, len(d)) for d in data]
            parts = ax.violinplot(ok, positions=pos, showextrema=False, widths=0.8)
            for b in parts["bodies"]:
                b.set_alpha(0.45)
            ax.boxplot(data, positions=pos, widths=0.18, showfliers=False)
            ax.set_xticks(pos)
            ax.set_xticklabels([(labels or {}).get(n, n) for n in names], rotation=30, ha="right", fontsize=7)
        ax.set_title(title, fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    return save_figure(fig, plt, out)
