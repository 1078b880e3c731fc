"""``python -m boxmap.explore``: run one exploration episode and write its JSON and progression PNG."""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path

from boxmap import cli

STRATEGIES = ("frontier",)


def main(argv: Sequence[str] | None = None) -> int:
    p = cli.parser(
        "python -m boxmap.explore",
        "Run one exploration episode on a floorplan; write OUT/episode.json and OUT/progression.png.",
    )
    p.add_argument(
        "--plan", help="plan file of any supported format (default: a generated plan, --plan-seed)"
    )
    p.add_argument(
        "--plan-seed", type=int, default=0, help="seed of the generated plan when --plan is absent"
    )
    p.add_argument("--rooms", type=int, default=5, help="rooms of the generated plan when --plan is absent")
    p.add_argument("--strategy", choices=STRATEGIES, default="frontier", help="exploration strategy")
    p.add_argument("--seed", type=int, default=0, help="seed of the start pose and the sensor noise")
    p.add_argument("--start", type=int, nargs=2, metavar=("ROW", "COL"), help="start cell (default: random)")
    p.add_argument("--max-updates", type=int, default=60, help="cap on measurement updates")
    p.add_argument("--max-steps", type=int, default=5000, help="cap on steps (pixels traversed)")
    p.add_argument("--lam", type=float, default=0.05, help="frontier reward weight of the information gain")
    p.add_argument("--noise", type=float, default=0.0, help="laser range noise std, metres")
    p.add_argument("--out", required=True, help="output directory")
    args = p.parse_args(argv)

    from boxmap.explore.episode import ExploreConfig, run_episode
    from boxmap.explore.plots import progression_figure
    from boxmap.explore.strategies.frontier import FrontierStrategy
    from boxmap.world.raster import rasterize

    if args.plan:
        from boxmap.world.formats import read_plan

        plan = read_plan(args.plan)
    else:
        from boxmap.world.generate import generate

        plan = generate(args.plan_seed, args.rooms)
    world = rasterize(plan)
    cfg = ExploreConfig(max_updates=args.max_updates, max_steps=args.max_steps, noise_std=args.noise)
    strategy = FrontierStrategy(lam=args.lam)
    start = tuple(args.start) if args.start else None
    res = run_episode(world, strategy, seed=args.seed, start=start, config=cfg, plan_name=plan.name)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "episode.json").write_text(json.dumps(res.to_json(), indent=1))
    progression_figure(res, world, out / "progression.png")
    print(
        f"{res.strategy}: {res.steps} steps, {res.updates} updates, coverage {res.coverage:.1%}, "
        f"stop {res.stop_reason} -> {out}/episode.json, {out}/progression.png"
    )
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
