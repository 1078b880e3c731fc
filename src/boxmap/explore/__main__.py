"""``python -m boxmap.explore``: run one exploration episode and write its JSON and progression PNG.

The strategy's settings are those of ``python -m boxmap.evaluate``: ``conf/strategy/<name>.yaml`` (with
``conf/mapping/`` and ``conf/refine/`` for the graph strategies), changed with ``--set KEY=VALUE``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import torch
from omegaconf import OmegaConf

from boxmap import cli
from boxmap.configs import eval_views
from boxmap.errors import BoxMapError, PoseError
from boxmap.explore.batch import final_memory_bytes, final_rooms
from boxmap.explore.episode import ExploreConfig, run_episode
from boxmap.explore.figures import progression_fig4
from boxmap.explore.metrics import episode_metrics
from boxmap.explore.settings import conf_settings
from boxmap.explore.strategies import CLASSES, NEEDS_MODEL, STRATEGIES, TopoStrategy, final_map, make_strategy
from boxmap.explore.strategies.views import MODES
from boxmap.mapping.predictors import ModelPredictor, load_predictor
from boxmap.model.tta import VIEWS
from boxmap.sim.robot import check_cell
from boxmap.world.plans import GENERATORS
from boxmap.world.worlds import as_world, read_world, world_name


def _parser() -> argparse.ArgumentParser:
    p = cli.parser(
        "python -m boxmap.explore",
        "Run one exploration episode on a floorplan; write OUT/episode.json and OUT/progression.png.",
    )
    p.add_argument(
        "--plan", help="plan file of any supported format, or an occupancy map (ROS map_server YAML) "
        "(default: a generated plan, --plan-seed)"
    )
    p.add_argument(
        "--plan-seed", type=int, default=0, help="seed of the generated plan when --plan is absent"
    )
    p.add_argument("--rooms", type=int, default=5, help="rooms of the generated plan when --plan is absent")
    p.add_argument("--generator", default="home", choices=sorted(GENERATORS),
                   help="generator of the plan when --plan is absent: RPLAN-like homes, apartments of "
                        "small rooms or offices")
    p.add_argument("--strategy", choices=STRATEGIES, default="frontier", help="exploration strategy")
    p.add_argument("--mode", choices=MODES, help="graph strategies: paper | compact | grid (default: the "
                   "group's, grid; docs/design.md)")
    p.add_argument("--seed", type=int, default=0, help="seed of the start pose and the sensor noise")
    p.add_argument("--start", nargs="+", metavar="ROW,COL",
                   help="start cell: ROW,COL or ROW COL (default: a random free cell)")
    p.add_argument("--max-updates", type=int, default=60, help="cap on measurement updates (scaled up for "
                   "worlds larger than a home: ExploreConfig.caps_for)")
    p.add_argument("--max-steps", type=int, default=5000, help="cap on steps (pixels traversed; scaled as "
                   "--max-updates)")
    p.add_argument("--lam", type=float, help="frontier: reward weight of the information gain "
                   "(default: conf/strategy/frontier.yaml)")
    p.add_argument("--noise", type=float, default=0.0, help="laser range noise std, metres")
    p.add_argument("--miss-prob", type=float, default=0.0,
                   help="probability that a laser beam gives no return")
    p.add_argument("--odom-noise", type=float, default=0.0,
                   help="odometry drift: translation error std as a fraction of the distance driven "
                   "(0.01 = 1%%; docs/noise.md)")
    p.add_argument("--weights", help="model weights or Lightning checkpoint for greedy/rh/frontier_nn/hybrid "
                   "(default: the shipped boxmap/assets/boxmap_small.pt)")
    p.add_argument("--views", type=int, choices=VIEWS,
                   help="mirror images each crop is predicted in, the boxes fused (boxmap.model.tta; "
                   "default: conf/evaluate.yaml's eval.views)")
    p.add_argument("--alpha", type=float,
                   help="graph strategies: room position between centroid (0) and entry door (1) "
                   "(default: conf/strategy/greedy.yaml)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="settings",
                   help="a strategy setting of conf/strategy/<name>.yaml, e.g. final_refine=false or "
                   "topo_kwargs.iou_match=0.4 (repeatable)")
    p.add_argument("--out", required=True, help="output directory")
    return p


def _strategy(args, predictor):
    """The strategy of ``--strategy``, its settings from ``conf/`` with ``--set``, ``--alpha``, ``--lam``."""
    over = OmegaConf.to_container(OmegaConf.from_dotlist(args.settings)) if args.settings else {}
    if args.lam is not None and args.strategy == "frontier":
        over["lam"] = args.lam
    if args.alpha is not None and issubclass(CLASSES[args.strategy], TopoStrategy):
        over["alpha"] = args.alpha
    return make_strategy(args.strategy, predictor=predictor, **conf_settings(args.strategy, over, args.mode))


def start_cell(spec: list[str] | None, world, where: str) -> tuple[int, int] | None:
    """``--start`` as a free cell of ``world``: ``["R,C"]`` or ``["R", "C"]``; a :class:`BoxMapError`
    naming ``where`` (the plan) for a cell that is malformed, outside the map or inside a wall."""
    if not spec:
        return None
    parts = [v for s in spec for v in s.split(",") if v.strip()]
    try:
        cell = tuple(int(v) for v in parts)
    except ValueError:
        cell = ()
    if len(cell) != 2:
        raise BoxMapError(f"--start {' '.join(spec)}: expected ROW,COL (two integers)")
    try:
        return check_cell(world.occupancy, cell)
    except PoseError as e:
        raise BoxMapError(f"{where}: --start {cell[0]},{cell[1]}: {e}") from None


def _predictor(args):
    if args.strategy not in NEEDS_MODEL:
        return None
    torch.set_num_threads(1)  # batch-1 inference: more threads only contend
    views = args.views if args.views is not None else eval_views()
    return ModelPredictor(load_predictor(args.weights, views=views))


def _write(out: Path, res, strategy, world) -> dict:
    """``episode.json`` and ``progression.png`` in ``out``; returns the episode's metrics."""
    out.mkdir(parents=True, exist_ok=True)
    graph, final = final_map(strategy)
    metrics = episode_metrics(res, world, final, final_rooms(strategy, graph, world),
                              final_memory_bytes(strategy, res))
    (out / "episode.json").write_text(json.dumps({**res.to_json(), "metrics": metrics}, indent=1))
    progression_fig4(res, world, out / "progression.png", final_graph=graph)
    return metrics


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    predictor = _predictor(args)  # loaded first: a missing weights file is a one-line error
    strategy = _strategy(args, predictor)  # then the settings: a misspelled one is too
    plan = read_world(args.plan) if args.plan else GENERATORS[args.generator](args.plan_seed, args.rooms)
    world = as_world(plan)
    cfg = ExploreConfig(max_updates=args.max_updates, max_steps=args.max_steps, noise_std=args.noise,
                        miss_prob=args.miss_prob, odom_noise=args.odom_noise)
    start = start_cell(args.start, world, args.plan or f"generated plan {plan.name}")
    name = world_name(args.plan or "", plan)
    res = run_episode(world, strategy, seed=args.seed, start=start, config=cfg, plan_name=name)
    out = Path(args.out)
    metrics = _write(out, res, strategy, world)
    rooms = "" if metrics["room_recall"] is None else \
        f"room recall {metrics['room_recall']:.3f}, room precision {metrics['room_precision']:.3f}, "
    print(
        f"{res.strategy}: {res.steps} steps, {res.updates} updates, free coverage {res.coverage:.1%}, "
        f"SSIM {metrics['ssim']:.3f}, Hamming {metrics['hamming']:.1%}, {rooms}"
        f"coverage {metrics['coverage']:.3f}, "
        f"stop {res.stop_reason} -> {out}/episode.json, {out}/progression.png"
    )
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
