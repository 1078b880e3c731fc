"""``python -m boxmap.predict {export,info,score,calibration,show}``: export, inspect, score, calibrate or
picture BoxMap weights."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import torch

from boxmap import cli
from boxmap.evaluation.calibration import calibration, reliability_figure
from boxmap.evaluation.held_out import INPUTS
from boxmap.evaluation.prediction_figure import crop_predictions, prediction_figure
from boxmap.evaluation.score import score
from boxmap.model.tta import VIEWS
from boxmap.model.weights import default_weights_path, export_weights, load_net, weights_path_of
from boxmap.world.plans import GENERATORS

WEIGHTS_HELP = "weights or checkpoint (default: the shipped model)"


def _held_out_args(p: argparse.ArgumentParser, plans: bool = True, crops: int = 64,
                   crops_help: str = "crops (frontier-episode measurements)") -> None:
    """The weights and held-out crops arguments that score, calibration and show share."""
    p.add_argument("path", nargs="?", help=WEIGHTS_HELP)
    p.add_argument("--split", default="val", choices=["val", "test"], help="held-out plan seeds")
    if plans:
        p.add_argument("--plans", type=int, default=16, help="generated plans of the split")
    p.add_argument("--crops", type=int, default=crops, help=crops_help)
    p.add_argument("--plans-dir", help="a folder of plan files (e.g. real plans): the crops come from its "
                   "--split part (a stable hash of each file's path) instead of generated plans")
    p.add_argument("--generator", default="home", choices=sorted(GENERATORS),
                   help="generated plans: RPLAN-like homes, apartments of small rooms or offices "
                        "(corridors lined with offices)")


def build_parser() -> argparse.ArgumentParser:
    p = cli.parser("python -m boxmap.predict", "Export, inspect, score or picture BoxMap model weights.")
    sub = p.add_subparsers(dest="cmd", required=True)
    fmt = cli.HelpFormatter
    e = sub.add_parser("export", help="weights-only file from a Lightning checkpoint", formatter_class=fmt)
    e.add_argument("ckpt", help="Lightning checkpoint (.ckpt)")
    e.add_argument("--out", required=True, help="output weights file (.pt)")
    e.add_argument("--card", help="JSON file of model-card facts to embed")
    i = sub.add_parser("info", help="print what a weights file or checkpoint holds")
    i.add_argument("path", nargs="?", help=WEIGHTS_HELP)
    c = sub.add_parser(
        "score", help="room and door F1 on held-out crops, raw and refined on the measured map (JSON)",
        formatter_class=fmt,
    )
    _held_out_args(c)
    c.add_argument(
        "--inputs", default="pretrain", choices=INPUTS,
        help="channel 0 of the crops: the accumulated measurements (pre-training) or the model's own "
        "graph rolled out along the episode (what it meets when exploring; fine-tuning's inputs)",
    )
    c.add_argument("--views", type=int, default=1, choices=VIEWS,
                   help="mirror images each crop is predicted in, the boxes fused, the exploration inputs' "
                   "rollouts too (boxmap.model.tta; exploration runs with conf/evaluate.yaml's eval.views)")
    c.add_argument("--out", help="also write the JSON here")
    c.add_argument("--no-progress", action="store_true", help="no progress bar")
    k = sub.add_parser(
        "calibration", help="reliability diagram of the room existence probability on held-out crops (PNG "
        "and JSON)", formatter_class=fmt,
    )
    _held_out_args(k)
    k.add_argument("--inputs", nargs="+", default=list(INPUTS), choices=INPUTS,
                   help="input kinds, a panel each")
    k.add_argument("--out", required=True, help="output PNG (the numbers beside it, .json)")
    k.add_argument("--no-progress", action="store_true", help="no progress bar")
    s = sub.add_parser(
        "show", help="figure of held-out crops: input, ground-truth and predicted TSDF, boxes (PNG)",
        formatter_class=fmt,
    )
    _held_out_args(s, plans=False, crops=4, crops_help="crops (rows of the figure)")
    s.add_argument("--inputs", default="pretrain", choices=INPUTS, help="channel 0 of the crops (see score)")
    s.add_argument("--out", required=True, help="output PNG")
    s.add_argument("--name", help="what the title calls the model (default: the weights file's name)")
    return p


def _score(args) -> None:
    torch.set_num_threads(1)
    res = score(args.path, args.split, args.plans, args.crops, progress=not args.no_progress,
                inputs=args.inputs, folder=args.plans_dir, generator=args.generator, views=args.views)
    text = json.dumps(res, indent=1)
    if args.out:
        Path(args.out).write_text(text + "\n")
    print(text)


def _calibration(args) -> None:
    torch.set_num_threads(1)
    res = [calibration(args.path, args.split, args.plans, args.crops, kind, progress=not args.no_progress,
                       folder=args.plans_dir, generator=args.generator) for kind in args.inputs]
    out = reliability_figure(res, args.out)
    Path(args.out).with_suffix(".json").write_text(json.dumps(res, indent=1) + "\n")
    for r in res:
        print(json.dumps({"inputs": r["inputs"], "ece": round(r["ece"], 4), "queries": r["queries"],
                          "true_positives": r["true_positives"]}))
    print(f"wrote {out} and {Path(args.out).with_suffix('.json')}")


def _show(args) -> None:
    torch.set_num_threads(1)
    rows, gamma = crop_predictions(args.path, args.split, args.crops, inputs=args.inputs,
                                   folder=args.plans_dir, generator=args.generator)
    where = f"{Path(args.plans_dir).name} {args.split} part" if args.plans_dir else args.split
    if not args.plans_dir and args.generator != "home":
        where = f"{args.generator} {where}"
    name = args.name or weights_path_of(args.path).name
    title = (f"{name} on {where} crops (frontier-episode measurements; "
             f"{args.inputs} inputs)")
    print(f"wrote {prediction_figure(rows, gamma, args.out, title, args.inputs)}")


def _export(args) -> None:
    card = json.loads(Path(args.card).read_text()) if args.card else None
    out = export_weights(args.ckpt, args.out, card)
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")


def _info(args) -> None:
    net, gamma = load_net(args.path)
    n = sum(p.numel() for p in net.parameters())
    info = {"path": str(args.path or default_weights_path()), "parameters": n, "gamma_px": gamma,
            "num_queries": net.num_queries}
    print(json.dumps(info))


COMMANDS = {"calibration": _calibration, "score": _score, "show": _show, "export": _export, "info": _info}


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    COMMANDS[args.cmd](args)
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
