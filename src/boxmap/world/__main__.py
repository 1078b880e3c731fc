"""``python -m boxmap.world``: generate, render and convert floorplans."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from boxmap import cli
from boxmap.world.formats import read_plan, write_plan
from boxmap.world.generate import generate
from boxmap.world.render import render_plan


def build_parser() -> argparse.ArgumentParser:
    """The parser with one subcommand per action, each dispatching to its ``_cmd_*`` function."""
    p = cli.parser("python -m boxmap.world", "Generate, render and convert floorplans.")
    sub = p.add_subparsers(dest="cmd", required=True)

    g = sub.add_parser(
        "generate",
        help="write a procedural RPLAN-like plan",
        description="Write a procedural RPLAN-like plan, deterministic by seed.",
        formatter_class=p.formatter_class,
    )
    g.add_argument("--seed", type=int, default=0, help="RNG seed: the same seed gives the same plan")
    g.add_argument("--rooms", type=int, default=5, help="number of rooms (3-10)")
    g.add_argument("--max-extent", type=float, default=16.8, help="largest footprint side in metres")
    g.add_argument("--format", choices=["native", "houseexpo"], default="native", help="output format")
    g.add_argument("--out", required=True, help="output JSON path")
    g.add_argument("--png", help="also render the plan to this PNG")
    g.set_defaults(run=_cmd_generate)

    r = sub.add_parser(
        "render",
        help="render any supported plan file to PNG",
        description="Render a plan (native JSON, HouseExpo JSON, House-GAN++ JSON, RPLAN PNG, R2V txt; "
        "detected by extension and content) to PNG.",
        formatter_class=p.formatter_class,
    )
    r.add_argument("plan", help="plan file")
    r.add_argument("--out", required=True, help="output PNG path")
    r.add_argument("--resolution", type=float, default=0.14, help="metres per pixel of the picture")
    r.set_defaults(run=_cmd_render)

    c = sub.add_parser(
        "convert",
        help="convert any supported plan file to native or HouseExpo JSON",
        description="Convert a plan file of any supported format to our JSON (or HouseExpo JSON).",
        formatter_class=p.formatter_class,
    )
    c.add_argument("src", help="input plan file")
    c.add_argument("dst", help="output JSON path")
    c.add_argument("--format", choices=["native", "houseexpo"], default="native", help="output format")
    c.set_defaults(run=_cmd_convert)

    i = sub.add_parser(
        "info", help="print a plan's rooms and doors as JSON", formatter_class=p.formatter_class
    )
    i.add_argument("plan", help="plan file")
    i.set_defaults(run=_cmd_info)
    return p


def _cmd_generate(args: argparse.Namespace) -> None:
    plan = generate(args.seed, args.rooms, max_extent=args.max_extent)
    write_plan(plan, args.out, format=args.format)
    if args.png:
        render_plan(plan, args.png)
    print(f"wrote {args.out}: {len(plan.rooms)} rooms, {len(plan.doors)} doors")


def _cmd_render(args: argparse.Namespace) -> None:
    plan = read_plan(args.plan)
    render_plan(plan, args.out, resolution=args.resolution)
    print(f"wrote {args.out}")


def _cmd_convert(args: argparse.Namespace) -> None:
    plan = read_plan(args.src)
    write_plan(plan, args.dst, format=args.format)
    print(f"wrote {args.dst}: {len(plan.rooms)} rooms, {len(plan.doors)} doors")


def _cmd_info(args: argparse.Namespace) -> None:
    plan = read_plan(args.plan)
    info = {
        "name": plan.name,
        "rooms": [{"category": rm.category, "boxes": [b.as_tuple() for b in rm.boxes]} for rm in plan.rooms],
        "doors": [{"box": d.box.as_tuple(), "rooms": list(d.rooms)} for d in plan.doors],
        "meta": plan.meta,
    }
    json.dump(info, sys.stdout, indent=1, default=str)
    print()


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    args.run(args)
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
