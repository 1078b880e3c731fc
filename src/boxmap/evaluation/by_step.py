"""``python -m boxmap.evaluation.by_step RUN --steps S [S ...] --out DIR [--set key=value ...]``: exploration
with a training run's checkpoints, one evaluation per training step, and a figure of the metrics against
the step.

Each step's checkpoint ``RUN/checkpoints/stepNNNNNN.ckpt`` (``last`` for ``last.ckpt``) runs the
evaluation of ``python -m boxmap.evaluate`` with the ``--set key=value`` overrides (e.g. ``eval.mode=paper
eval.split=val eval.strategies=[greedy]``) into ``DIR/step<S>/``; a step already evaluated there is read
back, not run again (the evaluation's own episode resumption). ``--reference LABEL=SUMMARY`` draws another
evaluation's ``summary.json`` (the shipped model, ground-truth boxes) as a dashed line per strategy.

Writes ``DIR/by_step.json`` (``{"run", "overrides", "steps": {step: {strategy: metrics}}, "references":
{label: {strategy: metrics}}}``) and ``DIR/by_step.png`` (R1 steps, room recall, SSIM, Hamming against the
training step).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path

from boxmap import cli
from boxmap.errors import BoxMapError
from boxmap.explore.plots import pyplot, save_with_legend

PANELS = (
    ("steps", "R1 steps per episode (lower is better)"),
    ("room_recall", "room recall (IoU >= 0.5)"),
    ("ssim", "M2 SSIM of the final map"),
    ("hamming", "M3 Hamming (share of pixels)"),
)
"""The metrics of ``summary.json`` drawn, a panel each, and their panel titles."""


def checkpoint_of(run: Path, step: str) -> Path:
    """``run/checkpoints/stepNNNNNN.ckpt`` of ``step`` (an integer, or ``last``); missing -> BoxMapError."""
    if step != "last" and not step.isdigit():
        raise BoxMapError(f"--steps {step!r}: expected a training step (an integer) or last")
    name = "last.ckpt" if step == "last" else f"step{int(step):06d}.ckpt"
    path = run / "checkpoints" / name
    if not path.is_file():
        have = sorted(p.name for p in (run / "checkpoints").glob("*.ckpt"))
        raise BoxMapError(f"{path}: no such checkpoint (the run has {', '.join(have) or 'none'})")
    return path


def evaluate_step(ckpt: Path, out: Path, overrides: Sequence[str]) -> dict:
    """``summary["strategies"]`` of the evaluation of ``ckpt`` into ``out`` (``overrides`` on top)."""
    from boxmap.configs import compose
    from boxmap.evaluation.run import evaluate  # deferred: torch and the strategies load here

    cfg = compose("evaluate", overrides=[*overrides, f"eval.weights={ckpt.resolve()}", f"out={out}"])
    return evaluate(cfg)["strategies"]


def read_reference(spec: str) -> tuple[str, dict]:
    """``LABEL=PATH`` of a ``summary.json`` (or the folder holding one) -> ``(label, its strategies)``."""
    label, sep, path = spec.partition("=")
    if not sep or not label or not path:
        raise BoxMapError(f"--reference {spec!r}: expected LABEL=SUMMARY_JSON")
    p = Path(path)
    p = p / "summary.json" if p.is_dir() else p
    try:
        return label, json.loads(p.read_text())["strategies"]
    except (OSError, ValueError, KeyError) as e:
        raise BoxMapError(f"{p}: not an evaluation summary.json ({e})") from e


def by_step_figure(steps: dict[int, dict], references: dict[str, dict], out, title: str = "",
                   label: str = "this run") -> Path:
    """A panel per metric of :data:`PANELS`: a solid line per strategy over the training steps (legend:
    ``label``), a dashed line per reference and strategy."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(PANELS), figsize=(4.0 * len(PANELS), 3.4), squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    xs = sorted(steps)
    strategies = sorted({s for v in steps.values() for s in v})
    for ax, (key, panel) in zip(axes[0], PANELS, strict=True):
        for k, s in enumerate(strategies):
            pts = [(x, steps[x][s].get(key)) for x in xs if s in steps[x]]
            pts = [(x, y) for x, y in pts if y is not None]
            if pts:
                ax.plot(*zip(*pts, strict=True), "-o", ms=3, color=colours[k % len(colours)],
                        label=f"{s}, {label}")
        for j, (ref_label, ref) in enumerate(references.items()):
            for s in strategies:
                if ref.get(s, {}).get(key) is not None:
                    ax.axhline(ref[s][key], ls=("--", ":", "-.")[j % 3], lw=1.1,
                               color=colours[(len(strategies) + j) % len(colours)], label=f"{s}, {ref_label}")
        ax.set_title(panel, fontsize=10)
        ax.set_xlabel("training step")
        ax.grid(alpha=0.3)
    handles, labels = axes[0][0].get_legend_handles_labels()
    return save_with_legend(fig, plt, out, handles, labels, title, base=0.1, per_row=0.06)


def main(argv: Sequence[str] | None = None) -> int:
    p = cli.parser("python -m boxmap.evaluation.by_step",
                   "Exploration with a training run's checkpoints, one evaluation per training step "
                   "(python -m boxmap.evaluate's overrides), and a figure of the metrics against the step.")
    p.add_argument("run", help="a training run folder (runs/train/<run_name>) with checkpoints/")
    p.add_argument("--steps", nargs="+", required=True, help="training steps of saved checkpoints, or last")
    p.add_argument("--reference", nargs="*", default=[], metavar="LABEL=SUMMARY",
                   help="other evaluations' summary.json (or their folders), drawn as dashed lines")
    p.add_argument("--title", default="", help="figure title")
    p.add_argument("--out", required=True, help="output folder: step<S>/, by_step.json, by_step.png")
    p.add_argument("--set", nargs="+", default=[], dest="overrides", metavar="KEY=VALUE",
                   help="python -m boxmap.evaluate overrides, e.g. --set eval.mode=paper eval.split=val")
    args = p.parse_args(argv)
    run, out = Path(args.run), Path(args.out)
    ckpts = {s: checkpoint_of(run, s) for s in args.steps}  # every checkpoint checked before any runs
    references = dict(read_reference(r) for r in args.reference)
    steps = {}
    for s, ckpt in ckpts.items():
        key = _step_number(ckpt) if s == "last" else int(s)
        steps[key] = evaluate_step(ckpt, out / f"step{s}", args.overrides)
    out.mkdir(parents=True, exist_ok=True)
    (out / "by_step.json").write_text(json.dumps(
        {"run": str(run), "overrides": args.overrides, "steps": steps, "references": references}, indent=1))
    figure = by_step_figure(steps, references, out / "by_step.png", args.title, label=run.resolve().name)
    print(f"wrote {out / 'by_step.json'}, {figure}")
    return 0


def _step_number(ckpt: Path) -> int:
    """The global step a Lightning checkpoint saved (weights-only load)."""
    from boxmap.training.checkpoints import checkpoint_of as read_checkpoint

    return int(read_checkpoint(ckpt)["global_step"])


if __name__ == "__main__":
    sys.exit(cli.run(main))
