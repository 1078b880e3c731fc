"""What the network buys: BoxMap Greedy with the network, without boxes and with ground-truth boxes.

``python -m boxmap.evaluate eval.pareto=true`` runs, after the evaluation, BoxMap Greedy (in the run's
``eval.mode``, on the same plans and starts) with each predictor: ``network`` once per existence threshold
of ``eval.pareto_thresholds`` (the knob ``threshold``), ``none`` (no boxes: what the measurements alone
give) and ``oracle`` (ground-truth crop boxes) once each, as the threshold does nothing for them. Writes

* ``DIR/pareto.json``: ``{"network": [point, ...], "none": [point], "oracle": [point]}``, each point
  ``{"knob", "value", "steps", "room_recall", "room_precision", "ssim", "hamming", "coverage",
  "episodes"}`` (means over the episodes; ``knob``/``value`` None where no knob was turned);
* ``DIR/pareto.png``: two panels, steps against room recall and steps against SSIM, a series per predictor;
* ``DIR/pareto/<predictor>[_t<threshold>]/``: each run's own outputs (a rerun skips finished episodes).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from tqdm import tqdm

from boxmap.explore.batch import evaluate_plans, make_predictor
from boxmap.explore.plots import pyplot, save_figure

PARETO_THRESHOLDS = (0.3, 0.5, 0.7, 0.9)
"""Existence thresholds of the network's boxes swept when ``eval.pareto_thresholds`` is not set."""
PREDICTORS = {"network": "model", "none": "none", "oracle": "oracle"}
"""The series of ``pareto.json`` and the ``eval.predictor`` kind each one runs."""
POINT_KEYS = ("steps", "room_recall", "room_precision", "ssim", "hamming", "coverage", "episodes")
STYLE = {"network": ("tab:blue", "o-"), "none": ("tab:gray", "s"), "oracle": ("tab:green", "*")}


def sweep_runs(thresholds) -> list[tuple[str, float | None]]:
    """``(series, threshold)`` of every run: the network at each threshold, then none and oracle once."""
    return [("network", float(t)) for t in thresholds] + [("none", None), ("oracle", None)]


def pareto_sweep(plans, n_starts: int, out, thresholds=PARETO_THRESHOLDS, weights=None, progress: bool = True,
                 mode: str = "grid", **run_kw) -> dict:
    """Run the sweep (module docstring) into ``out``; returns the ``pareto.json`` object.

    ``run_kw`` goes to :func:`boxmap.explore.batch.evaluate_plans` (``explore``, ``strategy_kwargs``,
    ``base_seed``, ``workers``, ``views``)."""
    out = Path(out)
    points: dict[str, list[dict]] = {name: [] for name in PREDICTORS}
    runs = sweep_runs(thresholds)
    bar = tqdm(runs, desc="pareto", disable=not progress, dynamic_ncols=True)
    for name, thr in bar:
        bar.set_postfix_str(name if thr is None else f"{name} threshold {thr:g}")
        kind, t = PREDICTORS[name], 0.5 if thr is None else thr
        sub = out / "pareto" / (name if thr is None else f"{name}_t{thr:g}")
        _, summary, _ = evaluate_plans(
            plans, ["greedy"], n_starts, make_predictor(weights, t, kind, views=run_kw.get("views", 1)),
            out=sub, weights=weights,
            threshold=t, kind=kind, progress=False, figures=False, mode=mode, **run_kw)
        g = summary["strategies"]["greedy"]
        points[name].append({"knob": None if thr is None else "threshold", "value": thr,
                             **{k: g[k] for k in POINT_KEYS}})
    bar.close()
    (out / "pareto.json").write_text(json.dumps(points, indent=1))
    pareto_figure(points, out / "pareto.png", mode)
    return points


SERIES_LABELS = {"network": "network, at existence thresholds (thr)", "none": "no network boxes",
                 "oracle": "ground-truth boxes"}
"""The legend's name of each predictor's series."""

LEGEND_RECT = (0.0, 0.06, 1.0, 1.0)
"""What :func:`draw_pareto`'s panels fill of the figure; the legend takes the strip below."""


def _label_offsets(xs, ys, dist: float = 9.0) -> list[tuple[float, float]]:
    """Offsets (points) that put each label away from the middle of its series (axes scaled to the
    series' spread), so the labels of close points part instead of overlapping."""
    x, y = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    u = (x - x.mean()) / (np.ptp(x) or 1.0)
    v = (y - y.mean()) / (np.ptp(y) or 1.0)
    out = []
    for a, b in zip(u, v, strict=True):
        n = float(np.hypot(a, b))
        out.append((dist, dist) if n < 1e-9 else (dist * a / n, dist * b / n))
    return out


def pareto_figure(points: dict[str, list[dict]], out, mode: str = "grid") -> Path:
    """Write ``pareto.png`` (:func:`draw_pareto`); returns its path."""
    fig, plt = draw_pareto(points, mode)
    return save_figure(fig, plt, out, rect=LEGEND_RECT)


def draw_pareto(points: dict[str, list[dict]], mode: str = "grid"):
    """``(figure, pyplot)``: (a) steps against room recall, (b) steps against SSIM, a series per predictor,
    the network's points joined in threshold order and labelled with their threshold."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), dpi=110)
    panels = (("room_recall", "room recall (share of ground-truth rooms, IoU ≥ 0.5)",
               "(a) steps vs room recall"), ("ssim", "SSIM of the final TSDF (1 = identical)",
                                             "(b) steps vs SSIM"))
    for ax, (key, ylabel, title) in zip(axes, panels, strict=True):
        for name, pts in points.items():
            pts = [p for p in pts if p["steps"] is not None and p[key] is not None]
            if not pts:
                continue
            color, fmt = STYLE.get(name, ("black", "o"))
            xs, ys = [p["steps"] for p in pts], [p[key] for p in pts]
            ax.plot(xs, ys, fmt, color=color, ms=9 if fmt == "*" else 6,
                    label=SERIES_LABELS.get(name, f"predictor: {name}"))
            for p, (dx, dy) in zip(pts, _label_offsets(xs, ys), strict=True):
                if p["knob"] is not None:
                    ax.annotate(f"{p['knob'][:3]} {p['value']:g}", (p["steps"], p[key]),
                                textcoords="offset points", xytext=(dx, dy), fontsize=7, color=color,
                                ha="left" if dx >= 0 else "right", va="bottom" if dy >= 0 else "top")
        ax.set_xlabel("steps (cells traversed, mean per episode)")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{title}, BoxMap Greedy ({mode})", fontsize=9)
        ax.grid(alpha=0.3)
        ax.margins(x=0.08, y=0.08)
    handles, labels = axes[0].get_legend_handles_labels()
    # below the panels (LEGEND_RECT leaves the room), where it hides no point
    fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=max(len(labels), 1), frameon=False)
    return fig, plt
