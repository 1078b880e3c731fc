"""Inference: load a trained BoxMapNet and turn its outputs into rooms and doors of one crop.

Weights files (what ships in ``boxmap/assets`` and what ``python -m boxmap.predict export`` writes) are
weights-only ``torch.save`` dicts ``{"format": "boxmap-weights", "version": 1, "net": {BoxMapNet kwargs},
"state_dict": {...}, "gamma_px": float, "card": {...}}``, loadable with ``torch.load(weights_only=True)``.
Lightning checkpoints of :class:`boxmap.lit.BoxMapLitModule` load too (their ``net_config`` hyper-parameter
says how to build the net).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import torch

from boxmap import cli
from boxmap.errors import BoxMapError

DEFAULT_WEIGHTS = "boxmap_small.pt"
"""File name of the shipped model inside the package's ``assets`` folder."""


def default_weights_path() -> Path:
    return Path(str(resources.files("boxmap") / "assets" / DEFAULT_WEIGHTS))


def weights_path_of(spec: str | Path | None) -> Path:
    """``None`` or ``"shipped"`` -> the shipped model's path; anything else -> that path."""
    return default_weights_path() if spec in (None, "", "shipped") else Path(spec)


@dataclass
class CropPrediction:
    """Rooms and doors predicted in one crop (boxes normalised ``(x0, y0, x1, y1)`` over the crop).

    Attributes:
        room_boxes: ``[K, 4]`` boxes whose existence probability passed the threshold.
        room_scores: ``[K]`` their probabilities.
        door_boxes: ``[D, 4]`` doors between two kept room boxes.
        door_rooms: ``[D, 2]`` indices into ``room_boxes`` of each door's two boxes.
        door_scores: ``[D]``.
        room_exact: optional ``bool [K]``: rooms measured whole (:func:`boxmap.refine.refine_prediction`),
            whose boxes the measurements fix; ``None``: none.
    """

    room_boxes: np.ndarray
    room_scores: np.ndarray
    door_boxes: np.ndarray
    door_rooms: np.ndarray
    door_scores: np.ndarray
    room_exact: np.ndarray | None = None


def outputs_to_predictions(out: dict, threshold: float = 0.5) -> list[CropPrediction]:
    """BoxMapNet outputs (a batch) -> one :class:`CropPrediction` per sample."""
    q = out["pred_logits"].sigmoid().detach().cpu().numpy()
    boxes = out["pred_boxes"].detach().cpu().numpy()
    dq = out["door_logits"].sigmoid().detach().cpu().numpy()
    dboxes = out["door_boxes"].detach().cpu().numpy()
    preds = []
    for b in range(q.shape[0]):
        keep = np.flatnonzero(q[b] >= threshold)
        index = {int(k): n for n, k in enumerate(keep)}
        ii, jj = np.triu_indices(q.shape[1], 1)
        ok = (dq[b, ii, jj] >= threshold) & np.isin(ii, keep) & np.isin(jj, keep)
        ii, jj = ii[ok], jj[ok]
        preds.append(
            CropPrediction(
                room_boxes=np.clip(boxes[b, keep], 0.0, 1.0).astype(np.float32),
                room_scores=q[b, keep].astype(np.float32),
                door_boxes=np.clip(dboxes[b, ii, jj], 0.0, 1.0).astype(np.float32).reshape(-1, 4),
                door_rooms=np.array(
                    [[index[int(i)], index[int(j)]] for i, j in zip(ii, jj, strict=True)], dtype=np.int64
                ).reshape(-1, 2),
                door_scores=dq[b, ii, jj].astype(np.float32),
            )
        )
    return preds


class Predictor:
    """A BoxMapNet in eval mode that predicts rooms and doors of crops ``[2, 128, 128]``."""

    def __init__(
        self, net: torch.nn.Module, threshold: float = 0.5, gamma_px: float = 4.0, device: str = "cpu"
    ):
        self.net = net.to(device).eval()
        self.threshold = float(threshold)
        self.gamma_px = float(gamma_px)
        self.device = device

    @torch.inference_mode()
    def predict(self, inputs: np.ndarray) -> list[CropPrediction]:
        """``inputs [B, 2, S, S]`` or ``[2, S, S]`` float (free +1, occupied -1, unknown 0)."""
        x = torch.as_tensor(np.asarray(inputs, dtype=np.float32))
        if x.ndim == 3:
            x = x[None]
        if x.ndim != 4 or x.shape[1] != 2:
            raise BoxMapError(f"predictor input must be [B, 2, H, W] or [2, H, W], got {tuple(x.shape)}")
        if not torch.isfinite(x).all():
            raise BoxMapError("predictor input has NaN or infinite values")
        return outputs_to_predictions(self.net(x.to(self.device)), self.threshold)

    @classmethod
    def load(cls, path: str | Path | None = None, threshold: float = 0.5, device: str = "cpu") -> Predictor:
        """From a weights file or a Lightning checkpoint (default: the shipped model)."""
        net, gamma = load_net(path)
        return cls(net, threshold=threshold, gamma_px=gamma, device=device)


def load_net(path: str | Path | None = None) -> tuple[torch.nn.Module, float]:
    """``(BoxMapNet, gamma_px)`` from a weights file or a Lightning checkpoint; a clear error otherwise."""
    from boxmap.model import BoxMapNet

    path = weights_path_of(path)
    if not path.is_file():
        raise BoxMapError(f"{path}: model weights not found")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - any unpickling failure is a bad file
        try:
            blob = torch.load(path, map_location="cpu", weights_only=False)
        except Exception:  # noqa: BLE001
            raise BoxMapError(
                f"{path}: not a BoxMap weights file or checkpoint ({type(e).__name__})"
            ) from None
    if not isinstance(blob, dict):
        raise BoxMapError(f"{path}: not a BoxMap weights file or checkpoint")
    if blob.get("format") == "boxmap-weights":
        cfg, state, gamma = blob["net"], blob["state_dict"], float(blob.get("gamma_px", 4.0))
    elif "state_dict" in blob and "hyper_parameters" in blob:
        hp = blob["hyper_parameters"]
        cfg = hp.get("net_config")
        if not cfg:
            raise BoxMapError(f"{path}: checkpoint has no net_config hyper-parameter; cannot rebuild the net")
        state = {k[4:]: v for k, v in blob["state_dict"].items() if k.startswith("net.")}
        gamma = float(hp.get("gamma_px", 4.0))
    else:
        raise BoxMapError(f"{path}: neither a BoxMap weights file nor a Lightning checkpoint")
    cfg = {k: v for k, v in dict(cfg).items() if k != "_target_"}
    net = BoxMapNet(**cfg)
    try:
        net.load_state_dict(state)
    except RuntimeError as e:
        raise BoxMapError(f"{path}: weights do not fit the net config ({str(e).splitlines()[0]})") from None
    return net.eval(), gamma


def export_weights(ckpt: str | Path, out: str | Path, card: dict | None = None) -> Path:
    """Write a weights-only file from a Lightning checkpoint (net config, state dict, gamma, a card)."""
    net, gamma = load_net(ckpt)
    blob = torch.load(ckpt, map_location="cpu", weights_only=False)
    cfg = {k: v for k, v in dict(blob["hyper_parameters"]["net_config"]).items() if k != "_target_"}
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    torch.save(
        {
            "format": "boxmap-weights",
            "version": 1,
            "net": cfg,
            "state_dict": {k: v.detach().clone() for k, v in net.state_dict().items()},
            "gamma_px": gamma,
            "card": dict(card or {}, global_step=int(blob.get("global_step", 0))),
        },
        out,
    )
    return out


def score(
    path: str | Path | None = None,
    split: str = "val",
    n_plans: int = 16,
    n_crops: int = 64,
    seed: int | None = None,
    n_rooms=(3, 6),
    labels: dict | None = None,
    threshold: float = 0.5,
    progress: bool = True,
) -> dict:
    """Room and door F1 @ IoU 0.5 of a model on held-out crops, as the network gives them and after
    :func:`boxmap.refine.refine_prediction` on the measured map.

    The crops are the validation set of training (``conf/data/stream.yaml``: frontier episodes on the
    split's first ``n_plans`` generated plans, stream seed 1 for ``val`` and 2 for ``test``, labels
    ``min_observed`` 0.05 / ``min_observed_door`` 0.25), so the numbers equal ``val/room_f1``,
    ``val/room_f1_refined`` ... of a training run.
    """
    from tqdm import tqdm

    from boxmap.data.stream import SPLITS, ExplorationCrops, PlanSource
    from boxmap.metrics import f1_scores, prediction_counts
    from boxmap.refine import measured_of_input, refine_prediction

    if split not in SPLITS:
        raise BoxMapError(f"split must be one of {sorted(SPLITS)}, got {split!r}")
    seed = {"train": 0, "val": 1, "test": 2}[split] if seed is None else int(seed)
    labels = {"min_observed": 0.05, "min_observed_door": 0.25} if labels is None else labels
    ds = ExplorationCrops(
        PlanSource(n_plans=n_plans, seed_start=SPLITS[split][0], n_rooms=tuple(n_rooms)),
        length=n_crops,
        seed=seed,
        explore={"max_updates": 30},
        labels=labels,
    )
    predictor = Predictor.load(path, threshold=threshold)
    counts = {k: [0, 0, 0] for k in ("room", "door", "room_refined", "door_refined")}
    n = 0
    for s in tqdm(ds, total=n_crops, desc="score", unit="crop", disable=not progress, file=sys.stderr):
        pred = predictor.predict(s["input"])[0]
        target = {k: torch.from_numpy(np.asarray(s[k])) for k in ("room_boxes", "door_boxes")}
        refined = refine_prediction(pred, measured_of_input(s["input"]))
        for tag, p in (("", pred), ("_refined", refined)):
            c = prediction_counts([p], [target])
            for kind in ("room", "door"):
                counts[kind + tag] = [a + b for a, b in zip(counts[kind + tag], c[kind], strict=True)]
        n += 1
    out: dict = {"weights": str(weights_path_of(path)), "split": split, "plans": n_plans, "crops": n}
    for k, (tp, n_pred, n_gt) in counts.items():
        f = f1_scores(tp, n_pred, n_gt)
        out[k] = {"f1": round(f["f1"], 4), "precision": round(f["precision"], 4),
                  "recall": round(f["recall"], 4), "tp": tp, "predicted": n_pred, "ground_truth": n_gt}
    return out


def main(argv: Sequence[str] | None = None) -> int:
    p = cli.parser("python -m boxmap.predict", "Export, inspect or score BoxMap model weights.")
    sub = p.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser(
        "export",
        help="weights-only file from a Lightning checkpoint",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    e.add_argument("ckpt", help="Lightning checkpoint (.ckpt)")
    e.add_argument("--out", required=True, help="output weights file (.pt)")
    e.add_argument("--card", help="JSON file of model-card facts to embed")
    i = sub.add_parser("info", help="print what a weights file or checkpoint holds")
    i.add_argument("path", nargs="?", help="weights or checkpoint (default: the shipped model)")
    c = sub.add_parser(
        "score",
        help="room and door F1 on held-out crops, raw and refined on the measured map (JSON)",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    c.add_argument("path", nargs="?", help="weights or checkpoint (default: the shipped model)")
    c.add_argument("--split", default="val", choices=["val", "test"], help="held-out plan seeds")
    c.add_argument("--plans", type=int, default=16, help="generated plans of the split")
    c.add_argument("--crops", type=int, default=64, help="crops (frontier-episode measurements)")
    c.add_argument("--out", help="also write the JSON here")
    c.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    if args.cmd == "score":
        torch.set_num_threads(1)
        res = score(args.path, args.split, args.plans, args.crops, progress=not args.no_progress)
        text = json.dumps(res, indent=1)
        if args.out:
            Path(args.out).write_text(text + "\n")
        print(text)
        return 0
    if args.cmd == "export":
        card = json.loads(Path(args.card).read_text()) if args.card else None
        out = export_weights(args.ckpt, args.out, card)
        print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
    else:
        net, gamma = load_net(args.path)
        n = sum(p.numel() for p in net.parameters())
        print(
            json.dumps(
                {
                    "path": str(args.path or default_weights_path()),
                    "parameters": n,
                    "gamma_px": gamma,
                    "num_queries": net.num_queries,
                }
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
