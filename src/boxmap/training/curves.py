"""``python -m boxmap.training.curves RUN [RUN ...] --out PNG``: training curves of runs side by side.

Reads the TensorBoard scalars that training writes under ``runs/train/<run_name>`` (any folder holding
``events.out.tfevents.*`` files, searched recursively) and draws one panel per tag, one line per run, the
global step on the x axis; ``--json`` also writes every point. A run resumed several times has several
event files: their points are merged by step (the latest write of a step wins).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path

from boxmap import cli
from boxmap.errors import BoxMapError
from boxmap.explore.plots import pyplot, save_with_legend

DEFAULT_TAGS = (
    "val/room_f1",
    "val/door_f1",
    "val/tsdf_mae",
    "train/gate_mean",
    "train/gates_open",
    "train/loss",
)
"""What the curves show without ``--tags``: validation quality, and the gates a collapse closes."""

TITLES = {
    "val/room_f1": "validation room F1 (IoU >= 0.5)",
    "val/door_f1": "validation door F1 (network alone)",
    "val/room_f1_refined": "validation room F1, refined",
    "val/door_f1_refined": "validation door F1, refined",
    "val/tsdf_mae": "validation TSDF MAE (/gamma)",
    "train/gate_mean": "mean room gate q (training batches)",
    "train/gates_open": "room gates q >= 0.5 per crop (training)",
    "train/gates_undecided": "share of gates with 0.1 < q < 0.9 (training)",
    "val/gate_mean": "mean room gate q (validation)",
    "val/gates_open": "room gates q >= 0.5 per crop (validation)",
    "val/gates_undecided": "share of gates with 0.1 < q < 0.9 (validation)",
    "train/loss": "training loss (weighted total)",
}
"""Panel titles of the tags training logs (``boxmap.training.module``); any other tag is its own title."""


def read_scalars(run: str | Path, tags: Sequence[str]) -> dict[str, list[tuple[int, float]]]:
    """``{tag: [(step, value), ...]}`` of a run folder's TensorBoard events, sorted by step; a tag the run
    never logged is left out. Raises :class:`BoxMapError` for a folder without event files."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run = Path(run)
    if not run.is_dir():
        raise BoxMapError(f"{run}: no such run folder")
    folders = sorted({e.parent for e in run.rglob("events.out.tfevents.*")})
    if not folders:
        raise BoxMapError(f"{run}: no TensorBoard event files under it (was it trained with logger=none?)")
    points: dict[str, dict[int, tuple[float, float]]] = {}
    for folder in folders:
        acc = EventAccumulator(str(folder), size_guidance={"scalars": 0})
        acc.Reload()
        have = set(acc.Tags().get("scalars", []))
        for tag in tags:
            if tag not in have:
                continue
            by_step = points.setdefault(tag, {})
            for ev in acc.Scalars(tag):
                if ev.step not in by_step or ev.wall_time >= by_step[ev.step][0]:
                    by_step[ev.step] = (ev.wall_time, float(ev.value))
    return {t: sorted((s, v) for s, (_, v) in p.items()) for t, p in points.items()}


def curves_figure(runs: dict[str, dict[str, list[tuple[int, float]]]], tags: Sequence[str], out, title=""):
    """One panel per tag (titled by it), a line per run (legend: the run's label)."""
    plt = pyplot()
    n = len(tags)
    cols = min(3, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.1 * rows), squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, tag in zip(axes.flat, tags, strict=False):
        for k, (label, scalars) in enumerate(runs.items()):  # a run keeps its colour in every panel
            pts = scalars.get(tag)
            if pts:
                steps, values = zip(*pts, strict=True)
                ax.plot(steps, values, "-o" if len(pts) < 30 else "-", ms=3, lw=1.2, label=label,
                        color=colours[k % len(colours)])
        ax.set_title(TITLES.get(tag, tag), fontsize=10)
        ax.set_xlabel("training step")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    legend = {}  # every run that drew a line in any panel, once
    for ax in axes.flat:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            legend.setdefault(label, handle)
    return save_with_legend(fig, plt, out, list(legend.values()), list(legend), title)


def main(argv: Sequence[str] | None = None) -> int:
    p = cli.parser("python -m boxmap.training.curves",
                   "Draw the TensorBoard scalars of training runs side by side (a panel per tag).")
    p.add_argument("runs", nargs="+", help="run folders (runs/train/<run_name>) holding TensorBoard events")
    p.add_argument("--labels", nargs="+", help="a legend label per run (default: the folder names)")
    p.add_argument("--tags", nargs="+", default=list(DEFAULT_TAGS), help="scalar tags, a panel each")
    p.add_argument("--title", default="", help="figure title")
    p.add_argument("--out", required=True, help="output PNG")
    p.add_argument("--json", help="also write {label: {tag: [[step, value], ...]}} here")
    args = p.parse_args(argv)
    labels = args.labels or [Path(r).name for r in args.runs]
    if len(labels) != len(args.runs):
        raise BoxMapError(f"--labels: {len(labels)} labels for {len(args.runs)} runs")
    runs = {lab: read_scalars(r, args.tags) for lab, r in zip(labels, args.runs, strict=True)}
    if not any(runs.values()):
        raise BoxMapError(f"{args.runs[0]}: none of the runs logged any of the tags {args.tags}")
    print(f"wrote {curves_figure(runs, args.tags, args.out, args.title)}")
    if args.json:
        Path(args.json).write_text(json.dumps(runs, indent=1))
        print(f"wrote {args.json}")
    for lab, scalars in runs.items():
        last = {t: round(v[-1][1], 4) for t, v in scalars.items()}
        print(json.dumps({"run": lab, "last": last}))
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
