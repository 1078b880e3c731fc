"""``python -m boxmap.bench {sim,pathing,model,data,decide,explore,resume}``: speed benchmarks, one JSON
object on stdout (``resume``: the kill / resume check of :mod:`boxmap.benches.resume`).

``plan`` is the old name of ``pathing`` (A* path planning) and still works.
Ratios are measured side by side in one run (the reference is timed in the same process on the same
inputs), because these machines are shared and absolute numbers drift.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from boxmap import cli
from boxmap.benches.data import bench_data
from boxmap.benches.decide import bench_decide
from boxmap.benches.explore import bench_explore
from boxmap.benches.model import PRECISIONS, bench_model
from boxmap.benches.pathing import bench_plan
from boxmap.benches.resume import bench_resume
from boxmap.benches.sim import bench_sim
from boxmap.errors import BoxMapError
from boxmap.world.formats import read_plan
from boxmap.world.generate import generate
from boxmap.world.plans import plan_files
from boxmap.world.raster import rasterize
from boxmap.world.worlds import as_world, read_world, world_name

DECIDE_MODELS_HELP = ("small: the shipped weights; another conf/model name: an untrained net, timing only; "
                      "NAME@V: each crop predicted in V mirror images, fused (eval.views), e.g. small@8")


def build_parser() -> argparse.ArgumentParser:
    """The parser of every benchmark's arguments (one sub-command each)."""
    p = cli.parser("python -m boxmap.bench", "Speed benchmarks; print one JSON object.")
    sub = p.add_subparsers(dest="what", required=True)

    def add(name: str, text: str, aliases: Sequence[str] = ()) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=text, aliases=list(aliases), formatter_class=p.formatter_class)

    s = add("sim", "laser scans per second (local map included) beside a plain per-ray reference")
    s.add_argument("--plan", help="plan file of any supported format (default: generated seed 0)")
    s.add_argument("--beams", type=int, default=360)
    s.add_argument("--range", type=float, default=9.0, dest="max_range", help="metres")
    s.add_argument("--seconds", type=float, default=2.0, help="time spent on each side")
    q = add("pathing", "A* milliseconds beside skimage's MCP_Geometric on a 256x256 map", aliases=["plan"])
    q.add_argument("--size", type=int, default=256)
    q.add_argument("--seed", type=int, default=0)
    m = add("model", "parameters, CPU latency (batch 1, 1 thread), training step (batch 32, 2 threads)")
    m.add_argument("--models", nargs="+", default=["small", "paper"], help="model configs (conf/model), "
                   "each with optional overrides after commas, e.g. small,model.net.door_map=false")
    m.add_argument("--batch", type=int, default=32, help="training batch size")
    m.add_argument("--precisions", nargs="+", default=["32-true", "bf16-mixed"], choices=PRECISIONS,
                   help="training-step precisions (trainer.precision) timed side by side")
    d = add("data", "samples/s of one streaming worker, of shard reading, and consumed by training")
    d.add_argument("--seconds", type=float, default=3.0, help="streaming time (shard reading: half)")
    d.add_argument("--batch", type=int, default=16, help="training batch size")
    d.add_argument("--threads", type=int, default=2, help="torch threads of the training steps")
    d.add_argument("--model", default="small", help="model config (conf/model) of the training steps")
    g = add("decide", "ms per update from scan to goal of the graph strategies, by part (1 torch thread)")
    g.add_argument("--strategies", nargs="+", default=["greedy", "rh"], help="graph strategies to time")
    g.add_argument("--modes", nargs="+", default=["paper", "compact", "grid"], help="graph strategy modes")
    g.add_argument("--models", nargs="+", default=["small", "paper"], help=DECIDE_MODELS_HELP)
    g.add_argument("--rooms", type=int, nargs="+", default=[5, 12], help="generated plans of these sizes")
    g.add_argument("--data", default="../shared/data",
                   help="folder whose houseexpo/ and rplan/ give the largest real plan (skipped if absent)")
    g.add_argument("--seeds", type=int, nargs="+", default=[0, 1], help="episode seeds per plan")
    g.add_argument("--kwargs", default="{}", help="strategy keywords as JSON, e.g. '{\"alpha\": 0.6}'")
    r = add("resume", "kill / resume check: a tiny smoke training stopped --kills times, resumed, compared")
    r.add_argument("--steps", type=int, default=300, help="training steps of the run")
    r.add_argument("--kills", type=int, default=5, help="stops at random steps, each resumed")
    r.add_argument("--every", type=int, default=10, help="checkpoint every N steps")
    r.add_argument("--workers", type=int, default=0, help="DataLoader workers of the stream")
    r.add_argument("--signals", nargs="+", default=["SIGKILL"], choices=["SIGKILL", "SIGTERM", "SIGINT"],
                   help="the stops' signals, in turn")
    r.add_argument("--seed", type=int, default=0, help="draws the kill steps")
    r.add_argument("--out", help="keep the runs in this folder (default: a temporary one)")
    e = add("explore", "ms per update and per step of whole episodes against world size: a generated "
            "plan beside --plan")
    e.add_argument("--plan", help="plan file or occupancy map (ROS map_server YAML) to time beside the "
                   "reference plan")
    e.add_argument("--rooms", type=int, default=5, help="rooms of the generated reference plan (seed 0)")
    e.add_argument("--strategies", nargs="+", default=["greedy", "frontier"],
                   help="strategies to time (conf/strategy/ names)")
    e.add_argument("--mode", default="paper", help="graph strategies' mode (paper | compact | grid)")
    e.add_argument("--seed", type=int, default=0, help="episode seed (start cell)")
    e.add_argument("--repeats", type=cli.positive_int, default=3,
                   help="timed runs of each episode at least; the run of median ms per update is reported")
    e.add_argument("--min-seconds", type=float, default=2.0,
                   help="run each episode again until its runs add up to this (a short one is timed often)")
    return p


def largest_real_plan(data: str | None):
    """``(name, Raster)`` of the largest readable HouseExpo or RPLAN plan (grid cells) under ``data``, or
    None when there is none."""
    best = None
    for sub in ("houseexpo/json", "rplan/houseganpp_json"):
        folder = Path(data or "") / sub
        if not data or not folder.is_dir():
            continue
        for f in plan_files(folder):
            try:
                world = rasterize(read_plan(f))
            except (BoxMapError, ValueError):
                continue
            if best is None or world.occupancy.size > best[1].occupancy.size:
                best = (f"{sub.split('/')[0]}/{f.stem}", world)
    return best


def run_decide(args: argparse.Namespace) -> dict:
    """The decision-latency benchmark on generated plans (seed 0) of ``--rooms`` rooms and the largest
    real plan."""
    try:
        kw = json.loads(args.kwargs)
    except ValueError as e:
        raise BoxMapError(f"--kwargs is not JSON: {e}") from None
    worlds = {f"generated-{n}-rooms": rasterize(generate(0, n)) for n in args.rooms}
    real = largest_real_plan(args.data)
    if real is not None:
        worlds[f"largest-real:{real[0]}"] = real[1]
    res = bench_decide(worlds, tuple(args.strategies), tuple(args.models), tuple(args.seeds), kw,
                       modes=tuple(args.modes))
    return {"threads": 1, "seeds": args.seeds, "strategy_kwargs": kw,
            "real_plans": "found" if real is not None else f"skipped ({args.data} absent)", "plans": res}


def run_explore(args: argparse.Namespace) -> dict:
    """The exploration-cost benchmark: the generated ``--rooms`` plan (seed 0) first, then ``--plan``."""
    worlds = {f"generated-{args.rooms}-rooms": rasterize(generate(0, args.rooms))}
    if args.plan:
        plan = read_world(args.plan)
        worlds[world_name(args.plan, plan)] = as_world(plan)
    return bench_explore(worlds, tuple(args.strategies), args.mode, args.seed, repeats=args.repeats,
                         min_seconds=args.min_seconds)


def run_sim(args: argparse.Namespace) -> dict:
    """The laser benchmark on ``--plan`` (default: the generated plan of seed 0, five rooms)."""
    plan = read_plan(args.plan) if args.plan else generate(0, 5)
    world = rasterize(plan)
    res = bench_sim(
        world.occupancy,
        None,
        beams=args.beams,
        max_range=args.max_range,
        resolution=world.spec.resolution,
        seconds=args.seconds,
    )
    return {"plan": plan.name, "grid": list(world.occupancy.shape), **res}


BENCHES = {
    "sim": run_sim,
    "pathing": lambda a: bench_plan(size=a.size, seed=a.seed),
    "plan": lambda a: bench_plan(size=a.size, seed=a.seed),
    "data": lambda a: bench_data(seconds=a.seconds, batch=a.batch, threads=a.threads, model=a.model),
    "model": lambda a: bench_model(tuple(a.models), train_batch=a.batch, precisions=tuple(a.precisions)),
    "decide": run_decide,
    "resume": lambda a: bench_resume(a.steps, a.kills, a.every, a.workers, a.signals, a.seed, a.out),
    "explore": run_explore,
}
"""Sub-command -> ``(parsed arguments) -> result dict``."""


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    print(json.dumps(BENCHES[args.what](args)))
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
