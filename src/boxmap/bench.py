"""``python -m boxmap.bench {sim,plan,model,data}``: speed benchmarks, one JSON object on stdout.

Ratios are measured side by side in one run (the reference is timed in the same process on the same
inputs), because these machines are shared and absolute numbers drift.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Sequence

from boxmap import cli
from boxmap.benches.data import bench_data
from boxmap.benches.model import bench_model
from boxmap.benches.pathing import bench_plan
from boxmap.benches.sim import bench_sim
from boxmap.world.formats import read_plan
from boxmap.world.generate import generate
from boxmap.world.raster import rasterize


def main(argv: Sequence[str] | None = None) -> int:
    p = cli.parser("python -m boxmap.bench", "Speed benchmarks; print one JSON object.")
    sub = p.add_subparsers(dest="what", required=True)
    s = sub.add_parser(
        "sim",
        help="laser scans per second (local map included) beside a plain per-ray reference",
        formatter_class=p.formatter_class,
    )
    s.add_argument("--plan", help="plan file of any supported format (default: generated seed 0)")
    s.add_argument("--beams", type=int, default=360)
    s.add_argument("--range", type=float, default=9.0, dest="max_range", help="metres")
    s.add_argument("--seconds", type=float, default=2.0, help="time spent on each side")
    q = sub.add_parser(
        "plan",
        help="A* milliseconds beside skimage's MCP_Geometric on a 256x256 map",
        formatter_class=p.formatter_class,
    )
    q.add_argument("--size", type=int, default=256)
    q.add_argument("--seed", type=int, default=0)
    m = sub.add_parser(
        "model",
        help="parameters, CPU latency (batch 1, 1 thread), training step (batch 32, 2 threads)",
        formatter_class=p.formatter_class,
    )
    m.add_argument("--models", nargs="+", default=["small", "paper"], help="model configs (conf/model)")
    m.add_argument("--batch", type=int, default=32, help="training batch size")
    d = sub.add_parser(
        "data",
        help="samples/s of one streaming worker, of shard reading, and consumed by training",
        formatter_class=p.formatter_class,
    )
    d.add_argument("--seconds", type=float, default=3.0, help="streaming time (shard reading: half)")
    d.add_argument("--batch", type=int, default=16, help="training batch size")
    d.add_argument("--threads", type=int, default=2, help="torch threads of the training steps")
    d.add_argument("--model", default="small", help="model config (conf/model) of the training steps")
    args = p.parse_args(argv)
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

    if args.what == "sim":

        if args.plan:

            plan = read_plan(args.plan)
        else:

            plan = generate(0, 5)
        world = rasterize(plan)
        res = bench_sim(
            world.occupancy,
            None,
            beams=args.beams,
            max_range=args.max_range,
            resolution=world.spec.resolution,
            seconds=args.seconds,
        )
        res = {"plan": plan.name, "grid": list(world.occupancy.shape), **res}
    elif args.what == "plan":

        res = bench_plan(size=args.size, seed=args.seed)
    elif args.what == "data":

        res = bench_data(seconds=args.seconds, batch=args.batch, threads=args.threads, model=args.model)
    else:

        res = bench_model(tuple(args.models), train_batch=args.batch)
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
