"""Is the existence probability calibrated? A reliability diagram of the room queries on held-out crops.

Every room query of every crop (threshold 0) is matched to the ground truth as detection metrics do:
queries by falling probability, each takes the unmatched ground-truth box it overlaps most at IoU >= 0.5
(a true positive) or none (a false positive). Binned by probability, the share of true positives should
equal the mean probability; the expected calibration error (ECE) is the bins' size-weighted gap. The
strategies keep a box when its probability passes ``eval.threshold``: calibrated, 0.5 means "more likely
a room than not".
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

from boxmap.evaluation.held_out import held_out_crops
from boxmap.explore.plots import pyplot, save_figure
from boxmap.geometry.pixel_boxes import iou_np
from boxmap.model.weights import Predictor, weights_path_of

BINS = 10


def match_queries(boxes: np.ndarray, scores: np.ndarray, gt: np.ndarray, iou: float = 0.5) -> np.ndarray:
    """``bool [Q]``: whether each query is a true positive (greedy by falling score, one query per box)."""
    tp = np.zeros(len(boxes), bool)
    gt = np.asarray(gt, dtype=np.float64).reshape(-1, 4)
    free = np.ones(len(gt), bool)
    for q in np.argsort(-np.asarray(scores), kind="stable"):
        if not free.any():
            break
        ious = iou_np(np.asarray(boxes[q], np.float64), gt)[0]
        ious[~free] = -1
        g = int(np.argmax(ious))
        if ious[g] >= iou:
            tp[q], free[g] = True, False
    return tp


def reliability(scores: np.ndarray, tp: np.ndarray, bins: int = BINS) -> dict:
    """Per probability bin: mean probability, share of true positives, count; and the ECE."""
    scores, tp = np.asarray(scores, np.float64), np.asarray(tp, bool)
    edges = np.linspace(0, 1, bins + 1)
    idx = np.clip(np.digitize(scores, edges[1:-1]), 0, bins - 1)
    rows, ece = [], 0.0
    for b in range(bins):
        m = idx == b
        n = int(m.sum())
        conf = float(scores[m].mean()) if n else None
        acc = float(tp[m].mean()) if n else None
        if n:
            ece += n / max(len(scores), 1) * abs(acc - conf)
        rows.append({"low": float(edges[b]), "high": float(edges[b + 1]), "n": n, "confidence": conf,
                     "accuracy": acc})
    return {"bins": rows, "ece": ece, "queries": int(len(scores)), "true_positives": int(tp.sum())}


def calibration(path=None, split: str = "val", n_plans: int = 16, n_crops: int = 64,
                inputs: str = "pretrain", progress: bool = True, folder: str | None = None,
                generator: str = "home") -> dict:
    """The reliability of the room existence probability of a model on held-out crops (module doc); with
    ``folder``, crops of its ``split`` part (:func:`~boxmap.evaluation.held_out.held_out_crops`)."""
    predictor = Predictor.load(path, threshold=0.0)
    scores, tps = [], []
    ds = held_out_crops(split, n_plans, n_crops, inputs=inputs, weights=path, folder=folder,
                        generator=generator)
    for s in tqdm(ds, total=n_crops, desc="calibration", unit="crop", disable=not progress, file=sys.stderr):
        pred = predictor.predict(s["input"])[0]
        scores.append(np.asarray(pred.room_scores, np.float64))
        tps.append(match_queries(np.asarray(pred.room_boxes), pred.room_scores, s["room_boxes"]))
    out = reliability(np.concatenate(scores), np.concatenate(tps))
    return {"weights": str(weights_path_of(path)), "split": split, "inputs": inputs, "crops": n_crops, **out}


def reliability_figure(results: list[dict], out: str | Path) -> Path:
    """Reliability diagrams side by side (one per result), with the query counts per bin below."""
    plt = pyplot()
    fig, axes = plt.subplots(2, len(results), figsize=(4.5 * len(results), 6), squeeze=False,
                             gridspec_kw={"height_ratios": [3, 1]})
    for i, r in enumerate(results):
        mid = [(b["low"] + b["high"]) / 2 for b in r["bins"]]
        acc = [b["accuracy"] if b["n"] else np.nan for b in r["bins"]]
        ax = axes[0, i]
        ax.plot([0, 1], [0, 1], "--", color="grey", label="calibrated")
        ax.bar(mid, acc, width=0.09, color="tab:blue", alpha=0.8, label="share of true positives")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_title(f"{r['inputs']} inputs ({r['split']}, {r['crops']} crops): ECE {r['ece']:.3f}",
                     fontsize=9)
        ax.set_ylabel("share of queries matching a room (IoU ≥ 0.5)", fontsize=8)
        ax.legend(fontsize=8, loc="upper left")
        ax = axes[1, i]
        ax.bar(mid, [b["n"] for b in r["bins"]], width=0.09, color="tab:grey")
        ax.set_yscale("log")
        ax.set_xlim(0, 1)
        ax.set_xlabel("room existence probability", fontsize=8)
        ax.set_ylabel("queries", fontsize=8)
    fig.suptitle(f"Room existence calibration of {Path(results[0]['weights']).name}", fontsize=10)
    return save_figure(fig, plt, out)
