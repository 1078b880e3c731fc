"""The one weights loader: BoxMapNet from a weights file or a Lightning checkpoint, and :class:`Predictor`.

Weights files (what ships in ``boxmap/assets`` and what ``python -m boxmap.predict export`` writes) are
weights-only ``torch.save`` dicts ``{"format": "boxmap-weights", "version": 1, "net": {BoxMapNet kwargs},
"state_dict": {...}, "gamma_px": float, "card": {...}}``, loadable with ``torch.load(weights_only=True)``.
Lightning checkpoints of :class:`boxmap.training.BoxMapLitModule` load too (their ``net_config``
hyper-parameter says how to build the net).
"""

from __future__ import annotations

import inspect
import warnings
from importlib import resources
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, ListConfig, OmegaConf

from boxmap.configs import CONF_DIR
from boxmap.errors import BoxMapError
from boxmap.geometry.conventions import GAMMA_PX
from boxmap.model.boxmap import BoxMapNet
from boxmap.model.postprocess import CropPrediction, outputs_to_predictions
from boxmap.model.safe_load import torch_load
from boxmap.model.tta import VIEWS, tta_predictions

DEFAULT_WEIGHTS = "boxmap_small.pt"
"""File name of the shipped model inside the package's ``assets`` folder."""

QUERY_PARAMS: tuple[str, ...] = ("query_embed.weight", "room_head.reference")
"""Parameters with one row per query: :func:`load_weights` copies them across query counts."""

NEW_HEADS: tuple[str, ...] = ("door_map_head.",)
"""Heads a pretrained net may lack: :func:`load_weights` leaves them at their initialisation (adding the
door map to the shipped model)."""

MAX_SIZE = 4096
"""Largest number a stored net config may hold (channels, layers, queries, input size)."""
MAX_PARAMETERS = 2e8
"""Most parameters (about, :func:`_parameter_estimate`) a stored net config may ask for (800 MB)."""


def default_weights_path() -> Path:
    return Path(str(resources.files("boxmap") / "assets" / DEFAULT_WEIGHTS))


def weights_path_of(spec: str | Path | None) -> Path:
    """``None`` or ``"shipped"`` -> the shipped model's path; anything else -> that path."""
    return default_weights_path() if spec in (None, "", "shipped") else Path(spec)


def frozen_trace(net: torch.nn.Module, x: torch.Tensor) -> torch.jit.ScriptModule:
    """``net`` (eval mode) traced on ``x`` and frozen: its weights become constants (batch norm folded into
    the convolutions), so it answers for those weights only. The outputs equal the eager net's to float
    rounding (``tests/model/test_traced_predictor.py``). At batch 1 on one CPU thread it is faster than the
    eager net, ``torch.export`` and ``torch.compile`` (``python -m boxmap.bench model``; docs/results.md,
    "Decision latency"), so the TorchScript path, deprecated in torch 2.13, is used, its warnings
    silenced. It is run twice on ``x`` before it is returned, so that the first prediction it makes does
    not pay for the executor's optimisation."""
    with warnings.catch_warnings(), torch.inference_mode():
        warnings.simplefilter("ignore", DeprecationWarning)
        frozen = torch.jit.freeze(torch.jit.trace(net.eval(), x, check_trace=False, strict=False))
        for _ in range(2):  # TorchScript's profiling executor optimises the graph on its second run
            frozen(x)
        return frozen


class Predictor:
    """A BoxMapNet in eval mode that predicts rooms and doors of crops ``[2, 128, 128]``.

    ``traced``: batch-1 inputs run a :func:`frozen_trace` of the net, made on the first such call; only for
    a net whose weights no longer change (:meth:`load`: a weights file), never for one being trained."""

    def __init__(
        self, net: torch.nn.Module, threshold: float = 0.5, gamma_px: float = GAMMA_PX, device: str = "cpu",
        traced: bool = False, views: int = 1,
    ):
        self.net = net.to(device).eval()
        self.threshold = float(threshold)
        self.gamma_px = float(gamma_px)
        self.device = device
        self.traced = bool(traced)
        if views not in VIEWS:
            raise BoxMapError(f"views: each crop is predicted in one of {', '.join(map(str, VIEWS))} "
                              f"views, got {views!r}")
        self.views = int(views)
        """Mirror images each crop is predicted in, fused (:mod:`boxmap.model.tta`; 1: the crop alone)."""
        self._trace: dict[tuple[int, ...], torch.jit.ScriptModule] = {}

    def _forward(self, x: torch.Tensor, any_batch: bool = False) -> dict:
        """The net's outputs; traced for batch-1 inputs (``any_batch``: for every batch size, the fused
        views of one crop at a time, whose batch is always ``views``)."""
        if not self.traced or (x.shape[0] != 1 and not any_batch):
            return self.net(x)
        key = tuple(x.shape)
        if key not in self._trace:
            try:
                self._trace[key] = frozen_trace(self.net, x)
            except Exception:  # noqa: BLE001 - a torch without TorchScript, or a net it cannot trace
                self.traced = False
                return self.net(x)
        return self._trace[key](x)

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
        if self.views > 1:
            one = x.shape[0] == 1

            def net(m: torch.Tensor) -> dict:
                return self._forward(m, any_batch=one)

            return tta_predictions(net, x.to(self.device), self.views, self.threshold)
        return outputs_to_predictions(self._forward(x.to(self.device)), self.threshold)

    @classmethod
    def load(cls, path: str | Path | None = None, threshold: float = 0.5, device: str = "cpu",
             traced: bool = True, views: int = 1) -> Predictor:
        """From a weights file or a Lightning checkpoint (default: the shipped model); batch-1 inputs run
        a frozen trace of it (``traced``)."""
        net, gamma = load_net(path)
        return cls(net, threshold=threshold, gamma_px=gamma, device=device, traced=traced, views=views)


def load_net(path: str | Path | None = None, data: bytes | None = None) -> tuple[torch.nn.Module, float]:
    """``(BoxMapNet, gamma_px)`` from a weights file or a Lightning checkpoint (``data``: the file's bytes,
    ``path`` naming it); a :class:`BoxMapError` naming the file and the problem otherwise.

    Loaded weights-only (:func:`~boxmap.model.safe_load.torch_load`); the stored config is checked for
    known keys and plausible sizes (:func:`_net_kwargs`) before the net is built, and the net's tensors are
    compared with the file's, so a mismatch names the first tensor that differs."""
    path = weights_path_of(path)
    if data is None and not path.is_file():
        raise BoxMapError(f"{path}: model weights not found")
    blob = torch_load(path if data is None else data, path)
    cfg, state, gamma = _parts(path, blob)
    try:
        net = BoxMapNet(**cfg)
    except Exception as e:  # noqa: BLE001 - any constructor failure means the stored config is unusable
        problem = f"{type(e).__name__}: {e}"[:200]
        raise BoxMapError(f"{path}: its net config cannot build a BoxMapNet ({problem})") from None
    problem = state_mismatch(net.state_dict(), state)
    if problem:
        raise BoxMapError(f"{path}: weights do not fit the net config ({problem})")
    bad = next((k for k, v in state.items() if v.is_floating_point() and not bool(torch.isfinite(v).all())),
               None)
    if bad is not None:
        raise BoxMapError(f"{path}: tensor {bad!r} holds NaN or infinite values")
    try:
        net.load_state_dict(state)
    except (RuntimeError, TypeError, ValueError) as e:  # e.g. a dtype that cannot be copied into floats
        raise BoxMapError(f"{path}: weights do not load ({(str(e).splitlines() or [''])[0][:160]})") from None
    return net.eval(), gamma


def _parts(path: Path, blob) -> tuple[dict, dict, float]:
    """Net kwargs, net state dict and gamma of a loaded weights file or Lightning checkpoint, checked."""
    if not isinstance(blob, dict):
        raise BoxMapError(f"{path}: not a BoxMap weights file or checkpoint (holds a {type(blob).__name__})")
    if blob.get("format") == "boxmap-weights":
        cfg, state, gamma = blob.get("net"), blob.get("state_dict"), blob.get("gamma_px", GAMMA_PX)
    elif isinstance(blob.get("state_dict"), dict) and isinstance(blob.get("hyper_parameters"),
                                                                  (dict, DictConfig)):
        hp = blob["hyper_parameters"]
        hp = OmegaConf.to_container(hp) if isinstance(hp, DictConfig) else hp
        state = {k[4:]: v for k, v in blob["state_dict"].items()
                 if isinstance(k, str) and k.startswith("net.")}
        cfg, gamma = hp.get("net_config"), hp.get("gamma_px", GAMMA_PX)
    else:
        raise BoxMapError(f"{path}: neither a BoxMap weights file nor a Lightning checkpoint")
    if not isinstance(state, dict) or not all(isinstance(k, str) and isinstance(v, torch.Tensor)
                                              for k, v in state.items()):
        raise BoxMapError(f"{path}: its state dict is not a mapping of names to tensors")
    if isinstance(gamma, bool) or not isinstance(gamma, (int, float)) or not 0 < float(gamma) <= 64:
        raise BoxMapError(f"{path}: gamma_px must be a number in (0, 64], got {gamma!r:.40}")
    if not cfg and "hyper_parameters" in blob:
        cfg = _legacy_net_config(path, state)
    return _net_kwargs(path, cfg), state, float(gamma)


def _net_kwargs(path: Path, cfg) -> dict:
    """The stored net config as BoxMapNet keyword arguments: known names, values of the defaults' types,
    numbers within :data:`MAX_SIZE` (so that building it, even on the meta device, stays cheap)."""
    if isinstance(cfg, DictConfig):
        cfg = OmegaConf.to_container(cfg)
    if not isinstance(cfg, dict):
        raise BoxMapError(f"{path}: net config must be a mapping, got {type(cfg).__name__}")
    params = inspect.signature(BoxMapNet).parameters
    out = {}
    for k, v in cfg.items():
        if k == "_target_":
            continue
        if k not in params:
            raise BoxMapError(f"{path}: unknown net config key {k!r}")
        default = params[k].default
        kinds = (list, tuple) if isinstance(default, (list, tuple)) else (type(default),)
        if isinstance(default, float):
            kinds = (int, float)
        seq = list(v) if isinstance(v, (list, tuple, ListConfig)) else [v]
        if (not isinstance(v, kinds) and not isinstance(v, ListConfig)) or len(seq) > 16 or not all(
            isinstance(x, (str, int, float)) and (isinstance(x, str) or abs(x) <= MAX_SIZE) for x in seq
        ) or (isinstance(v, bool) != isinstance(default, bool)):
            raise BoxMapError(f"{path}: net config {k}={v!r:.60} is not a plausible value")
        out[k] = v
    est = _parameter_estimate({**{k: p.default for k, p in params.items()}, **out})
    if est > MAX_PARAMETERS:
        raise BoxMapError(f"{path}: net config asks for about {est:.2g} parameters "
                          f"(at most {MAX_PARAMETERS:.0e})")
    return out


def _parameter_estimate(kw: dict) -> float:
    """Roughly how many parameters ``BoxMapNet(**kw)`` has (transformer layers, backbone convolutions,
    queries, positional embeddings): a bound to refuse absurd configs before allocating them."""
    d, f = float(kw["d_model"]), float(kw["dim_feedforward"])
    layers = float(kw["num_encoder_layers"]) + float(kw["num_decoder_layers"])
    chans = [float(kw["in_channels"]), *map(float, kw["backbone_channels"])]
    conv = sum(9 * a * b for a, b in zip(chans, chans[1:], strict=False))
    return layers * (8 * d * d + 2 * d * f) + 2 * conv + float(kw["num_queries"]) * d + 2 * float(
        kw["input_size"]) * d


def state_mismatch(expected: dict, found: dict) -> str | None:
    """The first difference between two state dicts (name -> tensor): a missing or unexpected tensor, or
    one of another shape (``name: expected (..), found (..)``); None when they fit."""
    for name, t in expected.items():
        if name not in found:
            return f"missing tensor {name!r}, expected shape {tuple(t.shape)}"
        if tuple(found[name].shape) != tuple(t.shape):
            return f"tensor {name!r}: expected shape {tuple(t.shape)}, found {tuple(found[name].shape)}"
    extra = [k for k in found if k not in expected]
    return f"unexpected tensor {extra[0]!r} of shape {tuple(found[extra[0]].shape)}" if extra else None


def load_weights(net: torch.nn.Module, state: dict[str, torch.Tensor]) -> list[str]:
    """Load ``state`` into ``net`` strictly, except that the per-query rows (:data:`QUERY_PARAMS`) may
    differ in number: the first ``min(M_src, M)`` rows are copied, further queries keep their
    initialisation (warm-starting a net with more queries); and a head of :data:`NEW_HEADS` that ``state``
    lacks altogether keeps its initialisation. Returns the names resized or initialised that way.

    Raises ``RuntimeError`` naming the first missing, unexpected or differently shaped tensor
    (:func:`state_mismatch`).
    """
    own = net.state_dict()
    state = dict(state)
    resized = []
    for name in QUERY_PARAMS:
        if name in state and name in own and state[name].shape != own[name].shape:
            src, dst = state[name], own[name].clone()
            if src.shape[1:] != dst.shape[1:]:  # not a query-count difference: reported below
                continue
            k = min(src.shape[0], dst.shape[0])
            dst[:k] = src[:k]
            state[name] = dst
            resized.append(name)
    for prefix in NEW_HEADS:
        if not any(k.startswith(prefix) for k in state):
            for name, t in own.items():
                if name.startswith(prefix):
                    state[name] = t
                    resized.append(name)
    problem = state_mismatch(own, state)
    if problem:
        raise RuntimeError(problem)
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
    if not any(k.startswith("door_map_head.") for k in state):  # older than the door map
        cfg["door_map"] = False
    if "query_embed.weight" in state and state["query_embed.weight"].ndim:
        cfg["num_queries"] = int(state["query_embed.weight"].shape[0])
    door = sorted((int(k.split(".")[3]), k) for k in state if k.startswith("door_head.box_embed.layers.")
                  and k.endswith(".weight") and k.split(".")[3].isdigit())
    if door and state[door[-1][1]].ndim and int(state[door[-1][1]].shape[0]) == 2:
        cfg["door_max_offset"] = 0.0
    return cfg


def export_weights(ckpt: str | Path, out: str | Path, card: dict | None = None) -> Path:
    """Write a weights-only file from a Lightning checkpoint (net config, state dict, gamma, a card)."""
    net, gamma = load_net(ckpt)
    blob = torch_load(ckpt)
    cfg = _parts(Path(ckpt), blob)[0]
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    torch.save(
        {
            "format": "boxmap-weights",
            "version": 1,
            "net": cfg,
            "state_dict": {k: v.detach().clone() for k, v in net.state_dict().items()},
            "gamma_px": gamma,
            "card": dict(card or {}, global_step=blob.get("global_step", 0)),
        },
        out,
    )
    return out
