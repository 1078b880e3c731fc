"""``python -m boxmap.segment``: the rooms and doors of a whole occupancy map, and their score.

``python -m boxmap.segment MAP [--resolution R] [--method network|distance|morphological|voronoi] --out DIR``
writes ``DIR/rooms.png`` (16-bit room labels at the input's size, 0 = no room), ``DIR/graph.json`` (rooms
with boxes in metres, doors, adjacency) and ``DIR/overlay.png``; docs/segmentation.md says how.

``python -m boxmap.segment score GT PRED`` prints one JSON line: ``precision``, ``recall``, ``f1_iou50``,
``gt_rooms``, ``pred_rooms`` (:mod:`boxmap.segmentation.score`), the two label images compared pixel by
pixel at the ground truth's size (the prediction must have it: ``rooms.png`` has the input map's).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path

import torch

from boxmap import cli
from boxmap.mapping.predictors import ModelPredictor, load_predictor
from boxmap.segmentation.figure import overlay_figure
from boxmap.segmentation.outputs import graph_record, write_graph
from boxmap.segmentation.pipeline import METHODS, load_settings, segment
from boxmap.segmentation.score import segmentation_score
from boxmap.world.formats import read_rooms
from boxmap.world.formats.ipa import IPA_RESOLUTION
from boxmap.world.formats.map_image import read_labels, write_labels
from boxmap.world.formats.occupancy import YAML_SUFFIXES, read_map


def segment_parser():
    p = cli.parser(
        "python -m boxmap.segment",
        "Segment a whole occupancy map (ROS map YAML, or a PGM/PNG with --resolution) into rooms and doors: "
        "OUT/rooms.png (16-bit labels, 0 = no room), OUT/graph.json, OUT/overlay.png. "
        "'python -m boxmap.segment score GT PRED' scores a segmentation (see 'score --help').",
    )
    p.add_argument("map", help="map: ROS map_server YAML, or a grey PGM/PNG (then --resolution)")
    p.add_argument("--resolution", type=float, help="metres per pixel of a bare image (overrides a YAML's)")
    p.add_argument("--method", choices=METHODS, default="network",
                   help="network: the shipped model tiled over the map; distance / morphological / voronoi: "
                   "baselines")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--weights", help="model weights or checkpoint; none given: the shipped model")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="overrides",
                   help="a setting of conf/segment.yaml, e.g. segment.stride_px=16 or mapping.iou_match=0.4 "
                   "(repeatable)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def score_parser():
    p = cli.parser(
        "python -m boxmap.segment score",
        "Score a room segmentation against a ground truth (Bormann et al., ICRA 2016): rooms under 1 m² "
        "left out on both sides; recall = mean over ground-truth rooms of the largest share one predicted "
        "room covers, precision = the same from the predicted rooms, f1_iou50 = one-to-one room F1 at "
        "IoU > 0.5. Pixels are compared at the ground truth's size. Prints one JSON line.",
    )
    p.add_argument("gt", help="ground truth: an ipa NAME_gt_segmentation.png, a 16-bit label PNG, or a map "
                   "YAML with a rooms: label image")
    p.add_argument("pred", help="predicted 16-bit label PNG (0 = no room) of the ground truth's size")
    p.add_argument("--resolution", type=float,
                   help=f"metres per pixel for the 1 m² rule (default: a YAML's, else {IPA_RESOLUTION}, "
                   "ipa's)")
    p.add_argument("--min-area", type=float, default=1.0, help="rooms under this many m² are left out")
    return p


def _ground_truth(path: str, resolution: float | None):
    """``(labels, resolution)`` of a ground truth file (:func:`boxmap.world.formats.read_rooms`); the
    resolution: ``resolution``, else a YAML's, else the ipa maps'."""
    labels = read_rooms(path)
    if resolution is None:
        is_yaml = Path(path).suffix.lower() in YAML_SUFFIXES
        resolution = read_map(path).resolution if is_yaml else IPA_RESOLUTION
    return labels, resolution


def _score(argv) -> int:
    args = score_parser().parse_args(argv)
    gt, res = _ground_truth(args.gt, args.resolution)
    pred = read_labels(args.pred, gt.shape)
    print(json.dumps(segmentation_score(gt, pred, res, args.min_area)))
    return 0


def _segment(argv) -> int:
    args = segment_parser().parse_args(argv)
    settings = load_settings(args.overrides)
    m = read_map(args.map, args.resolution)
    predictor = None
    if args.method == "network":
        torch.set_num_threads(1)  # crops one at a time: more threads only contend
        predictor = ModelPredictor(load_predictor(args.weights, threshold=settings.threshold))
    seg = segment(m.grid, m.resolution, args.method, settings, predictor, progress=not args.no_progress)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_labels(seg.labels, out / "rooms.png")
    meta = {"map": str(args.map), "method": args.method, "resolution": m.resolution,
            "origin": list(m.origin), "shape": list(m.shape)}
    record = graph_record(seg.labels, seg.doors, m.spec, meta)
    write_graph(record, out / "graph.json")
    title = f"{m.name or Path(args.map).stem}: {len(record['rooms'])} rooms, {len(record['doors'])} doors " \
            f"({args.method})"
    overlay_figure(m.grid, seg.labels, m.spec, record["doors"], title, out / "overlay.png")
    print(f"wrote {out}/rooms.png, graph.json, overlay.png: {len(record['rooms'])} rooms, "
          f"{len(record['doors'])} doors")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "score":
        return _score(argv[1:])
    return _segment(argv)


if __name__ == "__main__":
    sys.exit(cli.run(main))
