"""The one weights loader: BoxMapNet from a weights file or a Lightning checkpoint, and :class:`Predictor`.

Weights files (what ships in ``boxmap/assets`` and what ``python -m boxmap.predict export`` writes) are
weights-only ``torch.save`` dicts ``{"format": "boxmap-weights", "version": 1, "net": {BoxMapNet kwargs},
"state_dict": {...}, "gamma_px": float, "card": {...}}``, loadable with ``torch.load(weights_only=True)``.
Lightning checkpoints of :class:`boxmap.training.BoxMapLitModule` load too (their ``net_config``
hyper-parameter says how to build the net).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import torch

from boxmap.configs import CONF_DIR
from boxmap.errors import BoxMapError
from boxmap.geometry.conventions import GAMMA_PX
from boxmap.model.boxmap import BoxMapNet
from boxmap.model.postprocess import CropPrediction, outputs_to_predictions

DEFAULT_WEIGHTS = "boxmap_small.pt"
"""File name of the shipped model inside the package's ``assets`` folder."""

QUERY_PARAMS: tuple[str, ...] = ("query_embed.weight", "room_head.reference")
"""Parameters with one row per query: :func:`load_weights` copies them across query counts."""


def default_weights_path() -> Path:
    return Path(str(resources.files("boxmap") / "assets" / DEFAULT_WEIGHTS))


def weights_path_of(spec: str | Path | None) -> Path:
    """``None`` or ``"shipped"`` -> the shipped model's path; anything else -> that path."""
    return default_weights_path() if spec in (None, "", "shipped") else Path(spec)


class Predictor:
    """A BoxMapNet in eval mode that predicts rooms and doors of crops ``[2, 128, 128]``."""

    def __init__(
        self, net: torch.nn.Module, threshold: float = 0.5, gamma_px: float = GAMMA_PX, device: str = "cpu"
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
        cfg, state, gamma = blob["net"], blob["state_dict"], float(blob.get("gamma_px", GAMMA_PX))
    elif "state_dict" in blob and "hyper_parameters" in blob:
        hp = blob["hyper_parameters"]
        state = {k[4:]: v for k, v in blob["state_dict"].items() if k.startswith("net.")}
        cfg = hp.get("net_config") or _legacy_net_config(path, state)
        gamma = float(hp.get("gamma_px", GAMMA_PX))
    else:
        raise BoxMapError(f"{path}: neither a BoxMap weights file nor a Lightning checkpoint")
    cfg = {k: v for k, v in dict(cfg).items() if k != "_target_"}
    net = BoxMapNet(**cfg)
    try:
        net.load_state_dict(state)
    except RuntimeError as e:
        raise BoxMapError(f"{path}: weights do not fit the net config ({str(e).splitlines()[0]})") from None
    return net.eval(), gamma


def load_weights(net: torch.nn.Module, state: dict[str, torch.Tensor]) -> list[str]:
    """Load ``state`` into ``net`` strictly, except that the per-query rows (:data:`QUERY_PARAMS`) may
    differ in number: the first ``min(M_src, M)`` rows are copied, further queries keep their
    initialisation (warm-starting a net with more queries). Returns the names resized that way.

    Raises ``RuntimeError`` (as ``load_state_dict``) on missing/unexpected keys or other shape mismatches.
    """
    own = net.state_dict()
    state = dict(state)
    resized = []
    for name in QUERY_PARAMS:
        if name in state and name in own and state[name].shape != own[name].shape:
            src, dst = state[name], own[name].clone()
            if src.shape[1:] != dst.shape[1:]:
                raise RuntimeError(f"size mismatch for {name}: {tuple(src.shape)} vs {tuple(dst.shape)}")
            k = min(src.shape[0], dst.shape[0])
            dst[:k] = src[:k]
            state[name] = dst
            resized.append(name)
    net.load_state_dict(state)
    return resized


def _legacy_net_config(path: Path, state: dict) -> dict:
    """Net kwargs of an old checkpoint without ``net_config``: ``conf/model/small.yaml``'s net (the preset
    such checkpoints were trained with), with the query count and door-offset output read off the weights."""
    import yaml  # deferred: only old checkpoints need it

    small = Path(CONF_DIR) / "model" / "small.yaml"
    if not small.is_file():
        raise BoxMapError(f"{path}: checkpoint has no net_config hyper-parameter; cannot rebuild the net")
    cfg = {k: v for k, v in yaml.safe_load(small.read_text())["net"].items() if k != "_target_"}
    if "query_embed.weight" in state:
        cfg["num_queries"] = int(state["query_embed.weight"].shape[0])
    door = sorted((int(k.split(".")[3]), k) for k in state
                  if k.startswith("door_head.box_embed.layers.") and k.endswith(".weight"))
    if door and int(state[door[-1][1]].shape[0]) == 2:
        cfg["door_max_offset"] = 0.0
    return cfg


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
