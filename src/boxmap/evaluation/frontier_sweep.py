"""``python -m boxmap.evaluation.frontier_sweep``: tune the frontier baseline (C3) on validation plans.

Every combination of ``--lams`` x ``--sizes`` (``min_frontier``) x ``--gains`` runs the frontier strategy
on the same plans and starts (:func:`boxmap.explore.batch.evaluate_plans`, the other settings from
``conf/strategy/frontier.yaml``, the episode caps from ``conf/evaluate.yaml``'s ``eval.explore``). The
chosen setting is the one with the fewest mean steps among those whose mean coverage (share of the
ground-truth room area observed) is at least ``--target``; with none there, the best-covering one.
Tuning reads validation (or training) plans only: the test split is refused. Example::

    python -m boxmap.evaluation.frontier_sweep --n-plans 20 --n-starts 2 --out runs/sweep/frontier

Writes ``OUT/sweep.json`` (``{"settings": .., "rows": [{"gain", "lam", "min_frontier", "steps",
"coverage", "coverage_min", "updates", "episodes", "meets_target"}], "chosen": row}``) and ``OUT/sweep.md``
(the same as a markdown table, the chosen row in bold), and prints the table.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf
from tqdm import tqdm

from boxmap import cli
from boxmap.configs import compose
from boxmap.errors import BoxMapError
from boxmap.explore.batch import evaluate_plans
from boxmap.explore.settings import conf_settings
from boxmap.world.plans import load_plans

TUNING_SPLITS = ("val", "train")
"""Splits a sweep may read (never the test split)."""


def build_parser() -> argparse.ArgumentParser:
    p = cli.parser("python -m boxmap.evaluation.frontier_sweep",
                   "Sweep the frontier baseline's lambda and minimum frontier size on validation plans.")
    p.add_argument("--lams", type=float, nargs="+", default=[0.0, 0.02, 0.05, 0.1, 0.2, 0.5])
    p.add_argument("--sizes", type=int, nargs="+", default=[2, 3, 5, 8], help="min_frontier values")
    p.add_argument("--gains", nargs="+", default=["visible"], choices=["visible", "disk"])
    p.add_argument("--split", default="val", help=f"one of {', '.join(TUNING_SPLITS)}")
    p.add_argument("--n-plans", type=int, default=20)
    p.add_argument("--n-starts", type=int, default=2)
    p.add_argument("--n-rooms", type=int, default=5)
    p.add_argument("--plans", default=None, help="a folder of plan files instead of generated plans")
    p.add_argument("--target", type=float, default=0.98, help="least mean coverage of a chosen setting")
    p.add_argument("--seed", type=int, default=0, help="base of the start seeds")
    p.add_argument("--out", default="runs/sweep/frontier")
    p.add_argument("--no-progress", action="store_true")
    return p


def coverage_of(row: dict) -> float:
    """The share of ground-truth room area observed: ``success`` (its old name) where a row has it."""
    return float(row["success"] if "success" in row else row["coverage"])


def sweep_row(rows: list[dict], gain: str, lam: float, size: int, target: float) -> dict:
    cov = np.array([coverage_of(r) for r in rows])
    return {"gain": gain, "lam": lam, "min_frontier": size,
            "steps": float(np.mean([r["steps"] for r in rows])), "coverage": float(cov.mean()),
            "coverage_min": float(cov.min()), "updates": float(np.mean([r["updates"] for r in rows])),
            "episodes": len(rows), "meets_target": bool(cov.mean() >= target)}


def choose(rows: list[dict]) -> dict:
    """Fewest steps among the rows meeting the target; else the highest coverage (then fewest steps)."""
    ok = [r for r in rows if r["meets_target"]]
    if ok:
        return min(ok, key=lambda r: (r["steps"], -r["coverage"]))
    return max(rows, key=lambda r: (r["coverage"], -r["steps"]))


def table_markdown(rows: list[dict], chosen: dict, settings: dict) -> str:
    head = (f"Frontier baseline (C3) sweep: {settings['n_plans']} {settings['split']} plans x "
            f"{settings['n_starts']} starts; chosen: fewest steps at mean coverage >= "
            f"{settings['target']}.\n\n")
    lines = ["| gain | λ | min frontier | steps | coverage | min coverage | updates |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        cells = [r["gain"], f"{r['lam']:g}", str(r["min_frontier"]), f"{r['steps']:.1f}",
                 f"{r['coverage']:.4f}", f"{r['coverage_min']:.3f}", f"{r['updates']:.2f}"]
        if r is chosen:
            cells = [f"**{c}**" for c in cells]
        lines.append("| " + " | ".join(cells) + " |")
    return head + "\n".join(lines) + "\n"


def run_sweep(lams, sizes, gains=("visible",), split: str = "val", n_plans: int = 20, n_starts: int = 2,
              n_rooms: int = 5, plans_dir=None, target: float = 0.98, seed: int = 0, out=None,
              progress: bool = True) -> dict:
    """The sweep (module docstring) -> ``{"settings", "rows", "chosen"}``; written into ``out`` if given."""
    if split not in TUNING_SPLITS:
        raise BoxMapError(f"a sweep tunes on {' or '.join(TUNING_SPLITS)} plans, not {split!r}")
    plans = load_plans(plans_dir, n_plans, n_rooms, split)
    explore = OmegaConf.to_container(compose("evaluate").eval.explore, resolve=True)
    combos = list(itertools.product(gains, lams, sizes))
    rows = []
    bar = tqdm(combos, desc="frontier sweep", disable=not progress, dynamic_ncols=True)
    for gain, lam, size in bar:
        bar.set_postfix_str(f"{gain} lam={lam:g} size={size}")
        kw = conf_settings("frontier", {"lam": float(lam), "min_frontier": int(size), "gain": gain})
        eps, _, _ = evaluate_plans(plans, ["frontier"], n_starts, None, explore=explore,
                                   strategy_kwargs={"frontier": kw}, base_seed=seed, progress=False,
                                   figures=False)
        rows.append(sweep_row(eps, gain, float(lam), int(size), target))
    chosen = choose(rows)
    settings = {"split": split, "n_plans": len(plans), "n_starts": n_starts, "n_rooms": n_rooms,
                "plans": plans_dir, "target": target, "seed": seed, "explore": explore}
    result = {"settings": settings, "rows": rows, "chosen": chosen}
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "sweep.json").write_text(json.dumps(result, indent=1))
        (out / "sweep.md").write_text(table_markdown(rows, chosen, settings))
    return result


def main(argv: Sequence[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    res = run_sweep(a.lams, a.sizes, a.gains, a.split, a.n_plans, a.n_starts, a.n_rooms, a.plans, a.target,
                    a.seed, a.out, progress=not a.no_progress)
    print(table_markdown(res["rows"], res["chosen"], res["settings"]))
    print(f"wrote {a.out}/sweep.json, {a.out}/sweep.md")
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
