"""``python -m boxmap.world``: generate, render and convert floorplans and occupancy maps."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence

from boxmap import cli
from boxmap.errors import FormatError
from boxmap.world.formats import is_map_file, map_world, read_any_map, read_plan, write_map, write_plan
from boxmap.world.formats.map_world import plan_map, world_graph
from boxmap.world.formats.occupancy import YAML_SUFFIXES
from boxmap.world.generate import generate
from boxmap.world.plans import GENERATORS
from boxmap.world.render import render_plan
from boxmap.world.render_map import render_map


def build_parser() -> argparse.ArgumentParser:
    """The parser with one subcommand per action, each dispatching to its ``_cmd_*`` function."""
    p = cli.parser("python -m boxmap.world", "Generate, render and convert floorplans and occupancy maps.")
    sub = p.add_subparsers(dest="cmd", required=True)

    g = sub.add_parser(
        "generate",
        help="write a procedural RPLAN-like plan",
        description="Write a procedural RPLAN-like plan, deterministic by seed.",
        formatter_class=p.formatter_class,
    )
    g.add_argument("--seed", type=int, default=0, help="RNG seed: the same seed gives the same plan")
    g.add_argument("--rooms", type=int, default=5, help="number of rooms (3-10)")
    g.add_argument("--generator", choices=sorted(GENERATORS), default="home",
                   help="home: RPLAN-like; apartment: small rooms (closets, toilets) as in real apartments; "
                        "office: corridors lined with offices")
    g.add_argument("--max-extent", type=float, default=16.8,
                   help="largest footprint side in metres (--generator home)")
    g.add_argument("--format", choices=["native", "houseexpo"], default="native", help="output format")
    g.add_argument("--out", required=True, help="output JSON path")
    g.add_argument("--png", help="also render the plan to this PNG")
    g.set_defaults(run=_cmd_generate)

    r = sub.add_parser(
        "render",
        help="render any supported plan or map file to PNG",
        description="Render a plan (native JSON, HouseExpo JSON, House-GAN++ JSON, RPLAN PNG, R2V txt; "
        "detected by extension and content) or an occupancy map (ROS YAML, PGM, ipa "
        "NAME_gt_segmentation.png, a bare PNG with --map-resolution) to PNG. A map is drawn with its "
        "labelled rooms and the room boxes and doors of the simulator's world made from it.",
        formatter_class=p.formatter_class,
    )
    r.add_argument("plan", help="plan or map file")
    r.add_argument("--out", required=True, help="output PNG path")
    r.add_argument("--resolution", type=float, default=0.14,
                   help="metres per pixel of the picture (plans) or of the simulator's world (maps)")
    r.add_argument("--map-resolution", type=float, default=None,
                   help="metres per pixel of a bare map image (.pgm/.png without YAML); ipa default 0.05")
    r.set_defaults(run=_cmd_render)

    _convert_parser(sub, p.formatter_class)

    i = sub.add_parser(
        "info", help="print a plan's rooms and doors as JSON", formatter_class=p.formatter_class
    )
    i.add_argument("plan", help="plan or map file")
    i.add_argument("--resolution", type=float, default=0.14, help="metres per pixel of a map's world")
    i.add_argument("--map-resolution", type=float, default=None, help="metres per pixel of a bare map image")
    i.set_defaults(run=_cmd_info)
    return p


def _convert_parser(sub, formatter_class) -> None:
    """The ``convert`` subcommand: plans to JSON, plans and maps to ROS map YAML."""
    c = sub.add_parser(
        "convert",
        help="convert a plan to native or HouseExpo JSON, or a plan or map to a ROS map YAML",
        description="Convert a plan file of any supported format to our JSON (or HouseExpo JSON); or, with "
        "an output ending in .yaml, a map (ROS YAML, PGM, bare PNG, ipa NAME_gt_segmentation.png: doorway "
        "lines opened, rooms = its white regions) or a plan (rasterised) to a ROS map: YAML + trinary PGM + "
        "16-bit room-label PNG (STEM_rooms.png, 0 = no room).",
        formatter_class=formatter_class,
    )
    c.add_argument("src", help="input plan or map file")
    c.add_argument("dst", nargs="?", help="output path (.json, or .yaml for a map); or give --out")
    c.add_argument("--out", help="output path (the same as dst)")
    c.add_argument("--format", choices=["native", "houseexpo"], default="native", help="JSON output format")
    c.add_argument("--resolution", type=float, default=None,
                   help="metres per pixel of a source map image (ipa default 0.05), or of the map a plan is "
                   "rasterised to (default 0.05)")
    c.set_defaults(run=_cmd_convert)


def _cmd_generate(args: argparse.Namespace) -> None:
    if args.generator == "home":
        plan = generate(args.seed, args.rooms, max_extent=args.max_extent)
    else:
        plan = GENERATORS[args.generator](args.seed, args.rooms)
    write_plan(plan, args.out, format=args.format)
    if args.png:
        render_plan(plan, args.png)
    print(f"wrote {args.out}: {len(plan.rooms)} rooms, {len(plan.doors)} doors")


def _cmd_render(args: argparse.Namespace) -> None:
    if is_map_file(args.plan, args.map_resolution):
        m = read_any_map(args.plan, args.map_resolution)
        world = map_world(m, args.resolution)
        render_map(m, args.out, args.resolution, world)
        print(f"wrote {args.out}: {len(world.meta['room_labels'])} rooms, {len(world.door_boxes)} doors")
        return
    plan = read_plan(args.plan)
    render_plan(plan, args.out, resolution=args.resolution)
    print(f"wrote {args.out}")


def _cmd_convert(args: argparse.Namespace) -> None:
    out = args.out or args.dst
    if not out:
        raise FormatError(args.src, "no output given (dst or --out)")
    if args.resolution is not None and not (math.isfinite(args.resolution) and args.resolution > 0):
        raise FormatError(args.src, f"--resolution must be a positive finite m/px, got {args.resolution}")
    if str(out).lower().endswith(YAML_SUFFIXES):
        if is_map_file(args.src, args.resolution):
            m = read_any_map(args.src, args.resolution)
        else:
            m = plan_map(read_plan(args.src), args.resolution or 0.05)
        path = write_map(m, out)
        print(f"wrote {path}: {m.shape[1]}x{m.shape[0]} px at {m.resolution:g} m/px, {m.n_rooms} rooms")
        return
    if is_map_file(args.src, args.resolution):
        raise FormatError(args.src, f"an occupancy map converts to a .yaml map, not to {out}")
    plan = read_plan(args.src)
    write_plan(plan, out, format=args.format)
    print(f"wrote {out}: {len(plan.rooms)} rooms, {len(plan.doors)} doors")


def _cmd_info(args: argparse.Namespace) -> None:
    if is_map_file(args.plan, args.map_resolution):
        m = read_any_map(args.plan, args.map_resolution)
        info = {"name": m.name, "shape": list(m.shape), "resolution": m.resolution, "origin": list(m.origin),
                "ros_origin": list(m.ros_origin()), **world_graph(map_world(m, args.resolution))}
        json.dump(info, sys.stdout, indent=1, default=str)
        print()
        return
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
