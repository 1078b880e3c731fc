"""``python -m boxmap.evaluation.error_analysis``: why the network's map misses rooms the ground-truth boxes
find, episode by episode (classes: :mod:`boxmap.evaluation.room_errors`).

Greedy runs every episode twice with the settings of ``conf/evaluate.yaml`` and the overrides given
(default: ``eval.split=val eval.mode=paper eval.n_plans=10``): with the network and with ground-truth
boxes, on the same plans and starts. Each ground-truth room and door of the network's final map is put in
one class; the steps the network run saves or adds are set against the rooms it misses. Example::

    python -m boxmap.evaluation.error_analysis --out runs/errors/val-paper eval.n_plans=20

Writes ``OUT/errors.json`` (per episode: steps of both runs, room and door classes, phantoms, stop
reasons; totals), ``OUT/errors.md`` (the totals as a table), ``OUT/worst.png`` (the worst episodes by
room recall) and ``OUT/worst_whole.png`` (the lowest final-map SSIM among the episodes that found every
room).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf
from tqdm import tqdm

from boxmap import cli
from boxmap.configs import compose
from boxmap.evaluation.error_figure import worst_figure
from boxmap.evaluation.room_errors import (
    DOOR_CLASSES,
    ROOM_CLASSES,
    count,
    door_classes,
    doors_seen,
    room_classes,
)
from boxmap.evaluation.run import plans_of, strategy_kwargs_of
from boxmap.explore.batch import make_predictor, run_one
from boxmap.explore.metrics import graph_room_masks, gt_room_masks
from boxmap.world.raster import rasterize

DEFAULTS = ["eval.split=val", "eval.mode=paper", "eval.n_plans=10"]
RUNS = ("network", "ground truth")


def _door_boxes(graph) -> np.ndarray:
    return np.array([d.box for d in graph.doors.values()], dtype=np.float64).reshape(-1, 4)


def analyse_episode(world, runs: dict) -> dict:
    """Classes of one episode's network final map against the ground truth, and both runs' numbers."""
    net_row, net_res, net_graph = runs["network"]
    gt_row = runs["ground truth"][0]
    pred = graph_room_masks(net_graph, world.occupancy.shape)
    rooms, phantom = room_classes(gt_room_masks(world.room_id), pred, net_res.final_grid,
                                  doors_seen(world, net_res.final_grid))
    doors, phantom_doors = door_classes(world.door_boxes, _door_boxes(net_graph))
    return {
        "plan": net_row["plan"], "start_index": net_row["start_index"], "seed": net_row["seed"],
        "steps": {"network": net_row["steps"], "ground truth": gt_row["steps"]},
        "room_recall": {"network": net_row["room_recall"], "ground truth": gt_row["room_recall"]},
        "ssim": {"network": net_row["ssim"], "ground truth": gt_row["ssim"]},
        "stop_reason": {"network": net_row["stop_reason"], "ground truth": gt_row["stop_reason"]},
        "rooms": rooms, "phantom_rooms": phantom, "doors": doors, "phantom_doors": phantom_doors,
    }


def totals(episodes: list[dict]) -> dict:
    """Counts of every class over the episodes, and the steps and recall of both runs."""
    rooms = [c for e in episodes for c in e["rooms"]]
    doors = [c for e in episodes for c in e["doors"]]
    n = max(len(episodes), 1)
    return {
        "episodes": len(episodes),
        "rooms": count(rooms, ROOM_CLASSES), "ground_truth_rooms": len(rooms),
        "phantom_rooms": int(sum(e["phantom_rooms"] for e in episodes)),
        "doors": count(doors, DOOR_CLASSES), "ground_truth_doors": len(doors),
        "phantom_doors": int(sum(e["phantom_doors"] for e in episodes)),
        "mean_steps": {r: sum(e["steps"][r] for e in episodes) / n for r in RUNS},
        "mean_room_recall": {r: sum(e["room_recall"][r] for e in episodes) / n for r in RUNS},
        "network_shorter": int(sum(e["steps"]["network"] < e["steps"]["ground truth"] for e in episodes)),
    }


def table(t: dict) -> str:
    """The totals as markdown: room classes with shares, door classes, steps."""
    lines = ["| ground-truth rooms (network's final map) | count | share |", "|---|---|---|"]
    n = max(t["ground_truth_rooms"], 1)
    lines += [f"| {k} | {v} | {v / n:.1%} |" for k, v in t["rooms"].items()]
    lines += [f"| phantom rooms (touch no ground-truth room) | {t['phantom_rooms']} | – |", "",
              "| ground-truth doors | count | share |", "|---|---|---|"]
    nd = max(t["ground_truth_doors"], 1)
    lines += [f"| {k} | {v} | {v / nd:.1%} |" for k, v in t["doors"].items()]
    lines += [f"| phantom doors | {t['phantom_doors']} | – |", ""]
    s, r = t["mean_steps"], t["mean_room_recall"]
    lines.append(f"{t['episodes']} episodes: network {s['network']:.1f} steps at room recall "
                 f"{r['network']:.3f}; ground-truth boxes {s['ground truth']:.1f} steps at "
                 f"{r['ground truth']:.3f}; the network run is shorter in {t['network_shorter']}.")
    return "\n".join(lines) + "\n"


def run_analysis(overrides: Sequence[str], out: Path, worst: int = 4, progress: bool = True) -> dict:
    """Run both predictors on the configured plans and starts; write errors.json, errors.md, worst.png."""
    e = compose("evaluate", overrides=[*DEFAULTS, *overrides]).eval
    torch.set_num_threads(int(e.get("torch_threads", 1) or 1))
    skw = strategy_kwargs_of(e, ["greedy"])
    explore = OmegaConf.to_container(e.explore, resolve=True)
    predictors = {"network": make_predictor(e.get("weights"), float(e.threshold), "model",
                                            views=e.get("views", 1)),
                  "ground truth": make_predictor(kind="oracle")}
    plans = plans_of(e)
    tasks = [(k, name, plan, j) for k, (name, plan) in enumerate(plans) for j in range(int(e.n_starts))]
    episodes, kept = [], []
    for k, name, plan, j in tqdm(tasks, desc="episodes", disable=not progress, file=sys.stderr):
        world = rasterize(plan)
        runs = {r: run_one(world, name, k, j, "greedy", p, explore, skw, int(e.get("seed", 0)))
                for r, p in predictors.items()}
        episodes.append(analyse_episode(world, runs))
        kept.append((world, runs))
    t = totals(episodes)
    out.mkdir(parents=True, exist_ok=True)
    (out / "errors.json").write_text(json.dumps({"overrides": [*DEFAULTS, *overrides], "totals": t,
                                                 "episodes": episodes}, indent=1) + "\n")
    (out / "errors.md").write_text(table(t))
    order = sorted(range(len(episodes)), key=lambda i: (episodes[i]["room_recall"]["network"],
                                                        -episodes[i]["steps"]["ground truth"]))
    worst_figure([(episodes[i], *kept[i]) for i in order[:worst]], out / "worst.png")
    whole = sorted((i for i, e in enumerate(episodes) if e["room_recall"]["network"] == 1.0),
                   key=lambda i: episodes[i]["ssim"]["network"])
    worst_figure([(episodes[i], *kept[i]) for i in whole[:worst]], out / "worst_whole.png",
                 "Greedy, paper protocol: lowest-SSIM episodes in which the network found every room")
    return t


def build_parser() -> argparse.ArgumentParser:
    p = cli.parser("python -m boxmap.evaluation.error_analysis",
                   "Classify the rooms and doors the network's final map gets wrong against ground-truth "
                   "boxes (Greedy, both runs on the same plans and starts).")
    p.add_argument("overrides", nargs="*",
                   help=f"conf/evaluate.yaml overrides after the defaults {' '.join(DEFAULTS)}")
    p.add_argument("--out", default="runs/errors/val-paper", help="output folder")
    p.add_argument("--worst", type=int, default=4, help="episodes in worst.png")
    p.add_argument("--no-progress", action="store_true")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    t = run_analysis(args.overrides, Path(args.out), args.worst, progress=not args.no_progress)
    print(table(t))
    print(f"wrote {args.out}/errors.json, errors.md, worst.png, worst_whole.png")
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
