"""``python -m boxmap.evaluation.paired``: is one run's mean really above another's? Two evaluations of the
same episodes compared pair by pair.

Both ``episodes.csv`` files (``python -m boxmap.evaluate ... out=DIR``) must hold the same episodes (plan,
start) for the strategy compared. Episodes of one plan share its rooms, so the confidence interval comes
from a bootstrap over plans (every start of a drawn plan is drawn with it), not over episodes. Example::

    python -m boxmap.evaluation.paired runs/eval/network/episodes.csv runs/eval/oracle/episodes.csv

prints one JSON line: both means, their ratio ``a / b`` and difference ``a - b`` with 95% intervals, and
the share of episodes where ``a`` is below ``b``.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from boxmap import cli
from boxmap.errors import BoxMapError


def read_episodes(path: str | Path, strategy: str, metric: str) -> dict[tuple[str, str], float]:
    """``{(plan, start_index): value}`` of ``metric`` for ``strategy`` in an ``episodes.csv``."""
    path = Path(path)
    with path.open(newline="") as f:
        rows = [r for r in csv.DictReader(f) if r.get("strategy") == strategy]
    if not rows:
        raise BoxMapError(f"{path}: no episode of strategy {strategy!r}")
    if metric not in rows[0]:
        raise BoxMapError(f"{path}: no column {metric!r} (columns: {', '.join(rows[0])})")
    try:
        return {(r["plan"], r["start_index"]): float(r[metric]) for r in rows}
    except ValueError as e:
        raise BoxMapError(f"{path}: {metric} is not a number ({e})") from None


def compare(a: dict, b: dict, n_boot: int = 10000, seed: int = 0) -> dict:
    """Means of ``a`` and ``b`` over their common episodes, the ratio and difference of the means with
    95% intervals from a bootstrap over plans, and the share of episodes with ``a < b``."""
    if set(a) != set(b):
        raise BoxMapError(f"the two runs hold different episodes ({len(set(a) ^ set(b))} not in both)")
    plans = sorted({p for p, _ in a})
    sums = np.array([[sum(v[k] for k in v if k[0] == p) for v in (a, b)] for p in plans])
    counts = np.array([sum(1 for k in a if k[0] == p) for p in plans], float)
    draw = np.random.default_rng(seed).integers(0, len(plans), (n_boot, len(plans)))
    mean_a, mean_b = (sums[draw, i].sum(1) / counts[draw].sum(1) for i in (0, 1))
    ma, mb = sums[:, 0].sum() / counts.sum(), sums[:, 1].sum() / counts.sum()
    ci = lambda x: [round(float(q), 4) for q in np.percentile(x, [2.5, 97.5])]  # noqa: E731
    return {
        "episodes": len(a), "plans": len(plans), "mean_a": round(ma, 4), "mean_b": round(mb, 4),
        "ratio": round(ma / mb, 4), "ratio_ci95": ci(mean_a / mean_b),
        "difference": round(ma - mb, 4), "difference_ci95": ci(mean_a - mean_b),
        "a_below_b": round(float(np.mean([a[k] < b[k] for k in a])), 4),
    }


def build_parser() -> argparse.ArgumentParser:
    p = cli.parser("python -m boxmap.evaluation.paired",
                   "Compare two evaluations of the same episodes: means, their ratio and difference with "
                   "95% intervals (bootstrap over plans), and the share of episodes where A is below B.")
    p.add_argument("a", help="episodes.csv of run A")
    p.add_argument("b", help="episodes.csv of run B (the same plans and starts)")
    p.add_argument("--strategy", default="greedy", help="strategy compared")
    p.add_argument("--metric", default="steps", help="episodes.csv column compared")
    p.add_argument("--boot", type=int, default=10000, help="bootstrap draws")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    a = read_episodes(args.a, args.strategy, args.metric)
    b = read_episodes(args.b, args.strategy, args.metric)
    print(json.dumps({"metric": args.metric, "strategy": args.strategy, **compare(a, b, args.boot)}))
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
