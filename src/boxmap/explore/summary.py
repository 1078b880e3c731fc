"""Means, ratios and Table I's markdown over the rows of an exploration evaluation.

A metric a strategy does not define (room recall and precision of a final map without rooms) is None in
its rows; its mean is None when every row has None, and the table shows a dash.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from boxmap.explore.strategies import MEMORY_CLASS

METRICS = ("steps", "updates", "memory_bytes", "ssim", "hamming", "room_recall", "room_precision", "coverage")
CSV_FIELDS = ("plan", "plan_index", "start_index", "seed", "strategy", "mode", *METRICS, "free_coverage",
              "stop_reason", "distance_m", "wall_s")
GRAPH_LABELS = {"greedy": "BoxMap Greedy ({mode})", "rh": "BoxMap RH ({mode})",
                "greedy_gt": "BoxMap Greedy, GT boxes ({mode})", "rh_gt": "BoxMap RH, GT boxes ({mode})",
                "hybrid": "Occ. RH / Hybrid (C5, {mode})"}
"""Row names of the strategies that keep a graph, formatted with the mode."""
OTHER_LABELS = {"frontier": "Occ. Standard (C3, frontier)",
                "frontier_nn": "Occ. NN (C4, frontier + completion)",
                "oracle": "Oracle (ground-truth tour, lower bound)"}


def row_label(strategy: str, mode: str = "grid") -> str:
    """The table's name of a row: what it contains, the mode for the graph strategies
    ("BoxMap Greedy (paper)", "Occ. RH / Hybrid (C5, grid)", "Occ. Standard (C3, frontier)")."""
    if strategy in GRAPH_LABELS:
        return GRAPH_LABELS[strategy].format(mode=mode)
    return OTHER_LABELS.get(strategy, strategy)


def row_labels(strategies, mode: str = "grid") -> dict[str, str]:
    return {s: row_label(s, mode) for s in strategies}


def _values(rs: list[dict], m: str) -> list[float]:
    """The defined values of metric ``m`` in rows ``rs`` (None, missing and empty CSV cells left out)."""
    return [float(r[m]) for r in rs if r.get(m) not in (None, "")]


def _mean(vals: list[float]) -> float | None:
    return float(np.mean(vals)) if vals else None


def summarize(rows: list[dict], strategies, n_plans: int, n_starts: int, mode: str = "grid") -> dict:
    """The ``summary.json`` object: per-strategy means over ``rows`` (None where undefined), and the
    graph strategies' ``mode``."""
    out = {}
    for s in strategies:
        rs = [r for r in rows if r["strategy"] == s]
        entry = {m: _mean(_values(rs, m)) for m in METRICS}
        entry["episodes"] = len(rs)
        out[s] = entry
    return {"strategies": out, "plans": int(n_plans), "n_starts": int(n_starts), "mode": str(mode)}


def details(rows: list[dict], summary: dict) -> dict:
    st = summary["strategies"]

    def ratio(a, b, key="steps"):
        if a in st and b in st and st[a][key] and st[b][key]:
            return st[a][key] / st[b][key]
        return None

    out = {"ratios": {}, "std": {}, "stop_reasons": {}}
    for s in st:
        for ref in ("frontier", "oracle"):
            if s != ref and ratio(s, ref) is not None:
                out["ratios"][f"{s}/{ref}"] = ratio(s, ref)
        rs = [r for r in rows if r["strategy"] == s]
        out["std"][s] = {m: (float(np.std(v)) if (v := _values(rs, m)) else None) for m in METRICS}
        reasons: dict[str, int] = {}
        for r in rs:
            reasons[r["stop_reason"]] = reasons.get(r["stop_reason"], 0) + 1
        out["stop_reasons"][s] = reasons
    return out


def _cell(v, fmt: str) -> str:
    return "–" if v is None else format(v, fmt)


def memory_class(strategy: str, mode: str) -> str:
    """How M1 grows: a graph strategy in ``grid`` mode keeps the accumulated grid too (``O(N^2)``)."""
    graph = MEMORY_CLASS.get(strategy, "") == "O(M^2)" and strategy != "oracle"
    return "O(N^2)" if graph and mode == "grid" else MEMORY_CLASS.get(strategy, "")


def table_markdown(summary: dict, det: dict | None = None) -> str:
    """Table I's layout: one row per strategy, R1, R2, M1, M2, M3, room recall and precision, coverage."""
    mode = summary.get("mode", "grid")
    lines = [
        f"Exploration on {summary['plans']} plans x {summary['n_starts']} starts, graph strategies in mode "
        f"{mode} (means; down arrows: smaller is better).",
        "",
        "| | R1 steps ↓ | R2 updates ↓ | M1 memory ↓ | M2 SSIM ↑ | M3 Hamming ↓ | room recall ↑ | "
        "room precision ↑ | coverage | episodes |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s, v in summary["strategies"].items():
        name, mem = row_label(s, mode), memory_class(s, mode)
        if not v["episodes"]:
            lines.append(f"| {name} | – | – | {mem} | – | – | – | – | – | 0 |")
            continue
        hamming = None if v["hamming"] is None else 100 * v["hamming"]
        lines.append(
            f"| {name} | {v['steps']:.1f} | {v['updates']:.2f} | {mem} ({v['memory_bytes']:.0f} B) | "
            f"{_cell(v['ssim'], '.3f')} | {_cell(hamming, '.1f')}% | {_cell(v['room_recall'], '.3f')} | "
            f"{_cell(v['room_precision'], '.3f')} | {_cell(v['coverage'], '.3f')} | {v['episodes']} |"
        )
    if det and det.get("ratios"):
        lines += ["", "Step ratios: " + ", ".join(f"{k} = {v:.3f}" for k, v in det["ratios"].items())]
    lines += ["", "M = room boxes, N = map side in pixels. M2: SSIM of the final TSDF (γ = 4 px, 7x7 window, "
              "data range 2) against the ground truth; M3: free/not-free pixel disagreement inside the "
              "plan's free-space bounding box; room recall / precision: shares of the ground truth's / the "
              "final map's rooms matched one-to-one at IoU ≥ 0.5 (–: the final map has no rooms); "
              "coverage: share of room area observed."]
    return "\n".join(lines) + "\n"


def write_csv(rows: list[dict], path: Path, mode: str = "grid") -> None:
    """``episodes.csv``: :data:`CSV_FIELDS` per row (an undefined metric: an empty cell)."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({"mode": mode, **r})
