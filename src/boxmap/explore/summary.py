"""Means, ratios and Table I's markdown over the rows of an exploration evaluation."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from boxmap.explore.strategies import LABELS, MEMORY_CLASS

METRICS = ("steps", "updates", "memory_bytes", "ssim", "hamming", "success")
CSV_FIELDS = ("plan", "plan_index", "start_index", "seed", "strategy", *METRICS, "coverage", "stop_reason",
              "distance_m", "wall_s")


def summarize(rows: list[dict], strategies, n_plans: int, n_starts: int) -> dict:
    """The ``summary.json`` object: per-strategy means over ``rows``."""
    out = {}
    for s in strategies:
        rs = [r for r in rows if r["strategy"] == s]
        entry = {m: (float(np.mean([float(r[m]) for r in rs])) if rs else None) for m in METRICS}
        entry["episodes"] = len(rs)
        out[s] = entry
    return {"strategies": out, "plans": int(n_plans), "n_starts": int(n_starts)}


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
        out["std"][s] = {m: float(np.std([float(r[m]) for r in rs])) if rs else None for m in METRICS}
        reasons: dict[str, int] = {}
        for r in rs:
            reasons[r["stop_reason"]] = reasons.get(r["stop_reason"], 0) + 1
        out["stop_reasons"][s] = reasons
    return out


def table_markdown(summary: dict, det: dict | None = None) -> str:
    """Table I's layout: one row per strategy, R1, R2, M1, M2, M3 (and success)."""

    lines = [
        f"Exploration on {summary['plans']} plans x {summary['n_starts']} starts "
        "(means; down arrows: smaller is better).",
        "",
        "| | R1 steps ↓ | R2 updates ↓ | M1 memory ↓ | M2 SSIM ↑ | M3 Hamming ↓ | success ↑ | episodes |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s, v in summary["strategies"].items():
        if not v["episodes"]:
            lines.append(f"| {LABELS.get(s, s)} | – | – | {MEMORY_CLASS.get(s, '')} | – | – | – | 0 |")
            continue
        lines.append(
            f"| {LABELS.get(s, s)} | {v['steps']:.1f} | {v['updates']:.2f} | "
            f"{MEMORY_CLASS.get(s, '')} ({v['memory_bytes']:.0f} B) | {v['ssim']:.3f} | "
            f"{100 * v['hamming']:.1f}% | {v['success']:.3f} | {v['episodes']} |"
        )
    if det and det.get("ratios"):
        lines += ["", "Step ratios: " + ", ".join(f"{k} = {v:.3f}" for k, v in det["ratios"].items())]
    lines += ["", "M = room boxes, N = map side in pixels. M2: SSIM of the final TSDF (γ = 4 px, 7x7 window, "
              "data range 2) against the ground truth; M3: free/not-free pixel disagreement inside the "
              "plan's free-space bounding box; success: share of room area observed."]
    return "\n".join(lines) + "\n"


def write_csv(rows: list[dict], path: Path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
